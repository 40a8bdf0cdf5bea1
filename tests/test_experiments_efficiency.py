"""The sample-efficiency verdicts (``experiments.report``: frames to reach a fraction of A3C's
final Success) on hand-built job files whose answers are worked out by hand below."""

import json
import math

import pytest

from ultra_lite.experiments.registry import METHODS
from ultra_lite.experiments.report import (
    A3C,
    ULTRA,
    console_report,
    efficiency_lines,
    efficiency_rows,
    efficiency_tables,
    efficiency_verdict,
    final_success,
    frames_to_reach,
    update_readme,
    validation_curve,
)
from ultra_lite.experiments.runner import load_results
from ultra_lite.stats import censored_values

FPU = 100
"""Frames of one update in these hand-built jobs: validations at updates 10, 20, 30, 40 are at
1,000, 2,000, 3,000 and 4,000 meta-testing frames."""


def _job(key, seed, success, updates=(10, 20, 30, 40)):
    spec = METHODS[key]
    val = [{"update": u, "success_all": s, "spl_all": s / 2} for u, s in zip(updates, success)]
    return {"method_key": key, "seed": seed, "profile": "hand", "method": spec.name, "K": spec.K,
            "metrics": {"success_all": success[-1] if success else 5.0, "spl_all": 1.0, "success_l5": 1.0,
                        "spl_l5": 1.0},
            "curve": {"iterations": [0, 20, 40], "reward": [0.0, 0.5, 1.0]},
            "config": {"profile": {"frames_per_update": FPU}},
            "transfer": {"validation": val}, "wall_time_s": 1.0, "provenance": {"git_commit": "abc"}}


# A3C's last validations are 60, 60, 60: final Success 60, so the thresholds are 30 (50 %) and 54 (90 %).
CURVES = {
    "a3c": [[20, 40, 60, 60], [20, 40, 60, 60], [30, 50, 60, 60]],   # to 30: 2000, 2000, 1000; to 54: 3000 x 3
    "ultra": [[55, 60, 60, 60]] * 3,                                   # 1000 x 3 at both levels
    "diayn": [[10, 20, 56, 56], [10, 20, 25, 25], [10, 60, 60, 60]],   # to 54: 3000, never (censored), 2000
    "curiosity": [[5, 5, 5, 5]] * 3,                                   # never reaches 30
}


@pytest.fixture
def results(tmp_path):
    d = tmp_path / "res"
    (d / "jobs").mkdir(parents=True)
    jobs = [_job(k, s, c) for k, cs in CURVES.items() for s, c in enumerate(cs)]
    # A short-budget row: one validation at 1,000 frames each; seed 2 never reaches 54.
    jobs += [_job("ultra_no_adv", s, c, updates=(10,)) for s, c in enumerate([[60], [60], [10]])]
    jobs += [_job("random", s, []) for s in range(3)]  # trains nothing: no validation curve
    for j in jobs:
        (d / "jobs" / f"{j['method_key']}__seed{j['seed']}.json").write_text(json.dumps(j))
    return d


def _rows(results_dir):
    return {level: {r.name: r for r in rows} for level, rows in efficiency_rows(load_results(results_dir)).items()}


def test_frames_to_reach_and_the_target_are_the_validations(results):
    res = load_results(results)
    frames, success = validation_curve(next(r for r in res if r["method_key"] == "a3c" and r["seed"] == 0))
    assert list(frames) == [1000, 2000, 3000, 4000] and list(success) == [20, 40, 60, 60]
    assert frames_to_reach(frames, success, 30) == 2000 and frames_to_reach(frames, success, 61) is None
    assert final_success(res, A3C) == (60.0, 3)
    rows = _rows(results)
    assert set(rows) == {0.5, 0.9}
    assert rows[0.5][A3C].threshold == 30 and rows[0.9][A3C].threshold == pytest.approx(54)
    assert rows[0.5][A3C].frames == (2000, 2000, 1000) and rows[0.9][A3C].frames == (3000, 3000, 3000)
    assert "Random" not in rows[0.5]  # no curve: named in the text instead (below)


def test_censored_seeds_are_counted_not_dropped(results):
    d = _rows(results)[0.9]["DIAYN"]
    assert d.frames == (3000, None, 2000) and d.reached == 2 and d.censored == 1
    assert d.values == [3000, 4000, 2000]  # the censored seed at its budget, a lower bound
    c = _rows(results)[0.5]["Curiosity"]
    assert c.reached == 0 and c.values == [4000, 4000, 4000]


def test_verdicts(results):
    rows = _rows(results)
    a50, a90 = rows[0.5][A3C], rows[0.9][A3C]
    # 90 %: ULTRA 1000 ± 0 against A3C 3000 ± 0, every seed reached: fewer beyond noise.
    assert efficiency_verdict(rows[0.9][ULTRA], a90) == ("fewer", "")
    # 50 %: 1000 against A3C's 1667 ± 4.303 x 577 / sqrt(3) = ± 1434: within noise.
    word, why = efficiency_verdict(rows[0.5][ULTRA], a50)
    assert word == "within noise" and "overlap" in why
    # Curiosity never reaches 30: 4000 (a lower bound) against 1667 ± 1434: more beyond noise.
    assert efficiency_verdict(rows[0.5]["Curiosity"], a50)[0] == "more"
    # 1000 ± 0 against 3000 ± 0 but one seed censored at a 1,000-frame budget: fewer is not shown.
    word, why = efficiency_verdict(rows[0.9]["ULTRA - adversarial training"], a90)
    assert word == "within noise" and "1 of 3 seeds never reached it" in why
    # ... while at 50 % every seed of that row reached 30 at 1,000 frames: 1000 ± 0 against 1667 ± 1434.
    assert efficiency_verdict(rows[0.5]["ULTRA - adversarial training"], a50)[0] == "within noise"


def test_the_report_shows_the_tables_with_ratio_and_power(results, tmp_path):
    res = load_results(results)
    md = efficiency_tables(res)
    assert "60.00 % on the fixed validation episodes" in md and "Without a validation curve" in md and "Random" in md
    assert "**90 % of A3C's final Success (54.00 % Success):**" in md
    # ULTRA at 90 %: 1,000 frames, a third of A3C's 3,000, fewer beyond noise; power at least the step.
    assert "| ULTRA | 3 of 3 | 1,000 ± 0 | 0.33 | fewer, beyond noise | 1,000 |" in md
    assert "| DIAYN | 2 of 3 | ≥ 3,000 ± 2,484 | ≥ 1.00 |" in md  # 4.303 x 1000 / sqrt(3) = 2,484
    lines = efficiency_lines(res, [ULTRA])
    assert len(lines) == 2 and "in fewer frames than A3C beyond noise" in lines[1]
    assert "Sample efficiency" in console_report(res)
    readme = tmp_path / "README.md"
    readme.write_text("# x\n")
    update_readme(results, readme)
    assert "Sample efficiency: meta-testing frames to reach A3C's final Success" in readme.read_text()


def test_without_a3c_curves_there_is_no_section(results):
    res = [r for r in load_results(results) if r["method_key"] != "a3c"]
    assert efficiency_rows(res) == {} and efficiency_tables(res) is None and efficiency_lines(res) == []
    assert math.isnan(final_success(res)[0])


def test_bad_job_files_are_clear_errors():
    job = _job("a3c", 0, [10, 20])
    job["config"]["profile"]["frames_per_update"] = None
    with pytest.raises(ValueError, match="config.profile.frames_per_update is None"):
        validation_curve(job)
    job = _job("a3c", 0, [10, 20])
    job["transfer"]["validation"][1]["update"] = "20"
    with pytest.raises(ValueError, match="'update'"):
        validation_curve(job)
    with pytest.raises(ValueError, match="level=1.5"):
        efficiency_rows([_job("a3c", 0, [10])], levels=(1.5,))


def test_censored_values():
    assert censored_values([1.0, None, 3.0], [5, 6, 7]) == ([1.0, 6.0, 3.0], 1)
    with pytest.raises(ValueError, match="one limit per value"):
        censored_values([1.0], [1, 2])


def test_the_findings_paragraph_reads_the_same_verdicts(results):
    from ultra_lite.experiments.findings import reference_findings

    text = reference_findings("efficiency", results)
    assert "A3C's final Success is 60.00 %" in text
    assert "ULTRA, 90 % of A3C's final Success (54.00 %): 3 of 3 seeds reached it" in text
    # At 90 %: of DIAYN, Curiosity, ULTRA and ULTRA - adversarial training only ULTRA is faster
    # beyond noise; Curiosity (never reaches it, 4000 ± 0 against 3000 ± 0) is slower.
    assert "At 90 %: 1 of 4 other rows reach it in fewer frames than A3C beyond noise (ULTRA), 1 in more." in text


def test_a_reference_that_never_succeeds_sets_no_threshold(tmp_path):
    res = [_job("a3c", s, [0.0, 0.0]) for s in range(2)] + [_job("ultra", s, [0.0, 5.0]) for s in range(2)]
    assert efficiency_rows(res) == {} and efficiency_lines(res) == []
    assert "0.00 %: there is no fraction of it to reach" in efficiency_tables(res)
