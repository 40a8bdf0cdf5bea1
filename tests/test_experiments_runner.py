"""The sweep runner: resumes after a kill without recomputing finished jobs; dask backend."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from ultra_lite.experiments.runner import Job, load_results, load_sweeps, result_path, run_sweep

ROOT = Path(__file__).resolve().parents[1]


def counting_job(method, seed, profile, run_dir):
    """A stand-in job: counts its calls in the run dir, sleeps a little, returns fixed metrics."""
    calls = Path(run_dir) / "calls"
    calls.write_text(str(int(calls.read_text()) + 1 if calls.exists() else 1))
    time.sleep(float(os.environ.get("FAKE_JOB_SLEEP", "0")))
    v = 10.0 * seed + len(method)
    return {"method": method.upper(), "metrics": {"success_all": v, "spl_all": v / 2, "success_l5": v / 3, "spl_l5": v / 4}}


def test_local_sweep_writes_results_and_skips_finished(tmp_path):
    jobs = [Job("aa", s, "smoke") for s in range(3)]
    res = run_sweep(jobs, counting_job, tmp_path, workers=1, progress=False)
    assert [r["metrics"]["success_all"] for r in res] == [2.0, 12.0, 22.0]
    assert all("git_commit" in r["provenance"] and "wall_time_s" in r for r in res)
    mtimes = [result_path(tmp_path, j).stat().st_mtime_ns for j in jobs]
    run_sweep(jobs, counting_job, tmp_path, workers=1, progress=False)
    assert [result_path(tmp_path, j).stat().st_mtime_ns for j in jobs] == mtimes
    assert all((tmp_path / "runs" / j.key / "calls").read_text() == "1" for j in jobs)
    assert len(load_results(tmp_path)) == 3


def test_resume_after_kill_keeps_finished_jobs(tmp_path):
    script = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(ROOT / 'tests')!r})
        from test_experiments_runner import counting_job
        from ultra_lite.experiments.runner import Job, run_sweep
        run_sweep([Job("bb", s, "smoke") for s in range(4)], counting_job, {str(tmp_path)!r}, workers=1, progress=False)
    """)
    env = {**os.environ, "FAKE_JOB_SLEEP": "0.6"}
    proc = subprocess.Popen([sys.executable, "-c", script], env=env, start_new_session=True)
    deadline = time.time() + 60
    while time.time() < deadline and not result_path(tmp_path, Job("bb", 0, "smoke")).exists():
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done_before = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "jobs").glob("*.json")}
    assert 1 <= len(done_before) < 4
    subprocess.run([sys.executable, "-c", script], env={**env, "FAKE_JOB_SLEEP": "0"}, check=True)
    after = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "jobs").glob("*.json")}
    assert len(after) == 4
    for name, mtime in done_before.items():
        assert after[name] == mtime  # finished jobs were not recomputed
        key = name.removesuffix(".json")
        assert (tmp_path / "runs" / key / "calls").read_text() == "1"
    assert not list((tmp_path / "jobs").glob(".*.tmp"))  # no half-written files


def test_a_finished_jobs_lock_left_by_a_kill_is_cleared_on_resume(tmp_path):
    """A kill between a job's result and the release of its run directory's lock leaves a ``.lock``
    whose lock died with the process; the next sweep skips the finished job and removes the file.
    A lock still held (here by this process) is left alone."""
    from ultra_lite.runs import LOCK_FILE, acquire_lock, release_lock

    jobs = [Job("aa", s, "smoke") for s in range(2)]
    run_sweep(jobs, counting_job, tmp_path, workers=1, progress=False)
    dead = tmp_path / "runs" / jobs[0].key / LOCK_FILE
    dead.write_text("999999\n")  # what a killed process leaves: the file, no lock on it
    live = tmp_path / "runs" / jobs[1].key
    acquire_lock(live)  # this process holds it, as a live writer would
    try:
        run_sweep(jobs, counting_job, tmp_path, workers=1, progress=False)
        assert not dead.exists() and (live / LOCK_FILE).is_file()
    finally:
        release_lock(live)
    assert all((tmp_path / "runs" / j.key / "calls").read_text() == "1" for j in jobs)  # nothing ran again


def test_bad_arguments_are_clear_errors(tmp_path):
    with pytest.raises(ValueError, match="backend='slurm'"):
        run_sweep([Job("aa", 0, "smoke")], counting_job, tmp_path, backend="slurm", progress=False)
    with pytest.raises(ValueError, match="workers=0"):
        run_sweep([Job("aa", 0, "smoke")], counting_job, tmp_path, workers=0, progress=False)
    assert not list(tmp_path.iterdir())  # refused before anything was written
    (tmp_path / "jobs").mkdir()
    (tmp_path / "jobs" / "zz__seed0.json").write_text("{not json")
    with pytest.raises(ValueError, match="corrupt result file"):
        load_results(tmp_path)


def test_dask_backend_runs_a_two_job_sweep(tmp_path):
    pytest.importorskip("dask.distributed")
    jobs = [Job("cc", s, "smoke") for s in range(2)]
    res = run_sweep(jobs, counting_job, tmp_path, workers=2, backend="dask", progress=False)
    assert sorted(r["seed"] for r in res) == [0, 1]
    assert json.loads(result_path(tmp_path, jobs[1]).read_text())["metrics"]["success_all"] == 12.0


def test_the_committed_reference_results_hold_both_tables():
    """Every row of Tables 1 and 2 and the rows beyond the paper at five seeds; the K sweep's rows
    at five and the pixel rows at three once they have run, and until then ``notes.md`` says they
    are still running (and stops saying so once every row is in)."""
    from ultra_lite.experiments.registry import TABLES
    from ultra_lite.experiments.runner import reference_results_dir

    ref = reference_results_dir()
    results = load_results(ref)
    assert ref.name == "ref2m" and {r["profile"] for r in results} == {"ref2m"}
    seeds = {}
    for r in results:
        seeds.setdefault(r["method_key"], set()).add(r["seed"])
    done = set(TABLES["table1"]) | set(TABLES["table2"]) | set(TABLES["beyond"])
    assert all(seeds.get(k) == set(range(5)) for k in done), {k: seeds.get(k) for k in done}
    wanted = {**{k: 5 for k in TABLES["fig5"]}, **{k: 3 for k in TABLES["pixels"] if k not in done}}
    running = [k for k, n in wanted.items() if len(seeds.get(k, ())) < n]
    assert ("**Still running:**" in (ref / "notes.md").read_text()) == bool(running), running


def test_finished_jobs_of_other_code_are_run_again_and_kept_aside(tmp_path, capsys):
    jobs = [Job("dd", s, "smoke") for s in range(2)]
    run_sweep(jobs, counting_job, tmp_path, workers=1, progress=False, fingerprint="aaaa")
    old = result_path(tmp_path, jobs[0]).read_text()
    assert json.loads(old)["fingerprint"] == "aaaa"
    assert (tmp_path / "runs" / jobs[0].key / "fingerprint.txt").read_text().split()[0] == "aaaa"
    # the same code: nothing reruns
    run_sweep(jobs, counting_job, tmp_path, workers=1, progress=False, fingerprint="aaaa")
    assert all((tmp_path / "runs" / j.key / "calls").read_text() == "1" for j in jobs)
    # other code: every job reruns from scratch; the old results and run dirs are moved, not lost
    res = run_sweep(jobs, counting_job, tmp_path, workers=1, progress=True, fingerprint="bbbb")
    assert [r["fingerprint"] for r in res] == ["bbbb", "bbbb"]
    assert all((tmp_path / "runs" / j.key / "calls").read_text() == "1" for j in jobs)  # a fresh run dir
    stale = tmp_path / "stale" / "aaaa"
    assert (stale / "jobs" / f"{jobs[0].key}.json").read_text() == old
    assert (stale / "runs" / jobs[0].key / "calls").read_text() == "1"
    captured = capsys.readouterr()
    assert "2 finished jobs were made by other code or data (dd__seed0, dd__seed1)" in captured.out + captured.err
    # the sweep record counts as already done only what was not run again
    assert [s["already_done"] for s in load_sweeps(tmp_path)] == [0, 2, 0]


def test_a_half_finished_job_of_other_code_starts_afresh(tmp_path):
    job = Job("ee", 0, "smoke")
    run_dir = tmp_path / "runs" / job.key
    run_dir.mkdir(parents=True)
    (run_dir / "checkpoint.pt").write_text("made by older code")  # no fingerprint.txt: unknown code
    (run_dir / "calls").write_text("5")
    run_sweep([job], counting_job, tmp_path, workers=1, progress=False, fingerprint="cccc")
    assert (run_dir / "calls").read_text() == "1" and not (run_dir / "checkpoint.pt").exists()
    assert (tmp_path / "stale" / "unknown" / "runs" / job.key / "checkpoint.pt").read_text() == "made by older code"


def test_a_result_without_a_fingerprint_is_stale(tmp_path):
    job = Job("ff", 0, "smoke")
    (tmp_path / "jobs").mkdir()
    result_path(tmp_path, job).write_text(json.dumps({"method": "FF", "seed": 0, "metrics": {}}))
    res = run_sweep([job], counting_job, tmp_path, workers=1, progress=False, fingerprint="dddd")
    assert res[0]["fingerprint"] == "dddd" and res[0]["metrics"]["success_all"] == 2.0
    assert (tmp_path / "stale" / "unknown" / "jobs" / f"{job.key}.json").is_file()


def test_the_code_fingerprint_follows_the_source_and_the_data(tmp_path):
    from ultra_lite.provenance import code_fingerprint

    (tmp_path / "ultra_lite").mkdir()
    (tmp_path / "ultra_lite" / "a.py").write_text("x = 1\n")
    (tmp_path / "ultra_lite" / "notes.txt").write_text("not code")
    (tmp_path / "data" / "episodes").mkdir(parents=True)
    (tmp_path / "data" / "episodes" / "val.json").write_text("[]")
    fp = code_fingerprint(tmp_path)
    assert len(fp) == 16 and code_fingerprint(tmp_path) == fp
    (tmp_path / "ultra_lite" / "notes.txt").write_text("still not code")
    assert code_fingerprint(tmp_path) == fp
    (tmp_path / "data" / "episodes" / "val.json").write_text("[1]")
    fp2 = code_fingerprint(tmp_path)
    assert fp2 != fp
    (tmp_path / "ultra_lite" / "a.py").write_text("x = 2\n")
    assert code_fingerprint(tmp_path) not in (fp, fp2)
    assert code_fingerprint() == code_fingerprint()  # the real tree


def test_a_run_directory_of_other_code_is_not_resumed(tmp_path, monkeypatch):
    from ultra_lite import provenance
    from ultra_lite.runs import RunDir

    run = RunDir(tmp_path / "run")
    run.init("stage", {"a": 1})
    run.init("stage", {"a": 1})  # the same code and settings: resumable
    body = json.loads((tmp_path / "run" / "config.json").read_text())
    assert body["fingerprint"] == provenance.code_fingerprint()
    monkeypatch.setattr(provenance, "code_fingerprint", lambda root=None: "0000000000000000")
    with pytest.raises(ValueError, match="made by other code or data .*resuming it would mix the two"):
        run.init("stage", {"a": 1})
    assert json.loads((tmp_path / "run" / "config.json").read_text()) == body  # nothing lost


def test_the_exercises_students_edit_do_not_change_the_fingerprint(tmp_path):
    from ultra_lite.provenance import code_fingerprint

    (tmp_path / "ultra_lite" / "exercises").mkdir(parents=True)
    (tmp_path / "ultra_lite" / "core.py").write_text("x = 1\n")
    fp = code_fingerprint(tmp_path)
    (tmp_path / "ultra_lite" / "exercises" / "nb01.py").write_text("answer = 42\n")
    assert code_fingerprint(tmp_path) == fp


def test_the_package_fingerprint_is_the_code_this_process_loaded(tmp_path, monkeypatch):
    """Editing a file while a run goes on changes neither what it records nor whether its next
    stage resumes: ``code_fingerprint()`` hashes the package tree once per process."""
    from ultra_lite import provenance
    from ultra_lite.runs import RunDir

    (tmp_path / "ultra_lite").mkdir()
    (tmp_path / "ultra_lite" / "a.py").write_text("x = 1\n")
    monkeypatch.setattr(provenance, "ROOT", tmp_path)
    monkeypatch.setattr(provenance, "_loaded", None)
    fp = provenance.code_fingerprint()
    run = RunDir(tmp_path / "run")
    run.init("meta_train", {"a": 1})
    (tmp_path / "ultra_lite" / "a.py").write_text("x = 2\n")  # an edit during the run
    assert provenance.code_fingerprint() == fp != provenance.code_fingerprint(tmp_path)
    run.init("transfer", {"b": 2})  # the next stage of the same run still resumes
    assert json.loads((tmp_path / "run" / "config.json").read_text())["fingerprint"] == fp
    monkeypatch.setattr(provenance, "_loaded", None)  # a new process sees the edit
    with pytest.raises(ValueError, match="made by other code or data"):
        run.init("transfer", {"b": 2})


def fingerprint_job(method, seed, profile, run_dir):
    from ultra_lite.provenance import code_fingerprint
    from ultra_lite.runs import RunDir

    RunDir(run_dir).init("stage", {"seed": seed})
    return {"method": method, "metrics": {"success_all": 1.0}, "seen": code_fingerprint()}


def test_a_sweeps_jobs_record_the_sweeps_fingerprint(tmp_path):
    from ultra_lite.provenance import code_fingerprint

    before = code_fingerprint()
    jobs = [Job("m", 0, "smoke")]
    res = run_sweep(jobs, fingerprint_job, tmp_path, workers=1, progress=False, fingerprint="eeee")
    assert res[0]["seen"] == res[0]["fingerprint"] == "eeee"
    assert json.loads((tmp_path / "runs" / jobs[0].key / "config.json").read_text())["fingerprint"] == "eeee"
    assert code_fingerprint() == before  # restored after the job


def test_each_sweep_records_its_wall_time(tmp_path):
    from ultra_lite.experiments.runner import load_sweeps

    jobs = [Job("aa", s, "smoke") for s in range(2)]
    run_sweep(jobs, counting_job, tmp_path, workers=1, progress=False)
    run_sweep(jobs + [Job("aa", 2, "smoke")], counting_job, tmp_path, workers=1, progress=False)
    sweeps = load_sweeps(tmp_path)
    assert [s["jobs"] for s in sweeps] == [2, 3] and [s["already_done"] for s in sweeps] == [0, 2]
    assert all(s["wall_s"] >= 0 and s["workers"] == 1 and s["profiles"] == ["smoke"] for s in sweeps)
    (tmp_path / "sweeps.jsonl").write_text((tmp_path / "sweeps.jsonl").read_text() + '{"torn')
    assert len(load_sweeps(tmp_path)) == 2  # a torn line is skipped, not an error


def test_git_commit_reads_the_checkout_without_writing_its_index(tmp_path):
    """``provenance.git_commit`` runs while the user may be committing in the same checkout: it must
    not take ``.git/index.lock`` or rewrite ``.git/index`` (a plain ``git status`` refreshes a stale
    index, and one killed meanwhile leaves the lock behind)."""
    import os
    import subprocess

    from ultra_lite.provenance import git_commit

    def git(*args):
        return subprocess.run(["git", *args], cwd=tmp_path, capture_output=True, text=True, check=True).stdout

    git("init", "-q")
    (tmp_path / "a.txt").write_text("one\n")
    git("add", "a.txt")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "one")
    sha = git("rev-parse", "HEAD").strip()
    index = tmp_path / ".git" / "index"
    st = (tmp_path / "a.txt").stat()
    os.utime(tmp_path / "a.txt", (st.st_atime + 5, st.st_mtime + 5))  # the index's stat data is now stale
    os.utime(index, (1_000_000_000, 1_000_000_000))
    assert git_commit(tmp_path) == sha  # content unchanged: clean
    assert index.stat().st_mtime == 1_000_000_000 and not (tmp_path / ".git" / "index.lock").exists()
    (tmp_path / "a.txt").write_text("two\n")
    assert git_commit(tmp_path) == sha + "-dirty"
    assert index.stat().st_mtime == 1_000_000_000
    subprocess.run(["git", "status", "--porcelain"], cwd=tmp_path, capture_output=True, check=True)
    assert index.stat().st_mtime != 1_000_000_000  # the null: a plain status does write it
