"""Sweeps on a Dask cluster whose workers share no directory with the client: every job's files
come back into ``--out``, a killed sweep resumes, the table equals the local backend's; the SLURM
recipe's job script (``docs/cluster.md``)."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from ultra_lite.experiments.runner import Job, load_sweeps, result_path, stamp_of

pytest.importorskip("dask.distributed")

ROOT = Path(__file__).resolve().parents[1]

CLIENT = """
import os, sys
sys.path[:0] = [{root!r}, {tests!r}]
from dask.distributed import LocalCluster

# The workers: their own working directory (a preload moves them there), their own temporary
# directory and feature cache, neither of which the client is told about.
cluster = LocalCluster(n_workers={workers}, threads_per_worker=1, processes=True, host="127.0.0.1",
                       dashboard_address=None, preload=[{preload!r}],
                       env={{"TMPDIR": {wtmp!r}, "ULTRA_LITE_CACHE": {cache!r}, "XDG_CACHE_HOME": {wcache!r},
                            "PYTHONPATH": os.pathsep.join(sys.path[:2])}})
os.chdir({client!r})  # the client names its output relative to a directory the workers are not in
"""


def cluster_script(tmp: Path, body: str, workers: int = 2, cache: str = "") -> str:
    """A client program: a LocalCluster of ``workers`` single-threaded worker processes that run in
    ``tmp/worker`` with ``TMPDIR=tmp/worker_tmp`` and a feature cache of their own under it (or
    ``cache``, a shared one), then ``body`` (which sees ``cluster``) in ``tmp/client``."""
    for d in ("worker", "worker_tmp", "client"):
        (tmp / d).mkdir(exist_ok=True)
    preload = tmp / "chdir_preload.py"
    preload.write_text(f"import os\n\ndef dask_setup(worker):\n    os.chdir({str(tmp / 'worker')!r})\n")
    head = CLIENT.format(root=str(ROOT), tests=str(ROOT / "tests"), workers=workers, preload=str(preload),
                         wtmp=str(tmp / "worker_tmp"), wcache=str(tmp / "worker_tmp" / "cache"), cache=cache,
                         client=str(tmp / "client"))
    return head + textwrap.dedent(body)


SWEEP = """
from test_experiments_runner import counting_job
from ultra_lite.experiments.runner import Job, run_sweep
run_sweep([Job("cc", s, "smoke") for s in range(4)], counting_job, "out", backend="dask",
          scheduler=cluster.scheduler_address, progress=False)
"""


def test_workers_without_the_clients_directory_send_every_job_back_and_a_killed_sweep_resumes(tmp_path):
    script = cluster_script(tmp_path, SWEEP)
    out = tmp_path / "client" / "out"
    env = {**os.environ, "FAKE_JOB_SLEEP": "1.5"}
    proc = subprocess.Popen([sys.executable, "-c", script], env=env, start_new_session=True)
    deadline = time.time() + 120
    try:
        while time.time() < deadline and not list((out / "jobs").glob("*.json")):
            assert proc.poll() is None, "the sweep ended before its first job did"
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the client, its scheduler and its workers
        proc.wait()
    done_before = {p.name: p.stat().st_mtime_ns for p in (out / "jobs").glob("*.json")}
    assert 1 <= len(done_before) < 4
    # a job that came back brought its run directory; the workers wrote nothing of theirs beside the client's
    assert all((out / "runs" / name.removesuffix(".json") / "calls").read_text() == "1" for name in done_before)
    assert not (tmp_path / "worker" / "out").exists()
    # a worker killed mid-job cannot remove its scratch directory (SIGKILL runs no `finally`): what the
    # killed sweep left there is set aside, and only the second sweep's directories must be gone
    scratch = tmp_path / "worker_tmp" / "ultra-lite-scratch"
    left_by_the_kill = set(scratch.iterdir()) if scratch.is_dir() else set()
    # a job whose files the client had written but not yet its result (the result comes last) is
    # unfinished: the second sweep resumes it from those files, so its counter reads 2
    cut_off = {p.name for p in (out / "runs").iterdir() if (p / "calls").is_file() and f"{p.name}.json" not in done_before}

    subprocess.run([sys.executable, "-c", script], env={**env, "FAKE_JOB_SLEEP": "0"}, check=True, timeout=300)
    after = {p.name: p.stat().st_mtime_ns for p in (out / "jobs").glob("*.json")}
    assert len(after) == 4
    for name, mtime in done_before.items():
        assert after[name] == mtime  # finished jobs were not run again
    for s in range(4):
        res = json.loads(result_path(out, Job("cc", s, "smoke")).read_text())
        assert res["metrics"]["success_all"] == 10.0 * s + 2
        # each job ran once to its end: a job cut off on its worker starts afresh in a new scratch directory
        assert (out / "runs" / f"cc__seed{s}" / "calls").read_text() == ("2" if f"cc__seed{s}" in cut_off else "1")
        stamp = (out / "runs" / f"cc__seed{s}" / "fingerprint.txt").read_text().split()
        assert stamp == stamp_of(Job("cc", s, "smoke"), res["fingerprint"]).split()  # the code's, then the job's identity
    assert not [p for p in out.rglob("*") if p.name.endswith(".tmp") or p.name == ".lock"]
    last = load_sweeps(out)[-1]
    assert last["files"] == "copied" and last["backend"] == "dask" and last["workers"] == 2
    assert last["jobs"] == 4 and last["already_done"] == len(done_before) and sum(last["hosts"].values()) == 4 - len(done_before)
    assert not (out / ".dask-sweep").exists()
    # the jobs ran under the workers' temporary directory, and the second sweep's scratch directories are gone
    assert scratch.is_dir()
    assert not [p for p in set(scratch.iterdir()) - left_by_the_kill if p.name.startswith("cc__seed")]


def feature_job(method, seed, profile, run_dir):
    """A job that reads one small scene's features (``scene_features``: memory, disk cache or computed)."""
    from ultra_lite.perception.features import cache_dir, scene_features
    from ultra_lite.world.scene import load_scene

    info = {}
    scene_features(load_scene("bathroom_13"), info=info)
    return {"method": method, "metrics": {"success_all": 0.0}, "features": info["source"], "cache": str(cache_dir())}


def test_a_worker_without_a_feature_cache_computes_one_of_its_own(tmp_path, perception_sandbox):
    """...and the client's unfinished run directories follow the local backend's rules: one of this
    code goes to the worker to resume from, one of other code is moved to ``stale/``."""
    from ultra_lite.provenance import code_fingerprint

    out = tmp_path / "client" / "out"
    for seed, stamp in ((0, stamp_of(Job("ff", 0, "smoke"), code_fingerprint())), (1, "0000000000000000")):
        (out / "runs" / f"ff__seed{seed}").mkdir(parents=True)
        (out / "runs" / f"ff__seed{seed}" / "fingerprint.txt").write_text(stamp + "\n")
        (out / "runs" / f"ff__seed{seed}" / "earlier.txt").write_text(f"an earlier attempt of seed {seed}")
    body = """
    from test_experiments_cluster import feature_job
    from ultra_lite.experiments.runner import Job, run_sweep
    run_sweep([Job("ff", 0, "smoke"), Job("ff", 1, "smoke")], feature_job, "out", backend="dask",
              scheduler=cluster.scheduler_address, progress=False)
    """
    subprocess.run([sys.executable, "-c", cluster_script(tmp_path, body, workers=1)], check=True, timeout=300)
    res = [json.loads(result_path(out, Job("ff", s, "smoke")).read_text()) for s in (0, 1)]
    own = tmp_path / "worker_tmp" / "cache" / "ultra_lite"
    assert {r["features"] for r in res} <= {"computed", "memory"} and "computed" in {r["features"] for r in res}
    assert res[0]["cache"] == str(own)
    assert [p.name.split("-")[0] for p in (own / "features").glob("*.ulf")] == ["bathroom_13"]
    assert (out / "runs" / "ff__seed0" / "earlier.txt").read_text() == "an earlier attempt of seed 0"  # went and came back
    assert not (out / "runs" / "ff__seed1" / "earlier.txt").exists()
    assert (out / "stale" / "0000000000000000" / "runs" / "ff__seed1" / "earlier.txt").is_file()
    assert load_sweeps(out)[-1]["files"] == "copied"


def test_a_worker_that_sees_the_output_directory_writes_into_it(tmp_path):
    from test_experiments_runner import counting_job

    from ultra_lite.experiments.runner import run_sweep

    run_sweep([Job("dd", 0, "smoke")], counting_job, tmp_path, workers=1, backend="dask", progress=False)
    last = load_sweeps(tmp_path)[-1]
    assert last["files"] == "shared" and last["workers"] == 1 and last["job_s"] >= 0
    assert (tmp_path / "runs" / "dd__seed0" / "calls").read_text() == "1"


def test_a_worker_of_other_code_is_refused(tmp_path):
    from ultra_lite.experiments.runner import _identity, _remote_job

    ident = {**_identity(), "code": "0123456789abcdef"}
    with pytest.raises(RuntimeError, match="code fingerprint is .*the sweep's 0123456789abcdef; install"):
        _remote_job(None, Job("ee", 0, "smoke"), str(tmp_path), "ffff", "mark", ident)
    assert not list(tmp_path.iterdir())


def test_the_closing_line_gives_wall_time_job_time_and_efficiency():
    from ultra_lite.cli.experiments import sweep_timing
    from ultra_lite.experiments.runner import efficiency

    rec = {"jobs": 4, "already_done": 1, "wall_s": 120.0, "workers": 2, "job_s": 180.0}
    assert efficiency(rec) == 0.75
    assert sweep_timing(rec) == "sweep: 2.00 min wall time; its 3 jobs took 3.00 min together on 2 workers: " \
                                "parallel efficiency 75%"
    assert efficiency({**rec, "job_s": 0.0}) is None
    assert "nothing to run, all 4 jobs had finished earlier" in sweep_timing({**rec, "already_done": 4, "job_s": 0.0})


def test_only_the_records_and_the_final_checkpoints_come_back():
    from ultra_lite.experiments.runner import _inside, _kept

    kept = ["config.json", "test.json", "transfer.jsonl", "fingerprint.txt", "pretrain/meta_train.jsonl",
            "pretrain/config.json", "checkpoints/pretrain_final.pt", "checkpoints/pretrain_final.json",
            "checkpoints/transfer_best.pt", "checkpoints/transfer_best.json"]
    dropped = [".lock", "checkpoints/transfer_000002.pt", "pretrain/checkpoints/meta_train_000001.pt",
               ".test.json.abc.tmp"]
    assert [r for r in kept + dropped if _kept(Path(r))] == kept
    for bad in ("../x", "/etc/passwd", "a/../../b", ""):
        with pytest.raises(ValueError, match="not a path inside"):
            _inside(Path("/tmp/run"), bad)


def test_the_table_of_a_cluster_without_shared_files_equals_the_local_backends(smoke_sweep, perception_sandbox,
                                                                               tmp_path):
    """The same job through ``reproduce --backend dask --scheduler`` on workers that do not see the
    client's directory (they share its feature cache, as ``ULTRA_LITE_CACHE``): the same result,
    test records and table as the local backend (``smoke_sweep``); the final checkpoints came back."""
    body = """
    from ultra_lite.cli import main
    sys.exit(main(["reproduce", "table1", "--profile", "smoke", "--methods", "ultra", "--workers", "1",
                   "--backend", "dask", "--scheduler", cluster.scheduler_address, "--no-progress", "--out", "out"]))
    """
    script = cluster_script(tmp_path, body, workers=1, cache=str(perception_sandbox["cache"]))
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    out = tmp_path / "client" / "out"
    assert (out / "table1.csv").read_text() == (smoke_sweep / "table1.csv").read_text()
    mine, local = (json.loads((d / "jobs" / "ultra__seed0.json").read_text()) for d in (out, smoke_sweep))
    for k in ("metrics", "per_category", "curve"):
        assert mine[k] == local[k], k
    run_dir = out / "runs" / "ultra__seed0"
    assert json.loads((run_dir / "test.json").read_text())["records"] == \
        json.loads((smoke_sweep / "runs" / "ultra__seed0" / "test.json").read_text())["records"]
    assert {p.name for p in (run_dir / "checkpoints").glob("*.pt")} == {"pretrain_final.pt", "transfer_best.pt"}
    assert not (run_dir / "pretrain" / "checkpoints").exists()
    assert load_sweeps(out)[-1]["files"] == "copied"
    assert "parallel efficiency" in run.stdout.splitlines()[-1]


def test_the_slurm_recipe_makes_one_single_threaded_worker_per_job():
    """``docs/cluster.md``'s SLURMCluster, built without a scheduler: its job script."""
    pytest.importorskip("dask_jobqueue")
    from dask_jobqueue import SLURMCluster

    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        from slurm_sweep import slurm_cluster_kwargs
    finally:
        sys.path.remove(str(ROOT / "scripts"))
    kw = slurm_cluster_kwargs(memory="3GB", walltime="01:30:00", account="lab", queue="cpu",
                              python="/opt/venv/bin/python", cache="/shared/ultra_lite_cache")
    assert kw["scheduler_options"] == {"dashboard_address": "127.0.0.1:8787"}
    cluster = SLURMCluster(**{**kw, "scheduler_options": {"host": "127.0.0.1", "dashboard_address": "127.0.0.1:0"}})
    try:
        script = cluster.job_script()
    finally:
        cluster.close()
    lines = script.splitlines()
    assert "#SBATCH --cpus-per-task=1" in lines and "#SBATCH -n 1" in lines
    assert "#SBATCH --mem=3G" in lines and "#SBATCH -t 01:30:00" in lines
    assert "#SBATCH -A lab" in lines and "#SBATCH -p cpu" in lines
    assert {"export OMP_NUM_THREADS=1", "export ULTRA_LITE_FEATURE_THREADS=1",
            "export ULTRA_LITE_CACHE=/shared/ultra_lite_cache"} <= set(lines)
    worker = [line for line in lines if "distributed.cli.dask_worker" in line]
    assert len(worker) == 1 and worker[0].startswith("/opt/venv/bin/python -m distributed.cli.dask_worker tcp://127.0.0.1:")
    assert "--nthreads 1" in worker[0] and "--nworkers" not in worker[0] and "--memory-limit 2.79GiB" in worker[0]


def test_the_expected_wall_time_schedules_the_recorded_jobs_longest_first(tmp_path):
    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        from expected_wall_time import job_times, lpt_makespan, main
    finally:
        sys.path.remove(str(ROOT / "scripts"))
    assert lpt_makespan([5, 4, 3, 3, 3], 2) == 10  # longest first: 5+3 | 4+3+3 (the best split, 9, is not LPT's)
    assert lpt_makespan([5, 4, 3, 3, 3], 1) == 18 and lpt_makespan([5, 4, 3], 9) == 5
    (tmp_path / "jobs").mkdir()
    for i, t in enumerate([600.0, 300.0, 300.0]):
        (tmp_path / "jobs" / f"m__seed{i}.json").write_text(json.dumps({"wall_time_s": t}))
    assert job_times(tmp_path) == {"m__seed0": 600.0, "m__seed1": 300.0, "m__seed2": 300.0}
    assert main(["--results", str(tmp_path), "--workers", "1,2"]) == 0
    (tmp_path / "jobs" / "m__seed3.json").write_text(json.dumps({"metrics": {}}))
    with pytest.raises(ValueError, match="m__seed3.json: no wall_time_s"):
        job_times(tmp_path)
