"""``ultra-lite reproduce`` end to end under smoke, its argument errors, and ``ultra-lite report``
on synthetic result directories (one where ULTRA wins as in the paper, one where it loses)."""

import json

import pytest

from ultra_lite.cli import main
from ultra_lite.experiments.registry import METHODS
from ultra_lite.experiments.report import END, START, claims, update_readme
from ultra_lite.experiments.runner import load_results
from ultra_lite.experiments.tables import paper_rows


def test_reproduce_smoke_table_end_to_end(tmp_path, capsys):
    out = tmp_path / "out"
    rc = main(["reproduce", "table1", "--profile", "smoke", "--workers", "1", "--out", str(out), "--no-progress"])
    assert rc == 0
    # It ends with Table 1 beside the paper's numbers, the claims' verdicts, then the files.
    printed = capsys.readouterr().out
    table = printed.index("Table 1: ours")
    verdicts = printed.index("The paper's claims here:")
    files = printed.index(f"files in {out}:")
    assert table < verdicts < files
    rows = {line.split("  ")[0]: line for line in printed[table:verdicts].splitlines()}
    for name, paper in paper_rows("table1").items():
        assert all(f"/ {p:.2f}" in rows[name] for p in paper), rows.get(name)  # ours / paper, per metric
    for c in claims(load_results(out)):
        assert f"  {c.key}: {c.verdict}." in printed[verdicts:files]
    for name in ("table1.md", "table1.csv", "summary.md", "fig3_learning_curves.png"):
        assert f"  {out / name}\n" in printed[files:]
    for name in ("table1.md", "table1.csv", "summary.md", "fig3_learning_curves.png"):
        assert (out / name).is_file(), name
    assert not (out / "table2.md").exists()
    md = (out / "table1.md").read_text()
    for row in paper_rows("table1"):
        assert f"| {row} | 1 |" in md
    assert len(list((out / "jobs").glob("*.json"))) == 5
    # Its last line: the sweep's wall time, the sum of its jobs' times, the parallel efficiency.
    last = printed.strip().splitlines()[-1]
    assert last.startswith("sweep: ") and "its 5 jobs took" in last and "on 1 worker: parallel efficiency" in last
    # Rerunning the same command recomputes nothing.
    capsys.readouterr()
    assert main(["reproduce", "table1", "--profile", "smoke", "--workers", "1", "--out", str(out), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "done " not in printed
    assert "nothing to run, all 5 jobs had finished earlier" in printed.strip().splitlines()[-1]


@pytest.mark.parametrize("args, needle", [
    (["reproduce", "table9"], "'table9'"),
    (["reproduce", "table1", "--profile", "huge"], "'huge'"),
    (["reproduce", "table1", "--methods", "ultra,ultra2"], "'ultra2'"),
    (["reproduce", "table1", "--backend", "slurm"], "'slurm'"),
])
def test_reproduce_bad_arguments_are_clear_errors(args, needle, capsys, tmp_path):
    assert main(args + ["--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert needle in err and "valid" in err
    assert not (tmp_path / "x").exists()


def test_reproduce_rejects_zero_workers(capsys):
    with pytest.raises(SystemExit):
        main(["reproduce", "table1", "--workers", "0"])
    assert "at least 1" in capsys.readouterr().err


# --------------------------------------------------------------------------- report


def _job(key, metrics, seed=0, curve=None, K=None):
    spec = METHODS[key]
    return {"method_key": key, "seed": seed, "profile": "full", "method": spec.name,
            "K": spec.K if K is None else K, "metrics": dict(zip(("success_all", "spl_all", "success_l5", "spl_l5"),
                                                                  metrics)),
            "curve": curve or {"iterations": [0, 10, 20, 30, 40, 50, 60], "reward": [0, 0, 0, 0, 0, 0, 0]},
            "wall_time_s": 60.0, "provenance": {"git_commit": "abc123"}}


def _curve(rise_at):
    its = [0, 10, 20, 30, 40, 50, 60, 70, 80, 90]
    return {"iterations": its, "reward": [0.0 if i < rise_at else 1.0 for i in its]}


def _write(dir_, jobs):
    (dir_ / "jobs").mkdir(parents=True)
    for j in jobs:
        (dir_ / "jobs" / f"{j['method_key']}__seed{j['seed']}.json").write_text(json.dumps(j))


def _paper_like(tmp_path, ultra_wins=True):
    t1 = paper_rows("table1")
    jobs = []
    for seed in (0, 1, 2):
        jitter = 0.1 * seed
        for key, rise in (("random", 0), ("a3c", 60), ("diayn", 70), ("curiosity", 60), ("ultra", 20)):
            m = [v + jitter for v in t1[METHODS[key].name]]
            if key == "ultra" and not ultra_wins:
                m = [v * 0.5 for v in m]
                rise = 80
            jobs.append(_job(key, m, seed, curve=_curve(rise) if key != "random" else None))
        for k, spl in ((4, 8.0), (5, 9.0), (6, 10.0), (8, 10.5), (9, 10.3), (10, 10.0)):
            jobs.append(_job(f"ultra_k{k}", [20 + k, spl + jitter, 15, 6], seed))
    d = tmp_path / ("win" if ultra_wins else "lose")
    _write(d, jobs)
    return d


def test_claims_hold_where_ultra_wins_as_in_the_paper(tmp_path):
    d = _paper_like(tmp_path, ultra_wins=True)
    from ultra_lite.experiments.runner import load_results

    cs = {c.key: c for c in claims(load_results(d))}
    assert all(c.holds for c in cs.values()), {k: c.text for k, c in cs.items()}
    assert "53% higher" in cs["spl_gain"].text  # (11.57 - 7.58) / 7.58 ≈ 53%


def test_claims_fail_where_ultra_loses(tmp_path):
    d = _paper_like(tmp_path, ultra_wins=False)
    from ultra_lite.experiments.runner import load_results

    cs = {c.key: c for c in claims(load_results(d))}
    assert cs["ordering"].holds is False and cs["spl_gain"].holds is False
    assert "lower than A3C" in cs["spl_gain"].text
    assert cs["convergence"].holds is False and cs["long_horizon"].holds is False


def test_report_rewrites_only_the_results_section(tmp_path):
    d = _paper_like(tmp_path)
    readme = tmp_path / "README.md"
    readme.write_text(f"# Title\n\nintro\n\n## Results\n\n{START}\nold text\n{END}\n\n## After\n\nkept\n")
    assert main(["report", "--results", str(d), "--readme", str(readme), "--check"]) == 1
    assert main(["report", "--results", str(d), "--readme", str(readme)]) == 0
    text = readme.read_text()
    assert text.startswith("# Title\n\nintro\n") and text.endswith("## After\n\nkept\n") and "old text" not in text
    section = text[text.index(START):text.index(END)]
    assert "### Table 1" in section and "| ULTRA | 3 |" in section and "±" in section
    assert "![Figure 3" in section and "win/fig3_learning_curves.png" in section
    assert "![Figure 5" in section and (d / "fig5_k_sweep.png").is_file()
    assert "**ordering: holds.**" in section and "**k_curve: holds.**" in section
    assert main(["report", "--results", str(d), "--readme", str(readme), "--check"]) == 0
    assert not update_readme(d, readme)


def test_report_states_failures_and_appends_without_markers(tmp_path):
    d = _paper_like(tmp_path, ultra_wins=False)
    readme = tmp_path / "README.md"
    readme.write_text("# Title\n")
    (d / "notes.md").write_text("We tried a larger master learning rate.\n")
    assert main(["report", "--results", str(d), "--readme", str(readme)]) == 0
    text = readme.read_text()
    assert "## Results" in text and START in text and END in text
    assert "### Notes\n\nWe tried a larger master learning rate." in text
    assert "**spl_gain: does not hold.**" in text and "**ordering: does not hold.**" in text


def test_above_random_names_only_rows_whose_intervals_clear_random(tmp_path):
    from ultra_lite.experiments.report import above_random
    from ultra_lite.experiments.runner import load_results

    assert "ULTRA (success_all, spl_all, success_l5, spl_l5)" in above_random(load_results(_paper_like(tmp_path)))
    jobs = [_job(k, [1.0 + d, 0.5 + d, 0, 0], s) for k in ("random", "a3c") for s, d in enumerate((-0.5, 0, 0.5))]
    _write(tmp_path / "flat", jobs)
    assert above_random(load_results(tmp_path / "flat")).startswith("no row's 95% interval lies above")


def test_report_writes_a_named_section_and_leaves_the_main_one(tmp_path, capsys):
    d = _paper_like(tmp_path, ultra_wins=False)
    readme = tmp_path / "README.md"
    readme.write_text(f"# Title\n\n{START}\nold main\n{END}\n\n<!-- long:start -->\nold long\n<!-- long:end -->\n")
    assert main(["report", "--results", str(d), "--readme", str(readme), "--section", "long"]) == 0
    text = readme.read_text()
    assert "old main" in text and "old long" not in text and "**spl_gain: does not hold.**" in text
    assert text.index("<!-- long:start -->") < text.index("**spl_gain") < text.index("<!-- long:end -->")
    assert main(["report", "--results", str(d), "--readme", str(readme), "--section", "long", "--check"]) == 0
    # A section whose markers are missing is an error naming them, and the README is untouched.
    assert main(["report", "--results", str(d), "--readme", str(readme), "--section", "other"]) == 2
    assert "<!-- other:start -->" in capsys.readouterr().err and readme.read_text() == text


def test_report_against_another_budget_compares_each_trained_row(tmp_path, capsys):
    """``--against``: each row both directories trained, at each budget, beyond noise or not, the
    paired change and the power; Random (nothing trained) is left out; a missing directory is an error."""
    from ultra_lite.experiments.report import budget_verdicts
    from ultra_lite.experiments.runner import load_results

    def jobs(frames, a3c_at):
        out = []
        for s, d in enumerate((-0.5, 0.0, 0.5)):
            for key, m in (("random", 8.0), ("a3c", a3c_at), ("ultra", 30.0)):
                j = _job(key, [m + d, 5.0, 3.0, 1.0], s)
                j["config"] = {"fairness": {"pretrain_frames": 0 if key != "ultra" else frames,
                                            "meta_test_frames": 0 if key == "random" else frames}}
                out.append(j)
        return out

    _write(tmp_path / "big", jobs(2_048_000, 70.0))
    _write(tmp_path / "small", jobs(1_433_600, 60.0))
    lines = budget_verdicts(load_results(tmp_path / "big"), load_results(tmp_path / "small"))
    assert len(lines) == 2 and not any("Random" in line for line in lines)
    a3c, ultra = lines
    assert a3c.startswith("**A3C (learn from scratch):** 70.00 ± 1.24 % Success (All) at 0 + 2,048,000 frames")
    assert "against 60.00 ± 1.24 % at 0 + 1,433,600: above it beyond noise" in a3c
    assert "paired on 3 seeds 10.00 ± 0.00 points" in a3c and "the seeds could tell apart 2.48 points" in a3c
    assert "within noise (the 95% intervals overlap" in ultra and "2,048,000 + 2,048,000" in ultra
    # the same budget on both sides (another setting): said once, not as two budgets
    _write(tmp_path / "same", jobs(2_048_000, 60.0))
    a3c_same = budget_verdicts(load_results(tmp_path / "big"), load_results(tmp_path / "same"))[0]
    assert "70.00 ± 1.24 % Success (All) against 60.00 ± 1.24 % there, both at 0 + 2,048,000 frames" in a3c_same
    readme = tmp_path / "README.md"
    readme.write_text("# T\n\n<!-- big:start -->\n<!-- big:end -->\n")
    assert main(["report", "--results", str(tmp_path / "big"), "--readme", str(readme), "--section", "big",
                 "--against", str(tmp_path / "small")]) == 0
    text = readme.read_text()
    assert f"### Against `{tmp_path / 'small'}`" in text and a3c in text
    assert main(["report", "--results", str(tmp_path / "big"), "--readme", str(readme), "--section", "big",
                 "--against", str(tmp_path / "none")]) == 2
    assert "against=" in capsys.readouterr().err and readme.read_text() == text


def test_report_without_results_is_a_clear_error(tmp_path, capsys):
    readme = tmp_path / "README.md"
    readme.write_text("# Title\n")
    (tmp_path / "empty" / "jobs").mkdir(parents=True)
    assert main(["report", "--results", str(tmp_path / "empty"), "--readme", str(readme)]) == 2
    assert "no finished jobs" in capsys.readouterr().err


def test_a_win_within_noise_is_not_established(tmp_path):
    from ultra_lite.experiments.runner import load_results

    # One seed, ULTRA's SPL 5% above A3C's: points the paper's way, but no interval to show it.
    one = [_job("a3c", [1.5, 0.69, 0.0, 0.0]), _job("ultra", [1.0, 0.72, 0.0, 0.0])]
    _write(tmp_path / "one", one)
    c = {c.key: c for c in claims(load_results(tmp_path / "one"))}["spl_gain"]
    assert c.holds and not c.established and c.verdict.startswith("not established")
    assert "1 seed(s)" in c.text
    # Three seeds whose intervals overlap: still not established.
    noisy = [_job("a3c", [1.5, 0.69 + d, 0, 0], s) for s, d in enumerate((-0.3, 0.0, 0.3))]
    noisy += [_job("ultra", [1.5, 0.72 + d, 0, 0], s) for s, d in enumerate((-0.3, 0.0, 0.3))]
    _write(tmp_path / "noisy", noisy)
    c = {c.key: c for c in claims(load_results(tmp_path / "noisy"))}["spl_gain"]
    assert not c.established and "intervals overlap" in c.text
    # A loss within noise is "does not hold", and says that the loss is not shown either.
    worse = [_job("a3c", [1.5, 0.72 + d, 0, 0], s) for s, d in enumerate((-0.3, 0.0, 0.3))]
    worse += [_job("ultra", [1.5, 0.69 + d, 0, 0], s) for s, d in enumerate((-0.3, 0.0, 0.3))]
    _write(tmp_path / "worse", worse)
    c = {c.key: c for c in claims(load_results(tmp_path / "worse"))}["spl_gain"]
    assert c.holds is False and "itself within noise" in c.text
    # The paper-like results separate clearly: established.
    cs = claims(load_results(_paper_like(tmp_path)))
    assert all(c.established for c in cs)
    # A K sweep whose best SPL is at K = 7 only on the means (seeds scattered by ±1): not established.
    sweep = [_job(f"ultra_k{k}" if k != 7 else "ultra", [(1.2 if k == 7 else 1.0) + d, (0.6 if k == 7 else 0.4) + d, 0, 0], s)
             for k in (4, 5, 6, 7, 8, 9, 10) for s, d in enumerate((-1.0, 0.0, 1.0))]
    _write(tmp_path / "sweep", sweep)
    c = {c.key: c for c in claims(load_results(tmp_path / "sweep"))}["k_curve"]
    assert c.holds and not c.established and "K = 7 against K = 4" in c.text


def test_readme_results_section_is_what_report_writes(monkeypatch):
    """The README's numbers come from the committed results, through `ultra-lite report`."""
    from pathlib import Path

    from ultra_lite.cli import main
    from ultra_lite.experiments.runner import budget_results_dir, load_results, reference_results_dir

    root = Path(__file__).resolve().parents[1]
    monkeypatch.chdir(root)  # the section names the results directory as the README's reader sees it
    results = reference_results_dir().parent
    # The one results section: every row at 2 M + 2 M frames a job (profile ref2m), all of one code
    # but the row added later (the blind hand-written skills: no pre-training, the sighted row's
    # meta-testing), each beside the same θ meta-tested on 15 % of the frames (data/results/low).
    from ultra_lite.experiments.registry import METHODS

    assert reference_results_dir() == results / "ref2m" and budget_results_dir() == results / "low"
    later = {"handwritten_blind"}
    assert all(METHODS[k].pretrain == "none" for k in later)
    ref, low = load_results(results / "ref2m"), load_results(results / "low")
    assert {r["profile"] for r in ref} == {"ref2m"} and {r["profile"] for r in low} == {"low"}
    codes = {}
    for r in ref + low:
        codes.setdefault(r["method_key"] in later, set()).add(r["fingerprint"])
    assert len(codes[False]) == len(codes[True]) == 1 and codes[False] != codes[True], codes
    ref_code, = codes[False]
    assert main(["report", "--results", "data/results/ref2m", "--readme", "README.md", "--against", "data/results/low",
                 "--check"]) == 0
    readme = (root / "README.md").read_text()
    assert "Generated from the result files in `data/results/ref2m`" in readme
    assert main(["report", "--results", "data/results/low", "--readme", "README.md", "--section", "low",
                 "--check"]) == 0
    # Table 2's generator rows with the Done prior, beside themselves without it
    prior = load_results(results / "ref2m_done_prior")
    assert {r["method_key"] for r in prior} == {"a3c_random_gen", "a3c_handcrafted_gen"}
    assert {r["fingerprint"] for r in prior} == {ref_code}
    assert main(["report", "--results", "data/results/ref2m_done_prior", "--readme", "README.md", "--section",
                 "generators", "--against", "data/results/ref2m", "--check"]) == 0
    # Random, A3C and ULTRA at ten times full's budget (profile long), of an earlier commit
    assert {r["profile"] for r in load_results(results / "long")} == {"long"}
    assert {r["method_key"] for r in load_results(results / "long")} == {"random", "a3c", "ultra"}
    assert main(["report", "--results", "data/results/long", "--readme", "README.md", "--section", "long",
                 "--check"]) == 0
    assert "ref2m_rerun" not in readme and "rerun:start" not in readme


def test_the_done_prior_rows_were_pretrained_as_the_kit_now_pretrains_them():
    """``data/results/ref2m_done_prior`` was made at the reference results' commit with the Done
    prior as an override; today that setting is the rows' default, so each job's recorded
    pre-training config is what ``job_configs`` gives now, and the prior is all it changed."""
    from pathlib import Path

    from ultra_lite.algos.baselines import IMAGE_GOAL_DONE_KL
    from ultra_lite.experiments.runner import load_results, reference_results_dir

    root = reference_results_dir().parent
    ref = {(r["method_key"], r["seed"]): r for r in load_results(root / "ref2m")}
    for r in load_results(root / "ref2m_done_prior"):
        section = r["config"]["method"]["pretrain"]
        assert r["identity"]["overrides"] == {f"{section}.a2c.done_kl_coef": IMAGE_GOAL_DONE_KL}
        recorded, now = _pretrain_settings(r)
        assert recorded == now, r["method_key"]
        before = ref[r["method_key"], r["seed"]]["config"]["pretrain"]["settings"]
        assert {k for k in recorded if recorded[k] != before[k]} == {"a2c"}
        assert {k for k in recorded["a2c"] if recorded["a2c"][k] != before["a2c"][k]} == {"done_kl_coef"}
        assert r["config"]["transfer"] == ref[r["method_key"], r["seed"]]["config"]["transfer"]
        # and the pre-training did not collapse: longer episodes than an immediate Done, some successes
        pre = r["pretrain"]
        assert pre["frames"] / pre["episodes"] > 3 and pre["success_rate"] > 0, r["method_key"]
    assert Path(root / "ref2m_done_prior" / "notes.md").is_file()


LATER_FIELDS = {"collision_penalty": 0.0}
"""Algorithm 1's fields made after every committed ULTRA run, at the value that leaves a run as
it was (an opt-in test of a cause each)."""


def _pretrain_settings(result: dict) -> tuple[dict, dict]:
    """``(the pre-training settings a job recorded, today's for the same method, profile and seed)``,
    both as the job's JSON holds them; today's without :data:`LATER_FIELDS`, once checked to be at
    the values that change nothing."""
    import json
    from dataclasses import asdict

    from ultra_lite.experiments.methods import job_configs

    recorded = result["config"]["pretrain"]["settings"]
    now = json.loads(json.dumps(asdict(job_configs(result["method_key"], result["profile"], result["seed"]).pretrain)))
    for k in (k for k in LATER_FIELDS if k in now and k not in recorded):  # Algorithm 1's configs only
        assert now.pop(k) == LATER_FIELDS[k], k
    return recorded, now


def _ultra_beside(name: str, against: str, overrides: dict, section: str, monkeypatch):
    """The five ULTRA rows of ``data/results/<name>``, each made with ``overrides`` at the profile of
    ``data/results/<against>`` and meta-tested as the same seed's ULTRA there; its ``notes.md``
    exists and its README section (``section``) is what ``report --against`` writes. Returns
    ``(rows, the against directory's ULTRA rows by seed)``."""
    from ultra_lite.cli import main
    from ultra_lite.experiments.runner import load_results, reference_results_dir

    root = reference_results_dir().parent
    ref = {r["seed"]: r for r in load_results(root / against) if r["method_key"] == "ultra"}
    rows = load_results(root / name)
    assert sorted(r["seed"] for r in rows) == [0, 1, 2, 3, 4] and {r["method_key"] for r in rows} == {"ultra"}
    for r in rows:
        assert r["identity"]["overrides"] == overrides and r["profile"] == ref[r["seed"]]["profile"]
        assert r["config"]["transfer"] == ref[r["seed"]]["config"]["transfer"]
    assert (root / name / "notes.md").is_file()
    monkeypatch.chdir(root.parents[1])  # the section names the results directory as the README's reader sees it
    assert main(["report", "--results", f"data/results/{name}", "--readme", "README.md", "--section", section,
                 "--against", f"data/results/{against}", "--check"]) == 0
    return rows, ref


def test_the_turn_rows_are_the_reference_ultra_but_for_the_min_turn(monkeypatch):
    """``data/results/ref2m_turn90`` is the row "ULTRA" with ``generator_min_turn = 90`` given as an
    override, every other setting the reference results' (and today's default) for the same seed;
    its README section is what ``report`` writes, and its skill report says what its notes say."""

    from ultra_lite.experiments.runner import reference_results_dir
    from ultra_lite.experiments.skills import load_skill_report

    root = reference_results_dir().parent
    turns, ref = _ultra_beside("ref2m_turn90", "ref2m", {"ultra.generator_min_turn": 90}, "turns", monkeypatch)
    for r in turns:
        recorded, now = _pretrain_settings(r)
        added = {k: now.pop(k) for k in set(now) - set(recorded)}
        # fields made since, at the values that ask what the run asked
        assert added == {"generator_turn_share": 1.0, "generator_turn_at_start": False}
        assert {k for k in now if now[k] != recorded[k]} == {"generator_min_turn"} and now["generator_min_turn"] == 0
        before = ref[r["seed"]]["config"]["pretrain"]["settings"]
        assert {k for k in set(recorded) | set(before) if recorded.get(k) != before.get(k)} == {"generator_min_turn"}
    counts = [j["theta"]["counts"] for j in load_skill_report(root / "ref2m_turn90")["jobs"]]
    assert len(counts) == 5 and all(c["left_turner"] and c["right_turner"] and c["mover"] >= 2 for c in counts)
    before = [j["theta"]["counts"] for j in load_skill_report(root / "ref2m")["jobs"] if j["method"] == "ultra"]
    assert len(before) == 5 and not any(c["right_turner"] for c in before)


def test_the_turn_in_place_rows_are_the_reference_ultra_but_for_the_turn_rule(monkeypatch):
    """``data/results/ref2m_turn_in_place`` is the row "ULTRA" with ``generator_turn_at_start`` on a
    0.35 share of the tasks, given as overrides, every other setting the reference results' for
    the same seed; its logs record the rule task by task, and its skill report and curriculum are
    what its notes say: turners on four seeds of five (seed 4 has no right turner), fewer targets
    at another position than the reference's."""

    from ultra_lite.algos.ultra import meta_training_stats
    from ultra_lite.experiments.runner import reference_results_dir
    from ultra_lite.experiments.skills import load_skill_report
    from ultra_lite.runs import RunDir

    root = reference_results_dir().parent
    overrides = {"ultra.generator_turn_at_start": True, "ultra.generator_turn_share": 0.35}
    rows, ref = _ultra_beside("ref2m_turn_in_place", "ref2m", overrides, "in-place", monkeypatch)
    changed = {"generator_turn_at_start", "generator_turn_share"}
    for r in rows:
        recorded, now = _pretrain_settings(r)
        assert {k for k in now if now[k] != recorded[k]} == changed
        before = ref[r["seed"]]["config"]["pretrain"]["settings"]
        assert {k for k in before if recorded[k] != before[k]} == set()  # the reference's every field
        assert {k: recorded[k] for k in set(recorded) - set(before)} == {  # and the fields made since
            "generator_min_turn": 0, "generator_turn_at_start": True, "generator_turn_share": 0.35}
        job = f"ultra__seed{r['seed']}"
        stats = meta_training_stats(RunDir(root / "ref2m_turn_in_place" / "runs" / job / "pretrain").read_log("meta_train"))
        assert 0.3 < stats["turn_task_share"] < 0.45 and stats["other_position_share"] < 0.85
        ref_log = RunDir(root / "ref2m" / "runs" / job / "pretrain").read_log("meta_train")
        assert meta_training_stats(ref_log)["other_position_share"] > 0.9
    jobs = sorted(load_skill_report(root / "ref2m_turn_in_place")["jobs"], key=lambda j: j["job"])
    counts = [j["theta"]["counts"] for j in jobs]
    both = [bool(c["left_turner"] and c["right_turner"] and c["mover"] >= 2) for c in counts]
    assert both == [True, True, True, True, False]


def test_the_32_update_rows_are_the_reference_ultra_at_its_frames_but_for_the_per_task_budget(monkeypatch):
    """``data/results/ref2m_w24`` is the row "ULTRA" with W = 24, J = 8 over 200 tasks in
    meta-batches of 8 (the same 25 outer steps), given as overrides: every other setting the
    reference results' for the same seed, the pre-training's frames the profile's, and its learner
    succeeds more often one action away than the reference's did."""

    import numpy as np

    from ultra_lite.experiments.report import job_frames
    from ultra_lite.experiments.runner import reference_results_dir
    from ultra_lite.runs import RunDir

    root = reference_results_dir().parent
    overrides = {"ultra.warmup_updates": 24, "ultra.joint_updates": 8, "ultra.num_tasks": 200, "ultra.meta_batch": 8}
    rows, ref = _ultra_beside("ref2m_w24", "ref2m", overrides, "updates", monkeypatch)
    changed = {k.split(".")[1] for k in overrides}
    for r in rows:
        recorded, now = _pretrain_settings(r)
        assert {k for k in now if now[k] != recorded[k]} == changed
        assert job_frames(r) == job_frames(ref[r["seed"]]) == (2_048_000, 2_048_000)
        near = []
        for d in (root / "ref2m_w24", root / "ref2m"):
            log = RunDir(d / "runs" / f"ultra__seed{r['seed']}" / "pretrain").read_log("meta_train")
            near.append(np.mean([x["learner/success_rate"] for x in log if x["generator/distance"] == 1]))
        assert near[0] > 0.75 > near[1], near


def test_the_collision_rows_are_the_reference_ultra_but_for_the_penalty(monkeypatch):
    """``data/results/ref2m_collision`` is the row "ULTRA" with ``collision_penalty = 0.1`` given as
    an override, every other setting the reference results' for the same seed; its logs' tasks
    sit elsewhere than the start, and its skill report is what its notes say: both turners on four
    seeds of five (seed 4 has none, nor had its θ_0), where the reference ULTRA has them on none."""
    from ultra_lite.algos.ultra import meta_training_stats
    from ultra_lite.experiments.runner import reference_results_dir
    from ultra_lite.experiments.skills import load_skill_report
    from ultra_lite.runs import RunDir

    root = reference_results_dir().parent
    rows, ref = _ultra_beside("ref2m_collision", "ref2m", {"ultra.collision_penalty": 0.1}, "collision", monkeypatch)
    for r in rows:
        recorded, now = _pretrain_settings(r)
        assert recorded["collision_penalty"] == 0.1 and now["collision_penalty"] == 0.0
        assert {k for k in now if now[k] != recorded[k]} == {"collision_penalty"}
        before = ref[r["seed"]]["config"]["pretrain"]["settings"]
        assert {k for k in before if recorded[k] != before[k]} == set()
        log = RunDir(root / "ref2m_collision" / "runs" / f"ultra__seed{r['seed']}" / "pretrain").read_log("meta_train")
        assert meta_training_stats(log)["other_position_share"] >= 0.8
    both = [c["mover"] >= 2 and c["left_turner"] >= 1 and c["right_turner"] >= 1
            for c in (j["theta"]["counts"] for j in load_skill_report(root / "ref2m_collision")["jobs"])]
    assert both == [True, True, True, True, False]
    # the same θs at the low-resource budget: the pre-training these jobs ran, shared job for job
    low, _ = _ultra_beside("low_collision", "low", {"ultra.collision_penalty": 0.1}, "collision-low", monkeypatch)
    for r in low:
        shared = r["pretrain"].pop("shared_from")
        assert shared.endswith(f"ref2m_collision/runs/ultra__seed{r['seed']}")
        mine = {x["seed"]: x for x in rows}[r["seed"]]["pretrain"]
        assert r["pretrain"] == mine and r["profile"] == "low"


def test_the_w24_collision_rows_are_the_two_tried_settings_together(monkeypatch):
    """``data/results/ref2m_w24_collision`` is the row "ULTRA" with the settings of ``ref2m_w24``
    and of ``ref2m_collision`` together, given as overrides, every other setting the reference
    results' for the same seed; its logs' targets sit elsewhere, the distance rises on every job,
    and its skill report is what its notes say: two movers and both turners on seeds 0, 2 and 3."""
    from ultra_lite.algos.ultra import meta_training_stats
    from ultra_lite.experiments.runner import reference_results_dir
    from ultra_lite.experiments.skills import load_skill_report
    from ultra_lite.runs import RunDir

    root = reference_results_dir().parent
    overrides = {"ultra.warmup_updates": 24, "ultra.joint_updates": 8, "ultra.num_tasks": 200, "ultra.meta_batch": 8,
                 "ultra.collision_penalty": 0.1}
    rows, ref = _ultra_beside("ref2m_w24_collision", "ref2m", overrides, "updates-collision", monkeypatch)
    changed = {k.split(".")[1] for k in overrides}
    for r in rows:
        recorded, now = _pretrain_settings(r)
        assert {k for k in now if now[k] != recorded[k]} == changed
        before = ref[r["seed"]]["config"]["pretrain"]["settings"]
        assert {k for k in before if recorded[k] != before[k]} == changed - {"collision_penalty"}
        log = RunDir(root / "ref2m_w24_collision" / "runs" / f"ultra__seed{r['seed']}" / "pretrain").read_log("meta_train")
        stats = meta_training_stats(log)
        assert len(log) == 200 and stats["other_position_share"] >= 0.8 and stats["distance_trend"] > 0
    both = [c["mover"] >= 2 and c["left_turner"] >= 1 and c["right_turner"] >= 1
            for c in (j["theta"]["counts"] for j in load_skill_report(root / "ref2m_w24_collision")["jobs"])]
    assert both == [True, False, True, True, False]


@pytest.mark.parametrize("name, overrides", [
    ("ref2m_ent0", {"ultra.a2c.entropy_coef": 0.0}),
    ("ref2m_mlr", {"ultra.master_lr": 0.01}),
    ("ref2m_mlr_ent0", {"ultra.a2c.entropy_coef": 0.0, "ultra.master_lr": 0.01}),
    ("ref2m_mlr_ent0_w8", {"ultra.a2c.entropy_coef": 0.0, "ultra.master_lr": 0.01, "ultra.warmup_updates": 8,
                           "ultra.joint_updates": 8}),
    ("ref2m_mlr_ent0_turn25", {"ultra.a2c.entropy_coef": 0.0, "ultra.master_lr": 0.01,
                               "ultra.generator_turn_at_start": True, "ultra.generator_turn_share": 0.25}),
])
def test_the_entropy_and_master_rows_change_only_meta_trainings_task_loops(name, overrides):
    """``data/results/ref2m_ent0``, ``ref2m_mlr``, ``ref2m_mlr_ent0``, ``ref2m_mlr_ent0_w8`` and
    ``ref2m_mlr_ent0_turn25`` are the row "ULTRA" with the entropy bonus off, each task's master
    stepping at 1e-2, both, both with W = J = 8, and both with tasks of turning in place on a
    quarter of the tasks, in Algorithm 1's task loops, given as overrides; meta-testing (its bonus,
    its master's step) and every other setting are the reference results' for the same seed. Their
    notes hold on the logs: the reference's and the bonus-less masters choose near evenly and their
    sub-policies grow alike; the faster master decides, and its sub-policies end less alike than
    the reference's on every seed, and with twice the joint updates more alike than with four; the
    turn tasks' share of the tasks is about the one asked for."""
    from dataclasses import asdict

    from ultra_lite.algos.ultra import MetaTrainConfig, meta_training_stats
    from ultra_lite.experiments.runner import load_results, reference_results_dir
    from ultra_lite.runs import RunDir

    root = reference_results_dir().parent
    ref = {r["seed"]: r for r in load_results(root / "ref2m") if r["method_key"] == "ultra"}
    rows = load_results(root / name)
    assert sorted(r["seed"] for r in rows) == [0, 1, 2, 3, 4] and {r["method_key"] for r in rows} == {"ultra"}
    assert (root / name / "notes.md").is_file()

    def stats(directory, seed):
        return meta_training_stats(RunDir(root / directory / "runs" / f"ultra__seed{seed}" / "pretrain").read_log("meta_train"))

    changed = {k.split(".")[1] for k in overrides}
    defaults = asdict(MetaTrainConfig())
    for r in rows:
        assert r["identity"]["overrides"] == overrides and r["profile"] == ref[r["seed"]]["profile"]
        assert r["config"]["transfer"] == ref[r["seed"]]["config"]["transfer"]  # meta-testing as the reference's
        recorded, before = r["config"]["pretrain"]["settings"], ref[r["seed"]]["config"]["pretrain"]["settings"]
        # fields added since the reference results count at their defaults there
        assert {k for k in recorded if recorded[k] != before.get(k, defaults.get(k))} == changed
        assert recorded["a2c"] == {**before["a2c"], **({"entropy_coef": 0.0} if "a2c" in changed else {})}
        mine, theirs = stats(name, r["seed"]), stats("ref2m", r["seed"])
        assert theirs["option_share_max"] < 0.18 and theirs["jsd_last"] < theirs["jsd_first"] - 0.05
        if "ultra.master_lr" in overrides:
            assert mine["option_share_max"] > 0.25 and mine["jsd_last"] > theirs["jsd_last"]
            if "ultra.joint_updates" in overrides:
                assert mine["jsd_last"] < stats("ref2m_mlr_ent0", r["seed"])["jsd_last"]
        else:
            assert mine["option_share_max"] < 0.18 and mine["jsd_last"] < mine["jsd_first"]
        if "ultra.generator_turn_share" in overrides:
            assert abs(mine["turn_task_share"] - overrides["ultra.generator_turn_share"]) < 0.08
        else:
            assert mine.get("turn_task_share") is None


def test_the_null_rows_meta_test_theta_0_as_the_reference_ultra_meta_tests_its_theta(monkeypatch):
    """``data/results/ref2m_theta0`` is the row "ULTRA" with its pre-training cut to one task at
    β = 1e-9 (θ stays θ_0: the skill report finds every θ equal to its θ_0) and the reference
    ULTRA's meta-testing exactly; its README section is what ``report`` writes and names the
    5,120 pre-training frames it ran, not the profile's budget. ``low_theta0`` is the same null at
    the low-resource budget, beside the reference θs meta-tested so."""
    from ultra_lite.experiments.report import job_frames
    from ultra_lite.experiments.runner import reference_results_dir
    from ultra_lite.experiments.skills import load_skill_report

    root = reference_results_dir().parent
    null_overrides = {"ultra.num_tasks": 1, "ultra.reptile_beta": 1e-9}
    null, ref = _ultra_beside("ref2m_theta0", "ref2m", null_overrides, "null", monkeypatch)
    for r in null:
        assert r["pretrain"]["tasks"] == 1 and job_frames(r) == (5120, 2_048_000)
        assert job_frames(ref[r["seed"]]) == (2_048_000, 2_048_000)
    for j in load_skill_report(root / "ref2m_theta0")["jobs"]:
        assert j["theta"]["counts"] == j["theta_0"]["counts"], j["job"]
        for a, b in zip(j["theta"]["subpolicies"], j["theta_0"]["subpolicies"], strict=True):  # float32 noise apart
            assert a["action_mix"] == pytest.approx(b["action_mix"], abs=1e-5)
    assert "54.98 ± 3.36 % Success (All) at 5,120 + 2,048,000 frames" in (root.parents[1] / "README.md").read_text()
    low, _ = _ultra_beside("low_theta0", "low", null_overrides, "null-low", monkeypatch)
    assert {r["profile"] for r in low} == {"low"}


def _fake_pixel_job(method, seed, profile, run_dir):
    """A stand-in for ``run_method`` (a real pixel job renders every pose of ~50 scenes first: a
    minute under smoke): the row's label, fixed figures and its config's perception."""
    from ultra_lite.experiments.methods import job_config
    from ultra_lite.experiments.profiles import get_profile
    from ultra_lite.experiments.registry import get_method

    spec = get_method(method)
    return {"method": spec.name, "K": spec.K, "metrics": {"success_all": 10.0 + seed, "spl_all": 5.0,
                                                          "success_l5": 4.0, "spl_l5": 2.0},
            "config": {"perception": job_config(spec, get_profile(profile), seed)["perception"]}}


def test_the_perception_ablation_is_its_own_sweep_and_table(tmp_path, capsys, monkeypatch):
    """``reproduce pixels`` runs the two pixel rows into their own directory, records the sweep's
    wall time, and writes the ablation table (not Table 1 or 2); beside the feature rows it shows both."""
    import ultra_lite.experiments.methods as methods
    from ultra_lite.experiments.report import ABLATION_TITLE, render_ablation

    monkeypatch.setattr(methods, "run_method", _fake_pixel_job)
    out = tmp_path / "pixels"
    assert main(["reproduce", "pixels", "--profile", "full", "--seeds", "3", "--workers", "1", "--out", str(out),
                 "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "2 methods x 3 seeds = 6 jobs" in printed and ABLATION_TITLE in printed
    res = load_results(out)
    assert sorted({r["method_key"] for r in res}) == ["a3c_pixels", "ultra_pixels"]
    assert {r["config"]["perception"]["perception"] for r in res} == {"pixels"}
    assert not (out / "table1.md").exists() and not (out / "table2.md").exists()
    md = (out / "pixels.md").read_text()
    assert "| A3C from pixels | pixels | 3 | 11.00 ± 2.48 |" in md and "| ULTRA from pixels | pixels | 3 |" in md
    assert "| ULTRA | features | 0 | not run" in md
    summary = (out / "summary.md").read_text()
    assert f"## {ABLATION_TITLE}" in summary and "Sweep wall time:" in summary and "6 jobs" in summary
    # With the feature rows in the same results, both are shown
    feats = [_job("a3c", [19.0, 7.0, 9.0, 4.0]), _job("ultra", [27.0, 11.0, 20.0, 8.0])]
    md, csv_text = render_ablation(res + feats)
    assert "| ULTRA | features | 1 | 27.00 |" in md and "not run" not in md
    assert csv_text.splitlines()[0].startswith("method,perception,seeds,success_all_mean")
    assert render_ablation(feats) is None  # no pixel row: no table


def test_seeds_as_a_list_run_exactly_those_seeds(tmp_path, capsys, monkeypatch):
    """``--seeds 3,4`` adds seeds to a directory without touching (or rerunning) seeds 0..2."""
    import ultra_lite.experiments.methods as methods

    monkeypatch.setattr(methods, "run_method", _fake_pixel_job)
    out = tmp_path / "pixels"
    assert main(["reproduce", "pixels", "--profile", "full", "--seeds", "3,4", "--workers", "1", "--out", str(out),
                 "--no-progress"]) == 0
    assert "2 methods x 2 seeds (3, 4) = 4 jobs" in capsys.readouterr().out
    assert sorted(p.name for p in (out / "jobs").glob("*.json")) == [
        "a3c_pixels__seed3.json", "a3c_pixels__seed4.json", "ultra_pixels__seed3.json", "ultra_pixels__seed4.json"]


def test_an_ablation_directory_judges_its_pairs_not_the_papers_claims(tmp_path):
    """The perception ablation run with its feature twins into its own directory: no Table 1 of
    two rows and no verdict on the paper's claims, but each pair compared, beyond noise or not."""
    from ultra_lite.experiments.findings import reference_findings
    from ultra_lite.experiments.report import ablation_only, console_report, write_outputs

    rows = {"a3c": ("A3C (learn from scratch)", 50.0), "a3c_pixels": ("A3C from pixels", 10.0),
            "ultra": ("ULTRA", 30.0), "ultra_pixels": ("ULTRA from pixels", 28.0), "random": ("Random", 9.0)}
    (tmp_path / "jobs").mkdir()
    for key, (name, base) in rows.items():
        for seed in range(3):
            metrics = {"success_all": base + seed, "spl_all": 5.0, "success_l5": 4.0, "spl_l5": 2.0}
            (tmp_path / "jobs" / f"{key}__seed{seed}.json").write_text(json.dumps(
                {"method_key": key, "method": name, "seed": seed, "profile": "full", "K": 7, "metrics": metrics}))
    res = load_results(tmp_path)
    assert ablation_only(res) and not ablation_only([r for r in res if "pixels" not in r["method_key"]])
    write_outputs(tmp_path, "pixels")
    assert not (tmp_path / "table1.md").exists() and (tmp_path / "pixels.md").is_file()
    summary = (tmp_path / "summary.md").read_text()
    assert "Which of the paper's claims" not in summary
    assert "**A3C (learn from scratch) on features vs A3C from pixels:** 51.00 against 11.00 % Success (All), above it " \
           "beyond noise; the seeds could tell apart 4.97 points" in summary  # 2 × t(2)·1/√3 = 4.97
    assert "ULTRA on features vs ULTRA from pixels:** 31.00 against 29.00 % Success (All), above it within noise" \
        in summary
    assert "**Random:** 10.00 ± 2.48 % Success (All); above it beyond noise: ULTRA from pixels; not above it " \
           "beyond noise: A3C from pixels." \
        in summary
    printed = console_report(res)
    assert "Each row against its twin:" in printed and "The paper's claims" not in printed
    text = reference_findings("pixels", tmp_path)
    assert "A3C (learn from scratch) on the frozen features 51.00 ± 2.48 % (3 seeds) against A3C from pixels" in text
    assert "features − pixels on 3 paired seeds: 40.00 ± 0.00 points" in text
    assert "Random: 10.00 ± 2.48 % (3 seeds); above it beyond noise: ULTRA from pixels; not beyond noise: " \
           "A3C from pixels." in text
