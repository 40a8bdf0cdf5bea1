"""The CLI against an adversarial user: one writer per run directory, no orphaned sweep workers,
unsafe output paths and bad seeds refused before anything is written, a torn log line dropped on
resume, a refused resume that changes nothing, and the package's errors in one line."""

import dataclasses
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from ultra_lite.cli import main, package_errors
from ultra_lite.experiments.methods import job_config, job_configs
from ultra_lite.experiments.profiles import get_profile
from ultra_lite.experiments.registry import get_method
from ultra_lite.runs import LOCK_FILE, RunDir, RunDirLocked, acquire_lock, locked, release_lock

ROOT = Path(__file__).resolve().parents[1]
SMOKE_TRAIN = ["train", "ultra", "--profile", "smoke", "--quiet", "--no-transfer"]


def _job_dir(path: Path, method: str = "ultra", profile: str = "smoke", seed: int = 0) -> RunDir:
    """A job's run directory as `ultra-lite train` starts it (its config.json), no work done."""
    run = RunDir(path)
    run.init("job", job_config(get_method(method), get_profile(profile), seed))
    return run


def _holder(path: Path):
    """A second process that holds the lock of run directory ``path`` until it is killed."""
    script = textwrap.dedent(f"""
        import sys, time
        from ultra_lite.runs import acquire_lock
        acquire_lock({str(path)!r})
        print("held", flush=True)
        time.sleep(120)
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.stdout.readline().strip() == "held"
    return proc


def _files(path: Path) -> dict:
    return {str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}


# --------------------------------------------------------------------------- 1: one writer per run directory


@pytest.mark.parametrize("command", ["train", "reproduce"])
def test_a_second_writer_is_refused_naming_the_holders_pid(tmp_path, capsys, command):
    out = tmp_path / "run"
    proc = _holder(out)
    try:
        before = _files(out)
        args = SMOKE_TRAIN if command == "train" else ["reproduce", "table1", "--profile", "smoke", "--no-progress",
                                                       "--workers", "1"]
        assert main(args + ["--out", str(out)]) == 1
        err = capsys.readouterr().err
        assert f"PID {proc.pid}" in err and "another process is writing this run directory" in err
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
        assert _files(out) == before  # nothing written beside the holder
    finally:
        proc.kill()
        proc.wait()


def test_a_sweep_job_whose_run_directory_is_held_is_refused(tmp_path):
    from test_experiments_runner import counting_job

    from ultra_lite.experiments.runner import Job, run_sweep

    job = Job("aa", 0, "smoke")
    proc = _holder(tmp_path / "runs" / job.key)
    try:
        with pytest.raises(RunDirLocked, match=f"PID {proc.pid}"):
            run_sweep([job], counting_job, tmp_path, workers=1, progress=False)
        assert not (tmp_path / "runs" / job.key / "calls").exists()
    finally:
        proc.kill()
        proc.wait()


def test_a_dead_processs_lock_is_taken_over_and_a_lock_is_released_on_exit(tmp_path):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    run = tmp_path / "run"
    run.mkdir()
    (run / LOCK_FILE).write_text(f"{dead.pid}\n")  # left by a process killed while it wrote the run
    with locked(run):
        RunDir(run).init("stage", {"a": 1})
        assert (run / LOCK_FILE).read_text() == f"{os.getpid()}\n"
        # Another process is refused while this one holds it ...
        probe = [sys.executable, "-c", f"from ultra_lite.runs import acquire_lock; acquire_lock({str(run)!r})"]
        res = subprocess.run(probe, capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
        assert res.returncode != 0 and f"PID {os.getpid()}" in res.stderr
    # ... and takes it once it is released (a bare flock: no need to import torch again).
    assert not (run / LOCK_FILE).exists()
    bare = (f"import fcntl, os; fd = os.open({str(run / LOCK_FILE)!r}, os.O_RDWR | os.O_CREAT); "
            "fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)")
    res = subprocess.run([sys.executable, "-c", bare], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert acquire_lock(run)  # that process exited: the kernel dropped its lock
    release_lock(run)


# --------------------------------------------------------------------------- 2: no orphans


def _children(pid: int) -> list[int]:
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"  # a zombie has exited; only its parent's wait is missing


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc (Linux)")
def test_sweep_workers_die_with_a_killed_sweep(tmp_path):
    script = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(ROOT / 'tests')!r})
        from test_experiments_runner import counting_job
        from ultra_lite.experiments.runner import Job, run_sweep
        run_sweep([Job("kk", s, "smoke") for s in range(2)], counting_job, {str(tmp_path)!r}, workers=2, progress=False)
    """)
    env = {**os.environ, "FAKE_JOB_SLEEP": "60", "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-c", script], env=env)
    workers = []
    try:
        deadline = time.time() + 60
        while time.time() < deadline and not all((tmp_path / "runs" / f"kk__seed{s}" / "calls").exists() for s in (0, 1)):
            time.sleep(0.05)
        workers = _children(proc.pid)
        assert len(workers) >= 2  # both jobs are running, each in a worker
        proc.send_signal(signal.SIGKILL)  # the sweep alone, as `kill -9 PID` does
        proc.wait()
        deadline = time.time() + 5
        while time.time() < deadline and any(_alive(w) for w in workers):
            time.sleep(0.05)
        assert not [w for w in workers if _alive(w)]
        assert not list((tmp_path / "jobs").glob("*.json"))  # and wrote nothing after the kill
    finally:
        for w in workers:
            if _alive(w):
                os.kill(w, signal.SIGKILL)


# --------------------------------------------------------------------------- 4: unsafe output paths


def test_unsafe_output_paths_are_refused_before_anything_is_written(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    afile = tmp_path / "a_file"
    afile.write_text("keep me")
    other = tmp_path / "notes"
    other.mkdir()
    (other / "thesis.tex").write_text("keep me too")
    before = _files(tmp_path)
    for args, needle in [
        (SMOKE_TRAIN + ["--out", ""], "an empty path"),
        (SMOKE_TRAIN + ["--out", "   "], "an empty path"),
        (SMOKE_TRAIN + ["--out", "/"], "the filesystem root"),
        (SMOKE_TRAIN + ["--out", str(afile)], "exists and is not a directory"),
        (SMOKE_TRAIN + ["--out", str(afile / "run")], "is not a directory"),
        (["reproduce", "table1", "--profile", "smoke", "--out", ""], "an empty path"),
        (["evaluate", "--checkpoint", "x.pt", "--json", str(other)], "is a directory"),
        (["evaluate", "--checkpoint", "x.pt", "--json", str(afile / "e.json")], "is not a directory"),
        (["evaluate", "--checkpoint", "x.pt", "--json", ""], "an empty path"),
    ]:
        with pytest.raises(SystemExit) as e:
            main(args)
        assert e.value.code == 2, args
        assert needle in capsys.readouterr().err, args
    # A directory of other files is not a run directory: refused, not filled.
    assert main(SMOKE_TRAIN + ["--out", str(other)]) == 1
    assert "is not a run directory" in capsys.readouterr().err
    assert main(["reproduce", "table1", "--profile", "smoke", "--out", str(other)]) == 2
    assert "is not a run directory" in capsys.readouterr().err
    assert _files(tmp_path) == before and sorted(os.listdir(tmp_path)) == ["a_file", "notes"]


# --------------------------------------------------------------------------- 5: a torn log line


def test_a_torn_last_log_line_is_dropped_on_resume(tmp_path):
    from ultra_lite.algos.ultra import meta_train

    cfg = dataclasses.replace(job_configs("ultra", "smoke").pretrain, num_tasks=3)
    meta_train(cfg, tmp_path, stop_after=2, progress=False)
    log = tmp_path / "meta_train.jsonl"
    good = log.read_text()
    log.write_text(good + good.splitlines()[0][:25])  # killed while appending a third record
    assert len(RunDir(tmp_path).read_log("meta_train")) == 2
    meta_train(cfg, tmp_path, progress=False)  # resumes instead of raising JSONDecodeError
    recs = [json.loads(line) for line in log.read_text().splitlines()]
    assert len(recs) == cfg.num_tasks and log.read_text().startswith(good)


def test_a_corrupt_log_line_before_the_last_is_an_error_naming_it(tmp_path):
    run = RunDir(tmp_path)
    run.log_path("s").write_text('{"a": 1}\n{"a": \n{"a": 3}\n')
    with pytest.raises(ValueError, match=r"s.jsonl, line 2: not valid JSON"):
        run.read_log("s")
    run.log_path("s").write_text('{"a": 1}\n{"a": 2}\n{"a"')
    run.truncate_log("s", 5)
    assert run.log_path("s").read_text() == '{"a": 1}\n{"a": 2}\n'


# --------------------------------------------------------------------------- 6: a refused resume changes nothing


def test_a_refused_resume_changes_nothing(tmp_path, capsys):
    out = tmp_path / "run"
    _job_dir(out)  # a smoke job, started
    before = _files(out)
    assert main(["train", "ultra", "--profile", "quick", "--quiet", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "holds another job config" in err
    assert _files(out) == before  # config.json byte for byte, and nothing added
    # A run directory of another kind (a notebook's meta_train(cfg, out)) is refused too, unchanged.
    nb = tmp_path / "notebook_run"
    RunDir(nb).init("meta_train", job_configs("ultra", "smoke").pretrain)
    before = _files(nb)
    assert main(SMOKE_TRAIN + ["--out", str(nb)]) == 1
    assert "a run directory of another kind" in capsys.readouterr().err
    assert _files(nb) == before


def test_a_resume_with_another_seed_changes_nothing(tmp_path, capsys):
    out = tmp_path / "run"
    _job_dir(out, seed=0)
    before = _files(out)
    assert main(SMOKE_TRAIN + ["--seed", "1", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "another job config" in err and "'seed'" in err
    assert _files(out) == before


# --------------------------------------------------------------------------- 7: seeds


@pytest.mark.parametrize("args, needle", [
    (SMOKE_TRAIN + ["--seed", "-1"], "-1: a seed is an integer from 0"),
    (SMOKE_TRAIN + ["--seed", "1.5"], "'1.5' is not an integer"),
    (SMOKE_TRAIN + ["--seed", "x"], "'x' is not an integer"),
    (SMOKE_TRAIN + ["--seed", str(2**32)], "a seed is an integer from 0 to 4294967295"),
    (["evaluate", "--checkpoint", "x.pt", "--seed", "-1"], "a seed is an integer"),
    (["demo", "--seed", "-7"], "a seed is an integer"),  # every command's --seed (ultra_lite.cli.SHARED_TYPES)
    (["reproduce", "table1", "--profile", "smoke", "--seeds", "0,-3"], "--seeds '0,-3': -3: must be at least 0"),
    (["reproduce", "table1", "--profile", "smoke", "--seeds", "3,x"], "'x' is not an integer"),
    (["reproduce", "table1", "--profile", "smoke", "--seeds", "3,3"], "give each seed once"),
    (["reproduce", "table1", "--profile", "smoke", "--seeds", "0"], "--seeds N runs the seeds 0..N-1"),
    (["reproduce", "table1", "--profile", "smoke", "--seeds", "-2"], "must be at least 1"),
])
def test_bad_seeds_are_argparse_errors_and_make_no_run_directory(args, needle, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as e:
        main(args)
    assert e.value.code == 2
    assert needle in capsys.readouterr().err
    assert not list(tmp_path.iterdir())  # not even runs/


# --------------------------------------------------------------------------- 11: one line per error


def test_the_packages_errors_are_one_line_and_debug_shows_the_traceback(tmp_path, capsys):
    ckpt = tmp_path / "policy.pt"
    ckpt.write_bytes(b"not a checkpoint")
    ckpt.with_suffix(".json").write_text("{}")
    sweep_job = tmp_path / "job"
    RunDir(sweep_job).init("job", {"method": "a3c"})
    notebook_run = tmp_path / "trained"
    RunDir(notebook_run).init("meta_train", job_configs("ultra", "smoke").pretrain)
    started = tmp_path / "started"
    _job_dir(started)
    for args, needle in [
        (["evaluate", "--checkpoint", str(tmp_path / "missing.pt")], "missing.pt: no such checkpoint"),  # CheckpointError
        (["evaluate", "--checkpoint", str(ckpt)], "schema None"),  # CheckpointError
        (["demo", "--scene", "no_such_scene", "--out", str(tmp_path / "d")], "unknown scene 'no_such_scene'"),  # SceneError
        (["transfer", str(notebook_run)], "not a run directory of `ultra-lite train` or `reproduce`"),  # ValueError
        (["transfer", str(sweep_job)], "job settings lack ['method.key', 'profile.name', 'seed']"),  # ValueError
        (["transfer", str(started)], "no pre-training checkpoint"),  # FileNotFoundError
        (["evaluate", str(started)], "no transfer_best checkpoint yet"),  # FileNotFoundError
        (["evaluate", str(started), "--checkpoint", str(ckpt)], "one of the two"),  # ValueError
    ]:
        assert main(args) == 1, args
        err = capsys.readouterr().err
        assert err.startswith("ultra-lite: error: ") and needle in err, (args, err)
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    with pytest.raises(Exception, match="no such checkpoint"):
        main(["evaluate", "--checkpoint", str(tmp_path / "missing.pt"), "--debug"])
    with pytest.raises(Exception, match="no such checkpoint"):
        main(["--debug", "evaluate", "--checkpoint", str(tmp_path / "missing.pt")])
    errors = package_errors()
    try:
        from ultra_lite.perception.encoder import EncoderError
    except ImportError:
        pass
    else:
        assert issubclass(EncoderError, errors)


def test_transfer_or_evaluate_of_a_missing_or_foreign_directory_is_an_argparse_error(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    for command in ("transfer", "evaluate"):
        for src, needle in [(tmp_path / "nope", "no such run directory"), (tmp_path / "empty", "no config.json")]:
            with pytest.raises(SystemExit) as e:
                main([command, str(src)])
            assert e.value.code == 2 and needle in capsys.readouterr().err


def test_a_run_directory_removed_and_made_again_in_one_process_is_locked_again(tmp_path):
    import shutil

    run = tmp_path / "run"
    with locked():
        RunDir(run).init("stage", {"a": 1})
        shutil.rmtree(run)  # e.g. a notebook that starts its run again
        RunDir(run).init("stage", {"a": 1})
        assert (run / LOCK_FILE).read_text() == f"{os.getpid()}\n"
    assert not (run / LOCK_FILE).exists()
