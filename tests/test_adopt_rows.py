"""scripts/adopt_rows.py: a rerun's rows take their places in a results directory; the jobs they
replace, with their files, skill entries and left-out lists, move aside, and nothing else moves."""

import importlib.util
import json
from pathlib import Path

import pytest

from ultra_lite.experiments.runner import load_results
from ultra_lite.experiments.skills import load_skill_report

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("adopt_rows", ROOT / "scripts" / "adopt_rows.py")
adopt_rows = importlib.util.module_from_spec(spec)
spec.loader.exec_module(adopt_rows)

REAL = json.loads((ROOT / "data" / "results" / "ref2m" / "skills.json").read_text())
"""A committed skill report: its header and one ULTRA entry are the fakes' templates."""
ENTRY = next(e for e in REAL["jobs"] if e["job"] == "ultra__seed0")


def _results_dir(root: Path, jobs: dict, left_out=(), sweeps=1) -> Path:
    """A results directory of ``jobs`` (key -> Success): each job's JSON, a run directory with a
    log, a skill entry, and the given ``LEFT_OUT.txt`` lines."""
    (root / "jobs").mkdir(parents=True)
    for key, success in jobs.items():
        method, seed = key.split("__seed")
        (root / "jobs" / f"{key}.json").write_text(json.dumps({
            "method_key": method, "seed": int(seed), "profile": "smoke", "method": method.upper(), "K": None,
            "metrics": {"success_all": success, "spl_all": success / 2, "success_l5": 1.0, "spl_l5": 0.5},
            "wall_time_s": 1.0, "provenance": {"git_commit": root.name}}))
        (root / "runs" / key).mkdir(parents=True)
        (root / "runs" / key / "test.json").write_text(json.dumps({"from": root.name}))
    entries = [dict(ENTRY, job=k, method=k.split("__seed")[0], seed=int(k.split("__seed")[1]), **{"from": root.name})
               for k in jobs]
    (root / "skills.json").write_text(json.dumps(dict(REAL, source=str(root), jobs=entries)))
    (root / "LEFT_OUT.txt").write_text("header\n" + "".join(f"{line}\t10\n" for line in left_out))
    (root / "sweeps.jsonl").write_text("".join(json.dumps({"jobs": len(jobs), "n": i}) + "\n" for i in range(sweeps)))
    return root


def test_the_rows_replace_their_jobs_and_the_replaced_move_aside(tmp_path, capsys):
    target = _results_dir(tmp_path / "ref", {"a3c__seed0": 50.0, "ultra__seed0": 30.0, "ultra__seed1": 31.0},
                          left_out=["runs/a3c__seed0/big.pt", "runs/ultra__seed0/big.pt", ".lock"])
    rows = _results_dir(tmp_path / "next", {"ultra__seed0": 40.0, "ultra__seed1": 41.0, "ultra_k4__seed0": 42.0},
                        left_out=["runs/ultra__seed0/other.pt", "runs/ultra__seed2/unfinished.pt"])
    aside = tmp_path / "aside"
    assert adopt_rows.main([str(rows), str(target), str(aside)]) == 0
    assert "3 jobs (1 new); 2 replaced jobs moved" in capsys.readouterr().out
    now = {(r["method_key"], r["seed"]): r["metrics"]["success_all"] for r in load_results(target)}
    assert now == {("a3c", 0): 50.0, ("ultra", 0): 40.0, ("ultra", 1): 41.0, ("ultra_k4", 0): 42.0}
    assert {(r["method_key"], r["seed"]): r["metrics"]["success_all"] for r in load_results(aside)} == {
        ("ultra", 0): 30.0, ("ultra", 1): 31.0}
    # each job's files go with it, and the rerun's directory keeps its own
    assert json.loads((target / "runs" / "ultra__seed0" / "test.json").read_text()) == {"from": "next"}
    assert json.loads((target / "runs" / "a3c__seed0" / "test.json").read_text()) == {"from": "ref"}
    assert json.loads((aside / "runs" / "ultra__seed1" / "test.json").read_text()) == {"from": "ref"}
    assert len(load_results(rows)) == 3 and (rows / "runs" / "ultra__seed0").is_dir()
    # the skill entries and the left-out lists follow their jobs; an unfinished job's stays behind
    entries = {e["job"]: e["from"] for e in load_skill_report(target)["jobs"]}
    assert entries == {"a3c__seed0": "ref", "ultra__seed0": "next", "ultra__seed1": "next", "ultra_k4__seed0": "next"}
    assert {e["job"]: e["from"] for e in load_skill_report(aside)["jobs"]} == {"ultra__seed0": "ref",
                                                                              "ultra__seed1": "ref"}
    listed = {line.split("\t")[0] for line in (target / "LEFT_OUT.txt").read_text().splitlines()[1:]}
    assert listed == {"runs/a3c__seed0/big.pt", ".lock", "runs/ultra__seed0/other.pt"}
    assert {line.split("\t")[0] for line in (aside / "LEFT_OUT.txt").read_text().splitlines()[1:]} == {
        "runs/ultra__seed0/big.pt"}
    # the sweeps' records: the target's own, then the rerun's, each naming where it ran
    sweeps = [json.loads(line) for line in (target / "sweeps.jsonl").read_text().splitlines()]
    assert len(sweeps) == 2 and "into" not in sweeps[0] and sweeps[1]["into"] == str(rows)
    assert (target / "summary.md").is_file() and not (aside / "summary.md").exists()


def test_a_rerun_measured_with_another_probe_is_refused_before_anything_moves(tmp_path):
    target = _results_dir(tmp_path / "ref", {"ultra__seed0": 30.0})
    rows = _results_dir(tmp_path / "next", {"ultra__seed0": 40.0})
    report = json.loads((rows / "skills.json").read_text())
    (rows / "skills.json").write_text(json.dumps(dict(report, probe=dict(report["probe"], seed=1))))
    with pytest.raises(SystemExit, match="probe differs"):
        adopt_rows.main([str(rows), str(target), str(tmp_path / "aside")])
    assert load_results(target)[0]["metrics"]["success_all"] == 30.0 and not (tmp_path / "aside" / "jobs").exists()


def test_a_directory_without_jobs_is_refused(tmp_path):
    (tmp_path / "ref" / "jobs").mkdir(parents=True)
    with pytest.raises(SystemExit, match="not a results directory"):
        adopt_rows.main([str(tmp_path / "nowhere"), str(tmp_path / "ref"), str(tmp_path / "aside")])
