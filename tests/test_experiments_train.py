"""``ultra-lite train METHOD`` is one job of the sweep: the same run directory, file for file and
record for record, as ``reproduce``'s ``runs/<method>__seed<S>/`` (conftest.smoke_sweep);
``transfer DIR`` finishes a run stopped after pre-training; ``evaluate DIR`` gives the figures the
job recorded."""

import json
from pathlib import Path

import pytest

from ultra_lite import records as R
from ultra_lite.algos.ultra import TIMING_KEYS
from ultra_lite.cli import main
from ultra_lite.experiments.methods import job_configs, job_of
from ultra_lite.experiments.registry import METHODS


def _files(path: Path) -> list[str]:
    return sorted(str(p.relative_to(path)) for p in path.rglob("*") if p.is_file() and p.name != R.LOCK)


def _strip(log: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in TIMING_KEYS and k != "charts/fps"} for r in log]


def test_train_then_transfer_is_the_sweeps_job(smoke_sweep, tmp_path, capsys):
    ref = smoke_sweep / "runs" / "ultra__seed0"
    out = tmp_path / "ultra"
    assert main(["train", "ultra", "--profile", "smoke", "--seed", "0", "--no-transfer", "--quiet",
                 "--out", str(out)]) == 0
    assert R.checkpoint_path(out, R.PRETRAIN_FINAL).is_file() and not (out / R.TEST).exists()
    assert main(["transfer", str(out), "--quiet"]) == 0
    assert "test: Success" in capsys.readouterr().out
    assert _files(out) == _files(ref)
    assert R.job_config(out) == R.job_config(ref)
    assert _strip(R.read_tasks(out)) == _strip(R.read_tasks(ref)) != []
    assert _strip(R.read_transfer(out)) == _strip(R.read_transfer(ref)) != []
    mine, theirs = R.read_test(out), R.read_test(ref)
    assert mine["records"] == theirs["records"]
    for key in ("method", "metrics", "per_category", "curve", "config", "transfer"):
        assert mine["result"][key] == theirs["result"][key], key
    # A finished job: train with the same arguments resumes to its result, doing nothing.
    before = (out / R.TEST).read_bytes()
    assert main(["train", "ultra", "--profile", "smoke", "--seed", "0", "--quiet", "--out", str(out)]) == 0
    assert (out / R.TEST).read_bytes() == before


def test_train_takes_any_registered_method_and_profile(capsys):
    with pytest.raises(SystemExit):
        main(["train", "no_such_method", "--profile", "smoke"])
    err = capsys.readouterr().err
    assert "invalid choice: 'no_such_method'" in err and all(k in err for k in METHODS)
    with pytest.raises(SystemExit):
        main(["train", "ultra", "--profile", "no_such_profile"])
    assert "invalid choice: 'no_such_profile'" in capsys.readouterr().err
    # Every row's configs come from the one profile table.
    for key in METHODS:
        cfg = job_configs(key, "smoke", seed=3)
        assert cfg.transfer.seed == 3 and (cfg.pretrain is None or cfg.pretrain.seed == 3)


def test_evaluate_a_run_directory_gives_the_figures_it_recorded(smoke_sweep, tmp_path):
    job = smoke_sweep / "runs" / "ultra__seed0"
    spec, prof, seed = job_of(job)
    assert (spec.key, prof.name, seed) == ("ultra", "smoke", 0)
    assert main(["evaluate", str(job), "--split", "test", "--json", str(tmp_path / "test.json")]) == 0
    ev, test = json.loads((tmp_path / "test.json").read_text()), R.read_test(job)
    assert [{k: r[k] for k in test["records"][0]} for r in ev["records"]] == test["records"]
    assert ev["summary"] == test["result"]["metrics"]
    assert all(len(r["poses"]) == len(r["options"]) + 1 for r in ev["records"])  # trajectories, for view --episodes
    assert main(["evaluate", str(job), "--split", "val", "--json", str(tmp_path / "val.json")]) == 0
    side = json.loads(R.checkpoint_path(job).with_suffix(".json").read_text())
    assert json.loads((tmp_path / "val.json").read_text())["summary"] == side["val"]  # the selection's figures
    assert main(["evaluate", str(job), "--split", "val", "--limit", "3", "--json", str(tmp_path / "v3.json")]) == 0
    assert json.loads((tmp_path / "v3.json").read_text())["summary"]["n_all"] == 3


def test_every_committed_reference_job_is_read_as_its_profile():
    """``evaluate`` and ``transfer`` read a job's method, profile and seed from its config.json:
    each committed reference run directory must still match the profile table (fields renamed
    since it was written included, ``methods.PROFILE_RENAMES``)."""
    from ultra_lite.experiments.methods import job_of
    from ultra_lite.experiments.runner import reference_results_dir

    runs = sorted((reference_results_dir() / "runs").iterdir())
    assert runs
    for run in runs:
        spec, prof, seed = job_of(run)
        assert f"{spec.key}__seed{seed}" == run.name and prof.name == "ref2m"
