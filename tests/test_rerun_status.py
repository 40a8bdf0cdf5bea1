"""scripts/rerun_status.py: how far a rerun has come, read from its jobs."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _script():
    spec = importlib.util.spec_from_file_location("rerun_status", ROOT / "scripts" / "rerun_status.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_it_counts_the_seeds_finished_of_those_each_row_needs(tmp_path, capsys):
    (tmp_path / "jobs").mkdir()
    for key, seed, success in (("a3c", 0, 62.7), ("a3c", 1, 57.3), ("ultra_pixels", 2, 40.0)):
        (tmp_path / "jobs" / f"{key}__seed{seed}.json").write_text(json.dumps(
            {"method_key": key, "method": key, "seed": seed, "metrics": {"success_all": success}, "wall_time_s": 120.0}))
    assert _script().main([str(tmp_path)]) == 0
    out = capsys.readouterr().out
    lines = {line.split()[0]: line for line in out.splitlines() if line[:1].isalpha() and " of " in line}
    assert lines["a3c"].split()[1:4] == ["2", "of", "5"] and "62.7, 57.3" in lines["a3c"]
    assert lines["ultra_pixels"].split()[1:4] == ["1", "of", "3"]
    assert lines["random"].split()[1:4] == ["0", "of", "5"]
    assert "job-minutes spent: 6;" in out
    assert "jobs made by code None" in out and "not this checkout's code" in out  # made-up jobs: no fingerprint


def test_the_algorithm_1_rows_are_those_the_rows_script_reruns(tmp_path, capsys):
    from ultra_lite.experiments.registry import METHODS

    rows = _script().needed("algorithm1")
    assert {"ultra", "ultra_no_adv", "ultra_no_hier", "ultra_finetune", "ultra_k4", "ultra_k10", "ultra_pixels"} <= set(rows)
    assert not {"a3c", "handwritten", "a3c_pixels", "ultra_first"} & set(rows)
    assert all(METHODS[k].pretrain == "ultra" for k in rows) and rows["ultra_pixels"] == 3
    (tmp_path / "jobs").mkdir()
    assert _script().main([str(tmp_path), "--rows", "algorithm1"]) == 0
    printed = {line.split()[0] for line in capsys.readouterr().out.splitlines() if " 0 of " in line}
    assert printed == set(rows)  # no job finished: every row it needs, at 0 seeds


def test_a_flat_learners_log_prints_without_the_action_mixes(tmp_path, capsys):
    """The "− hierarchical policy" row meta-trains a flat learner: no sub-policies, so no mix drift."""
    import shutil

    src = ROOT / "data" / "results" / "ref2m"
    job = "ultra_no_hier__seed0"
    (tmp_path / "jobs").mkdir()
    shutil.copy(src / "jobs" / f"{job}.json", tmp_path / "jobs")
    (tmp_path / "runs" / job / "pretrain").mkdir(parents=True)
    shutil.copy(src / "runs" / job / "pretrain" / "meta_train.jsonl", tmp_path / "runs" / job / "pretrain")
    assert _script().main([str(tmp_path)]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith(f"{job}: "))
    assert "mix_drift_ratio –" in line and "frontier_share 0." in line and "test Success" in line
