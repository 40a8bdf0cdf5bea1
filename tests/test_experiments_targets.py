"""``experiments.targets`` and ``ultra-lite targets``: Algorithm 1's settings against the kit's
targets, read from the committed results, each beside its θ_0 null."""

import json

import pytest

from ultra_lite.cli import main
from ultra_lite.experiments.runner import reference_results_dir
from ultra_lite.experiments.targets import (
    MIN_TASKS,
    JobTargets,
    curriculum_met,
    settings_rows,
    skills_met,
    targets_markdown,
)
from ultra_lite.stats import mean_ci

ROOT = reference_results_dir().parent
SETTINGS = ["ref2m", "ref2m_turn90", "ref2m_turn_in_place", "ref2m_w24", "ref2m_collision", "ref2m_w24_collision",
            "ref2m_ent0", "ref2m_mlr", "ref2m_mlr_ent0", "ref2m_mlr_ent0_w8", "ref2m_mlr_ent0_turn25", "ref2m_mlr_turn25",
            "ref2m_theta0"]
"""The directories the README's section judges, in its order (its command names them)."""
COMMAND = ["targets", *(f"data/results/{d}" for d in SETTINGS), "--null", "data/results/ref2m_theta0",
           "--ceiling", "data/results/ref2m", "--readme", "README.md", "--section", "targets",
           "--plot", "docs/img/against_theta0.png", "--control", "data/results/diagnostics/frozen_a3c_theta",
           "--control", "data/results/diagnostics/frozen_finetuned_theta"]


def _stats(**kw):
    base = {"tasks": 400, "frontier_share": 0.30, "zero_share": 0.25, "distance_trend": 0.01,
            "other_position_share": 0.80, "drift_ratio": 1.0}
    return {**base, **kw}


def test_the_skill_target_is_two_movers_and_a_turner_each_way():
    assert skills_met({"mover": 2, "left_turner": 1, "right_turner": 1, "looker": 0, "none": 3})
    assert not skills_met({"mover": 1, "left_turner": 1, "right_turner": 1})
    assert not skills_met({"mover": 6, "left_turner": 1, "right_turner": 0})
    assert not skills_met({"mover": 6, "left_turner": 0, "right_turner": 2})
    assert skills_met(None) is None and skills_met({}) is None


def test_the_curriculum_target_needs_all_three_and_a_log_long_enough_to_judge():
    assert curriculum_met(_stats())  # each threshold exactly met
    assert not curriculum_met(_stats(frontier_share=0.299))
    assert not curriculum_met(_stats(zero_share=0.251))
    assert not curriculum_met(_stats(distance_trend=0.0))  # a flat distance does not rise
    assert curriculum_met(_stats(tasks=MIN_TASKS - 1)) is None
    assert curriculum_met(None) is None
    job = JobTargets(seed=0, success=50.0, counts=None, counts_theta_0=None, stats=_stats(other_position_share=0.79))
    assert job.elsewhere is False and job.curriculum is True and job.skills is None


def test_the_null_reads_as_its_own_theta_0_and_a_trained_theta_does_not():
    """The skill counts come from the report's θ and θ_0 entries, not one twice: the null's θ
    (one task at β = 1e-9) has its θ_0's counts seed for seed, the reference ULTRA's θ differs from
    its θ_0 on some seed; every job of the null pairs with itself at 0."""
    null, ultra = settings_rows([ROOT / "ref2m_theta0", ROOT / "ref2m"], null=ROOT / "ref2m_theta0", keys=["ultra"])
    assert null.is_null and not ultra.is_null and [j.seed for j in null.jobs] == [0, 1, 2, 3, 4]
    assert all(j.counts == j.counts_theta_0 for j in null.jobs)
    assert all(j.success == j.null_success for j in null.jobs)
    assert all(j.curriculum is None for j in null.jobs)  # one task: nothing to judge
    assert any(j.counts != j.counts_theta_0 for j in ultra.jobs)
    assert [j.counts_theta_0 for j in ultra.jobs] == [j.counts for j in null.jobs]  # the same seeds' θ_0


def test_the_readme_targets_section_is_what_the_command_writes_and_its_words_hold(monkeypatch):
    """The section is the command's output for the committed directories, and the paragraph above it
    says what the files say: no setting meets the skill and curriculum targets on every seed, one
    job reaches the drift target, θ_0 meets the skill target on three seeds of five, one setting's
    SPL and no setting's test Success is above θ_0's beyond noise (the paired difference's
    interval), and the decided master's SPL is above the reference ULTRA's on every seed, beyond
    noise. The picture beside it is drawn by the same command."""
    monkeypatch.chdir(ROOT.parents[1])
    assert main([*COMMAND, "--check"]) == 0
    assert (ROOT.parents[1] / "docs" / "img" / "against_theta0.png").is_file()
    readme = (ROOT.parents[1] / "README.md").read_text()
    assert " ".join(["ultra-lite", *COMMAND]) in " ".join(readme.split())
    settings = settings_rows([ROOT / d for d in SETTINGS], null=ROOT / "ref2m_theta0")
    trained = [s for s in settings if not s.is_null]
    assert {s.key for s in trained} == {"ultra", "ultra_first"} and len(trained) == 13
    assert not any(all(j.skills and j.curriculum for j in s.jobs) for s in trained)
    at_drift = [(s.directory.name, j.seed) for s in trained for j in s.jobs if j.stats["drift_ratio"] >= 2]
    assert at_drift == [("ref2m_ent0", 2)]
    null = next(s for s in settings if s.is_null)
    assert sum(j.skills for j in null.jobs) == 3 and len(null.jobs) == 5

    def paired(pairs):
        return mean_ci([a - b for a, b in pairs])

    def clears(s, ours, theirs):  # the paired mean above its interval's half-width
        m, h = paired([(getattr(j, ours), getattr(j, theirs)) for j in s.jobs])
        return m > h

    above = [(s.directory.name, ours) for s in trained
             for ours, theirs in (("success", "null_success"), ("spl", "null_spl")) if clears(s, ours, theirs)]
    assert above == [("ref2m_mlr_turn25", "spl")]  # "one setting's SPL is above θ_0's beyond noise"
    turn = next(s for s in trained if s.directory.name == "ref2m_mlr_turn25")
    assert all(j.spl > j.null_spl for j in turn.jobs) and sum(bool(j.skills) for j in turn.jobs) == 4
    assert sum(bool(j.curriculum) for j in turn.jobs) == 2 and turn.jobs[4].skills and not turn.jobs[4].skills_theta_0
    ultra = next(s for s in trained if s.key == "ultra" and s.directory.name == "ref2m")
    assert all(j.spl < j.null_spl for j in ultra.jobs)  # "below it beyond noise" (the table says beyond)
    decided = next(s for s in trained if s.directory.name == "ref2m_mlr_ent0")
    m, h = paired([(j.spl, j.null_spl) for j in decided.jobs])
    assert 0 < m < h and sum(j.spl > j.null_spl for j in decided.jobs) == 4  # level with θ_0, higher on four
    reference = {j.seed: j.spl for j in ultra.jobs}
    m, h = paired([(j.spl, reference[j.seed]) for j in decided.jobs])
    assert m > h and all(j.spl > reference[j.seed] for j in decided.jobs)  # above the reference, every seed


def test_the_tables_count_what_the_jobs_meet(tmp_path):
    """A setting's summary counts its jobs' marks, and a job without a skill report or a log shows
    a dash, not a pass."""
    from ultra_lite.experiments.targets import Setting

    jobs = [JobTargets(0, 50.0, {"mover": 2, "left_turner": 1, "right_turner": 1}, {"mover": 0, "left_turner": 0,
                       "right_turner": 0}, _stats(drift_ratio=2.5), null_success=45.0, spl=30.0, null_spl=25.0),
            JobTargets(1, 40.0, {"mover": 1, "left_turner": 1, "right_turner": 1}, None, _stats(zero_share=0.5),
                       null_success=45.0, spl=26.0, null_spl=25.0),
            JobTargets(2, 60.0, None, None, None, null_success=None)]
    text = targets_markdown([Setting(tmp_path, "ultra", "ULTRA", {"ultra.lam": 0.07}, jobs)])
    summary = next(line for line in text.splitlines() if line.startswith("| ULTRA, lam=0.07 |"))
    cells = [c.strip() for c in summary.strip("|").split("|")]
    assert cells[2:8] == ["3", "1 of 2 (0 of 1)", "1 of 2", "1 of 2", "2 of 2", "1 of 2"]
    assert cells[9].startswith("+0.00 ±") and cells[9].endswith("higher on 1 of 2)")  # 50 − 45, 40 − 45; no null for 2
    assert cells[10].startswith("+3.00 ±") and cells[10].endswith("higher on 2 of 2)")  # SPL: 30 − 25, 26 − 25
    rows = [line for line in text.splitlines() if line.startswith("| ULTRA, lam=0.07 | 2 |")]
    assert rows and "– (0 tasks)" in rows[0] and "– (–)" in rows[0]
    # overrides that today's defaults equal are named so (report.adopted_overrides)
    assert Setting(tmp_path, "ultra", "ULTRA", {"ultra.lam": 0.07}, jobs, adopted=True).label == (
        "ULTRA, lam=0.07 (today's defaults)")
    assert Setting(tmp_path, "ultra", "ULTRA", {}, jobs, adopted=True).label == "ULTRA"


def test_bad_input_names_the_directory_and_row(tmp_path, capsys):
    (tmp_path / "jobs").mkdir()
    (tmp_path / "jobs" / "a3c__seed0.json").write_text(json.dumps(
        {"method": "A3C", "method_key": "a3c", "seed": 0, "metrics": {"success_all": 1.0}}))
    assert main(["targets", str(tmp_path)]) == 1
    assert "no job of the rows ultra_first, ultra in" in capsys.readouterr().err
    assert main(["targets", str(ROOT / "ref2m_collision"), str(tmp_path)]) == 1  # not skipped beside another
    assert f"in {tmp_path} (its rows: a3c)" in capsys.readouterr().err
    assert main(["targets", str(tmp_path / "nowhere")]) == 1
    assert "no finished jobs" in capsys.readouterr().err
    assert main(["targets", str(ROOT / "ref2m_collision"), "--check"]) == 1
    assert "--check needs --readme" in capsys.readouterr().err
    with pytest.raises(ValueError, match="no finished ULTRA job to be the θ_0 null"):
        settings_rows([ROOT / "ref2m_collision"], null=tmp_path)


def _frozen_learned_skills():
    import importlib.util

    path = ROOT.parents[1] / "scripts" / "tuning" / "frozen_learned_skills.py"
    spec = importlib.util.spec_from_file_location("frozen_learned_skills", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_positive_control_is_frozen_and_the_readme_gives_its_summary():
    """The committed positive control (A3C's meta-tested sub-policies, frozen under a fresh master)
    ran five seeds with θ frozen at the ULTRA row's meta-testing, and the README's figures are what
    the script's ``--summary`` prints of those files: above θ_0 on SPL beyond noise on every seed,
    within noise on Success."""
    module = _frozen_learned_skills()
    out = ROOT / "diagnostics" / "frozen_a3c_theta"
    for seed in range(5):
        config = json.loads((out / f"seed{seed}" / "config.json").read_text())["transfer"]
        result = json.loads((out / f"seed{seed}" / "result.json").read_text())
        assert config["freeze_shared"] is True and config["seed"] == seed and result["seed"] == seed
        assert result["theta_from"] == "a3c (meta-tested)" and result["profile"] == "ref2m"
    got = module.summary(out, ROOT / "ref2m", ROOT / "ref2m_theta0")
    spl, success = got["spl_all"], got["success_all"]
    assert spl["theta_0"]["beyond_noise"] and spl["theta_0"]["higher_on"] == 5
    assert not success["theta_0"]["beyond_noise"]
    readme = " ".join((ROOT.parents[1] / "README.md").read_text().split())
    for text in (success["ours"], spl["ours"], spl["theta_0"]["theirs"], f"+{spl['theta_0']['paired']}",
                 f"power {spl['theta_0']['power']:.2f}", f"+{success['theta_0']['paired']}",
                 f"power {success['theta_0']['power']:.2f}"):
        assert text in readme, text


def test_the_paired_rows_are_each_setting_minus_its_null_and_the_control_clears_it_on_spl():
    """``paired_rows`` takes each setting's Success and SPL minus the same seed's over θ_0, leaves
    the null itself out, and puts the frozen-θ controls after the settings: A3C's frozen θ is
    above θ_0 on SPL beyond noise (its interval clears 0), the reference ULTRA's is below it."""
    from ultra_lite.experiments.targets import paired_rows

    settings = settings_rows([ROOT / "ref2m", ROOT / "ref2m_theta0"], null=ROOT / "ref2m_theta0", keys=["ultra"])
    rows = paired_rows(settings, ROOT / "ref2m_theta0", [ROOT / "diagnostics" / "frozen_a3c_theta"])
    assert [r.control for r in rows] == [False, True] and rows[0].label == "ULTRA"
    assert rows[1].label == "θ of A3C (learn from scratch), frozen (a control)" and rows[1].seeds == [0, 1, 2, 3, 4]
    ultra = settings[0]
    assert rows[0].diffs["spl"] == pytest.approx([j.spl - j.null_spl for j in ultra.jobs])
    assert rows[0].diffs["success"] == pytest.approx([j.success - j.null_success for j in ultra.jobs])
    control, null = rows[1], {j.seed: j for j in settings[1].jobs}
    for seed, d in zip(control.seeds, control.diffs["spl"]):
        result = json.loads((ROOT / "diagnostics" / "frozen_a3c_theta" / f"seed{seed}" / "result.json").read_text())
        assert d == pytest.approx(result["metrics"]["spl_all"] - null[seed].spl)
    m, h = mean_ci(control.diffs["spl"])
    assert m - h > 0
    m, h = mean_ci(rows[0].diffs["spl"])
    assert m + h < 0


def test_the_plot_draws_a_bar_and_the_seeds_a_row_and_bad_input_is_named(tmp_path, capsys):
    from ultra_lite.experiments.targets import Paired
    from ultra_lite.viz import plot_paired_differences

    rows = [Paired("a", [0, 1, 2], {"success": [1.0, 2.0, 3.0], "spl": [0.5, -0.5, 1.0]}),
            Paired("c", [0, 1], {"success": [4.0, 5.0], "spl": [2.0, 3.0]}, control=True)]
    fig = plot_paired_differences(rows)
    for key in ("success", "spl"):
        ax_bars = [c for ax in fig.axes for c in ax.get_lines() if c.get_gid() == f"paired:{key}" and c.get_marker() == "o"]
        seeds = [c for ax in fig.axes for c in ax.get_children() if c.get_gid() == f"paired:{key}:seeds"]
        assert len(ax_bars) == 2 and sorted(len(c.get_offsets()) for c in seeds) == [2, 3]
        assert sorted(float(c.get_xdata()[0]) for c in ax_bars) == (pytest.approx([2.0, 4.5]) if key == "success"
                                                                    else pytest.approx([1 / 3, 2.5]))
    assert [t.get_text() for t in fig.axes[0].get_yticklabels()] == ["a", "c"]
    with pytest.raises(ValueError, match="no rows"):
        plot_paired_differences([])
    out = tmp_path / "paired.png"
    assert main(["targets", str(ROOT / "ref2m_collision"), "--null", str(ROOT / "ref2m_theta0"), "--plot", str(out),
                 "--control", str(ROOT / "diagnostics" / "frozen_a3c_theta")]) == 0
    assert out.is_file() and out.stat().st_size > 10_000 and f"wrote {out}" in capsys.readouterr().out
    assert main(["targets", str(ROOT / "ref2m_collision"), "--plot", str(out)]) == 1
    assert "--plot and --control need --null" in capsys.readouterr().err
    assert main(["targets", str(ROOT / "ref2m_collision"), "--null", str(ROOT / "ref2m_theta0"), "--plot", str(out),
                 "--control", str(tmp_path)]) == 1
    assert f"--control {tmp_path}: no seed*/result.json" in capsys.readouterr().err
    (tmp_path / "seed0").mkdir()
    (tmp_path / "seed0" / "result.json").write_text("{not json")
    assert main(["targets", str(ROOT / "ref2m_collision"), "--null", str(ROOT / "ref2m_theta0"), "--plot", str(out),
                 "--control", str(tmp_path)]) == 1
    assert "not a frozen-θ result (JSONDecodeError" in capsys.readouterr().err


def test_the_new_seeds_confirm_the_one_spl_gain_and_the_readme_says_so():
    """``ref2m_mlr_turn25_s5_9`` is ``ref2m_mlr_turn25``'s setting on seeds 5-9, and
    ``ref2m_theta0_s5_9`` its null (θ left at θ_0 on the same seeds): the claim tested on them,
    SPL above θ_0's beyond noise, holds (higher on four of five), Success does not separate, and
    the README gives the paired figures of both the new seeds and all ten."""
    from ultra_lite.experiments.runner import load_results

    first = {r["seed"]: r for r in load_results(ROOT / "ref2m_mlr_turn25")}
    again = load_results(ROOT / "ref2m_mlr_turn25_s5_9")
    assert sorted(r["seed"] for r in again) == [5, 6, 7, 8, 9]
    assert all(r["identity"]["overrides"] == first[0]["identity"]["overrides"] for r in again)
    null, = settings_rows([ROOT / "ref2m_theta0_s5_9"], keys=["ultra"])
    assert all(j.counts == j.counts_theta_0 for j in null.jobs) and all(j.curriculum is None for j in null.jobs)
    setting, = settings_rows([ROOT / "ref2m_mlr_turn25_s5_9"], null=ROOT / "ref2m_theta0_s5_9", keys=["ultra"])
    spl = [j.spl - j.null_spl for j in setting.jobs]
    m, h = mean_ci(spl)
    assert m > h and sum(d > 0 for d in spl) == 4
    ms, hs = mean_ci([j.success - j.null_success for j in setting.jobs])
    assert abs(ms) < hs
    before, = settings_rows([ROOT / "ref2m_mlr_turn25"], null=ROOT / "ref2m_theta0", keys=["ultra"])
    m10, h10 = mean_ci(spl + [j.spl - j.null_spl for j in before.jobs])
    readme = " ".join((ROOT.parents[1] / "README.md").read_text().split())
    assert f"SPL +{m:.2f} ± {h:.2f} above θ_0, beyond noise, higher on four of five (ten seeds: +{m10:.2f} ± {h10:.2f})" in readme
