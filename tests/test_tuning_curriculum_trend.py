"""scripts/tuning/curriculum_trend.py: the permutation tests behind the curriculum claim."""

import importlib.util
import json
from pathlib import Path

import numpy as np

_PATH = Path(__file__).resolve().parents[1] / "scripts" / "tuning" / "curriculum_trend.py"
_spec = importlib.util.spec_from_file_location("curriculum_trend", _PATH)
ct = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(ct)


def test_a_rising_series_is_significant_and_a_falling_one_is_not():
    rng = np.random.default_rng(1)
    up = np.arange(60) * 0.05 + rng.normal(0, 0.5, 60)
    s, p = ct.trend(up, np.random.default_rng(0), n=500)
    assert 100 * 0.03 < s < 100 * 0.07 and p < 0.01
    s, p = ct.trend(-up, np.random.default_rng(0), n=500)
    assert s < 0 and p > 0.99


def test_pooling_weak_rises_gives_power_that_one_run_lacks():
    rng = np.random.default_rng(5)
    runs = [np.arange(40) * 0.01 + rng.normal(0, 0.6, 40) for _ in range(6)]
    ps = [ct.trend(y, np.random.default_rng(0), n=400)[1] for y in runs]
    s, p = ct.pooled_trend(runs, np.random.default_rng(0), n=400)
    assert s > 0 and p < 0.01 and np.median(ps) > 0.1  # most runs alone show nothing


def test_pooled_test_ignores_differences_in_level_between_runs():
    rng = np.random.default_rng(3)
    # flat within each run, very different levels: concatenated, the series would look like a trend
    runs = [rng.normal(level, 0.3, 30) for level in (1.0, 5.0, 9.0)]
    _, p = ct.pooled_trend(runs, np.random.default_rng(0), n=400)
    assert p > 0.05


def test_main_prints_per_run_and_pooled_lines(tmp_path, capsys):
    logs = []
    for seed in range(2):
        rng = np.random.default_rng(seed)
        path = tmp_path / f"run{seed}.jsonl"
        path.write_text("".join(json.dumps({"generator/steps": 5 + 0.1 * t + rng.normal(), "generator/distance": 1.0,
                                            "learner/success_rate": 0.1}) + "\n" for t in range(20)))
        logs.append(str(path))
    assert ct.main([*logs, "--pooled"]) == 0
    out = capsys.readouterr().out
    assert out.count("tasks\n") == 2 and "pooled over 2 runs (40 tasks)" in out


def test_pooled_needs_two_runs(tmp_path):
    path = tmp_path / "one.jsonl"
    path.write_text("".join(json.dumps({"generator/steps": t, "generator/distance": 1.0,
                                        "learner/success_rate": 0.1}) + "\n" for t in range(12)))
    assert ct.main([str(path), "--pooled"]) == 2
