"""The sweep runner behind ``ultra-lite reproduce``: one job per (method, seed).

* **Resumable.** A finished job's result is written atomically to ``OUT/jobs/<key>__seed<k>.json``
  and never recomputed; an unfinished job keeps its checkpoints in ``OUT/runs/<key>__seed<k>/``
  and resumes from them. Stop the sweep at any moment and rerun the same command.
* **Never stale.** Every result and run directory records the code fingerprint it was made with
  (:func:`~ultra_lite.provenance.code_fingerprint`: the package's source and the data it reads)
  and the job's identity (:meth:`Job.identity`: its profile, ``--set`` overrides and the
  fingerprint of the frozen encoder it reads). A finished or half-finished job made by other code
  or data, or under another identity, is run again, and its old files are moved, not deleted, to
  ``OUT/stale/<old fingerprint>/``.
* **Backends.** ``local``: a process pool, one torch thread per process. ``dask``: the same jobs
  on a Dask distributed cluster (``--scheduler ADDRESS``, or a LocalCluster on 127.0.0.1). A
  Dask worker that sees ``OUT`` (a shared filesystem) writes its job there; one that does not runs
  it in a scratch directory of its own and sends the job's files back, which the client writes
  into ``OUT`` under the same lock, atomic writes and resume rules (:func:`_remote_job`,
  :func:`_deliver`; ``docs/cluster.md``). Workers of other code or encoder weights are refused.
* **One writer.** The sweep holds the lock of ``OUT`` and each job the lock of its run directory
  (:func:`~ultra_lite.runs.locked`): a second sweep into the same ``OUT`` is refused, naming the
  first one's PID.
* **No orphans.** A local pool's workers die with the sweep, however it ends (``kill -9``
  included): on Linux the kernel kills them when the sweep dies (``PR_SET_PDEATHSIG``), and
  everywhere a thread in each worker ends it once its parent is gone (:func:`_worker_init`).
* **Progress.** One overall bar, and a line per finished job with its figures.
* **Wall time.** Each sweep that ends appends its wall time, jobs, workers and the sum of its
  jobs' times to ``OUT/sweeps.jsonl`` (:func:`record_sweep`, :func:`load_sweeps`,
  :func:`efficiency`); ``summary.md`` reports it, ``reproduce`` prints it at its end.
"""

from __future__ import annotations

import ctypes
import json
import multiprocessing as mp
import os
import shutil
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

from tqdm.auto import tqdm

from ultra_lite.provenance import (
    atomic_write_json,
    atomic_write_text,
    code_fingerprint,
    fingerprint_as,
    provenance,
)


@dataclass(frozen=True)
class Job:
    method: str
    """Registry key of the method (``ultra``, ``a3c``, ...)."""
    seed: int
    profile: str
    overrides: tuple = ()
    """``--set`` overrides of the job, ``((path, value), ...)`` sorted; passed to ``job_fn`` as
    ``overrides=dict(...)`` when there are any, and recorded in its result."""
    encoder: str | None = None
    """Fingerprint of the frozen encoder whose features the job's networks read (None: pixels, or
    a job that reads none). With the profile and the overrides, part of the job's identity
    (:meth:`identity`): a finished job is reused only under the same identity and code."""

    def identity(self) -> dict:
        """What a finished job's result must match, besides the code fingerprint, to be reused:
        its profile, overrides and encoder (module docstring, "Never stale")."""
        return {"profile": self.profile, "overrides": {k: v for k, v in self.overrides}, "encoder": self.encoder}

    @property
    def key(self) -> str:
        return f"{self.method}__seed{self.seed}"


def reference_results_dir() -> Path:
    """The committed reference results the notebooks and README read: ``data/results/ref2m``, every
    row of Tables 1 and 2, the rows beyond the paper, Figure 5's K sweep and the two "from pixels"
    rows at 2,048,000 + 2,048,000 frames a job, 5 seeds (3 for the pixel rows), all 1000 test
    episodes (``scripts/rerun_reference.sh``: ``ultra-lite reproduce beyond|table1|table2|fig5|pixels
    --profile ref2m`` into one directory, copied by ``scripts/commit_results.py``; its ``notes.md``
    names the commit and says which sweeps have finished)."""
    from ultra_lite.world.scene import DATA_DIR

    return DATA_DIR / "results" / "ref2m"


def budget_results_dir() -> Path:
    """The same θ meta-tested on a smaller budget: ``data/results/low`` (profile ``low``: the
    reference results' pre-training, shared with ``--pretrained-from``, and 15 % of their
    meta-testing frames; Random, A3C, ULTRA and the hand-written skills), for one comparison, each
    row of the reference results beside itself at the low budget (``ultra-lite report --against``,
    ``reference_findings("budget")``)."""
    from ultra_lite.world.scene import DATA_DIR

    return DATA_DIR / "results" / "low"


def result_path(out_dir: Path, job: Job) -> Path:
    return Path(out_dir) / "jobs" / f"{job.key}.json"


def load_results(out_dir: Path) -> list[dict]:
    """Every finished job's result in ``out_dir`` (unreadable files are reported, not skipped silently)."""
    return [_read_result(p) for p in sorted((Path(out_dir) / "jobs").glob("*.json"))]


def _read_result(path: Path) -> dict:
    """A job's result file, checked: a JSON object with a ``method`` and numeric ``metrics``; a
    ``ValueError`` naming the file otherwise."""
    try:
        body = json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: corrupt result file ({e.msg}, line {e.lineno} column {e.colno}); delete it to "
                         "rerun that job") from None
    except UnicodeDecodeError:
        raise ValueError(f"{path}: corrupt result file (not UTF-8 text); delete it to rerun that job") from None
    if not isinstance(body, dict):
        raise ValueError(f"{path}: a result file is a JSON object, this one is {type(body).__name__}; delete it to "
                         "rerun that job")
    metrics = body.get("metrics")
    if not isinstance(body.get("method"), str) or not isinstance(metrics, dict):
        raise ValueError(f"{path}: a result file without a method name or metrics; delete it to rerun that job")
    bad = sorted(k for k, v in metrics.items() if not isinstance(v, (int, float)) or isinstance(v, bool))
    if bad:
        raise ValueError(f"{path}: metric {bad[0]!r} is {metrics[bad[0]]!r}, not a number; delete the file to rerun "
                         "that job")
    return body


FINGERPRINT_FILE = "fingerprint.txt"
"""In each run directory: the code fingerprint its checkpoints were made with."""


def _move_to_stale(out_dir: Path, path: Path, fingerprint: str | None) -> None:
    """Move ``path`` (inside ``out_dir``) to ``out_dir/stale/<fingerprint>/`` at the same relative place."""
    dest = out_dir / "stale" / (fingerprint or "unknown") / path.relative_to(out_dir)
    if dest.exists():
        shutil.rmtree(dest) if dest.is_dir() else dest.unlink()
    dest.parent.mkdir(parents=True, exist_ok=True)
    shutil.move(str(path), str(dest))


PR_SET_PDEATHSIG = 1
"""prctl(2): the signal a process gets when its parent dies (Linux)."""


def _worker_init(parent_pid: int, workers: int = 1) -> None:
    """Pool initializer: this worker dies with the sweep ``parent_pid`` (module docstring, "No
    orphans"). A killed sweep otherwise leaves its workers running, writing ``jobs/*.json``
    beside the sweep that is started next. With a worker per core, a scene's first use runs on
    one thread (``perception.features.feature_threads``) unless the user chose otherwise."""
    if workers >= (os.cpu_count() or 1):
        from ultra_lite.perception.features import THREADS_ENV

        os.environ.setdefault(THREADS_ENV, "1")
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):
            pass  # the watchdog below still ends it
    if os.getppid() != parent_pid:  # the sweep died before prctl took effect
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent_pid,), name="ultra-lite-parent-watch", daemon=True).start()


def _watch_parent(parent_pid: int, every: float = 0.5) -> None:
    while os.getppid() == parent_pid:
        time.sleep(every)
    os._exit(1)


def _claim_run_dir(out_dir: Path, job: Job, fingerprint: str) -> Path:
    """Lock the job's run directory ``OUT/runs/<key>`` (within a :func:`~ultra_lite.runs.locked`
    block) and stamp it with ``fingerprint``; a directory of other code is moved to ``stale/``
    first, one of this code kept for the job to resume from. Returns the run directory."""
    from ultra_lite.runs import acquire_lock, release_lock

    run_dir = out_dir / "runs" / job.key
    stamp = run_dir / FINGERPRINT_FILE
    mark = stamp_of(job, fingerprint)
    if run_dir.is_dir() and any(p.name != ".lock" for p in run_dir.iterdir()):
        acquire_lock(run_dir)  # a live writer of this job's directory: refused before anything moves
        old = stamp.read_text().strip() if stamp.is_file() and not stamp.is_symlink() else None
        if old != mark:  # checkpoints of other code, profile, overrides or encoder: start afresh
            release_lock(run_dir)
            _move_to_stale(out_dir, run_dir, (old or "unknown").split()[0])
    acquire_lock(run_dir)
    atomic_write_text(stamp, mark + "\n")  # replaces, never follows, a planted link
    return run_dir


def stamp_of(job: Job, fingerprint: str) -> str:
    """What a job's run directory is stamped with (``fingerprint.txt``): the code's fingerprint and
    the job's identity (profile, overrides, encoder; :func:`_identity_tag`)."""
    return f"{fingerprint} {_identity_tag(job)}"


def _run_one(job_fn: Callable, job: Job, out_dir: str, fingerprint: str) -> dict:
    from ultra_lite.provenance import setup_torch
    from ultra_lite.runs import locked

    setup_torch(1)
    t0 = time.time()
    with locked():  # releases the job's locks (its run directory's and its stages') when it ends
        run_dir = _claim_run_dir(Path(out_dir), job, fingerprint)
        with fingerprint_as(fingerprint):  # every stage's RunDir records the sweep's fingerprint
            kw = {"overrides": dict(job.overrides)} if job.overrides else {}
            res = job_fn(job.method, job.seed, job.profile, run_dir, **kw)
    res = {"method_key": job.method, "seed": job.seed, "profile": job.profile, **res,
           "wall_time_s": round(time.time() - t0, 2), "fingerprint": fingerprint, "identity": job.identity(),
           "provenance": provenance()}
    atomic_write_json(result_path(Path(out_dir), job), res)
    return res


def _identity_tag(job: Job) -> str:
    """A short hash of :meth:`Job.identity` (what a run directory's fingerprint stamp adds)."""
    import hashlib

    return hashlib.sha256(json.dumps(job.identity(), sort_keys=True).encode()).hexdigest()[:12]


def _same_identity(res: dict, job: Job) -> bool:
    """Whether a finished job's result was made with ``job``'s profile, overrides and encoder."""
    return res.get("identity") == job.identity()


def _line(res: dict) -> str:
    m = res.get("metrics", {})
    figs = "  ".join(f"{k} {m[k]:.1f}" for k in ("success_all", "spl_all", "success_l5", "spl_l5") if k in m)
    return f"done {res.get('method', res['method_key'])} seed {res['seed']}: {figs}  ({res['wall_time_s']:.0f} s)"


def run_sweep(jobs: Sequence[Job], job_fn: Callable, out_dir: Path, workers: int = 2, backend: str = "local",
              scheduler: str | None = None, progress: bool = True, fingerprint: str | None = None) -> list[dict]:
    """Run every job not yet finished in ``out_dir`` under this code; return all results of ``jobs``.

    ``job_fn(method, seed, profile, run_dir) -> dict`` must be importable (picklable) and return
    at least ``method`` and ``metrics``. ``fingerprint`` defaults to
    :func:`~ultra_lite.provenance.code_fingerprint` (module docstring: "Never stale").
    """
    from ultra_lite.runs import locked

    out_dir = Path(out_dir)
    if backend not in ("local", "dask"):
        raise ValueError(f"backend={backend!r}: expected 'local' or 'dask'")
    if workers < 1:
        raise ValueError(f"workers={workers}: need at least 1")
    with locked(out_dir):  # one sweep at a time in out_dir (module docstring, "One writer")
        _remove_tmp(out_dir)
        t0, started = time.perf_counter(), time.strftime("%Y-%m-%dT%H:%M:%S%z")
        extra: dict = {}
        results, done_before = _sweep(jobs, job_fn, out_dir, workers, backend, scheduler, progress, fingerprint,
                                      extra)
        record_sweep(out_dir, {"started": started, "wall_s": round(time.perf_counter() - t0, 2), "jobs": len(jobs),
                               "already_done": done_before, "workers": workers, "backend": backend,
                               "profiles": sorted({j.profile for j in jobs}), **extra})
        return results


def _remove_tmp(out_dir: Path) -> None:
    """Remove the temporary files (``.NAME.*.tmp``) a sweep killed mid-write left in ``out_dir`` and
    ``out_dir/jobs`` (the caller holds ``out_dir``'s lock: no other sweep is writing them)."""
    for d in (out_dir, out_dir / "jobs"):
        for p in d.glob(".*.tmp") if d.is_dir() else ():
            if p.is_file() or p.is_symlink():
                p.unlink(missing_ok=True)


SWEEPS_FILE = "sweeps.jsonl"
"""In a sweep's output directory: one line per ``run_sweep`` call that ended (its wall time)."""


def record_sweep(out_dir: Path, record: dict) -> None:
    """Append ``record`` to ``OUT/sweeps.jsonl`` (rewritten atomically: no torn line).

    A record of :func:`run_sweep` holds ``started``, ``wall_s``, ``jobs``, ``already_done``,
    ``workers`` (the parallel jobs: for the Dask backend, the most worker threads the cluster had),
    ``backend``, ``profiles`` and ``job_s``, the sum of the wall times of the jobs this sweep ran
    (:func:`efficiency`); a Dask sweep adds ``files`` (``shared``: the workers wrote into ``OUT``
    themselves; ``copied``: they ran in scratch directories of their own and sent the files back;
    ``copied+shared``: both) and ``hosts`` (jobs run per worker host)."""
    path = Path(out_dir) / SWEEPS_FILE
    old = path.read_text() if path.is_file() else ""
    from ultra_lite.provenance import atomic_write_text

    atomic_write_text(path, old + json.dumps(record) + "\n")


def efficiency(record: dict) -> float | None:
    """Parallel efficiency of a sweep record: its jobs' summed time over ``workers`` x its wall
    time (1.0: every worker busy from the first second to the last); ``None`` if it ran no job."""
    job_s, wall, n = record.get("job_s"), record.get("wall_s"), record.get("workers")
    if not job_s or not wall or not n:
        return None
    return job_s / (n * wall)


def load_sweeps(out_dir: Path) -> list[dict]:
    """The sweep records of ``out_dir`` (:data:`SWEEPS_FILE`), oldest first; unreadable lines are skipped."""
    path = Path(out_dir) / SWEEPS_FILE
    out = []
    for line in path.read_text().splitlines() if path.is_file() else []:
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return out


def _sweep(jobs, job_fn, out_dir, workers, backend, scheduler, progress, fingerprint,
           record: dict) -> tuple[list[dict], int]:
    """Run the jobs not finished under ``fingerprint``; return every job's result and how many
    were already finished under it (a result of other code is run again, not counted). What the
    sweep record gains (``job_s``, the Dask backend's ``files``, ...) goes into ``record``."""
    from ultra_lite.runs import clear_dead_lock

    (out_dir / "jobs").mkdir(parents=True, exist_ok=True)
    fingerprint = fingerprint or code_fingerprint()
    todo, stale = [], []
    for j in jobs:
        path = result_path(out_dir, j)
        if path.is_file():
            res = _read_result(path)
            old = res.get("fingerprint")
            if old == fingerprint and _same_identity(res, j):
                clear_dead_lock(out_dir / "runs" / j.key)  # a kill between its result and its lock's release
                continue
            _move_to_stale(out_dir, path, old)
            stale.append(j.key)
        todo.append(j)
    bar = tqdm(total=len(jobs), initial=len(jobs) - len(todo), desc="sweep", unit="job", disable=not progress)
    if stale:
        bar.write(f"{len(stale)} finished jobs were made by other code or data ({', '.join(stale)}), or under "
                  f"another profile, --set overrides or encoder: running them again; their old files are in "
                  f"{out_dir / 'stale'}")
    if todo:
        if len(todo) < len(jobs):
            bar.write(f"resuming: {len(jobs) - len(todo)} of {len(jobs)} jobs already finished in {out_dir}")
        if backend == "local":
            _run_local(todo, job_fn, out_dir, workers, bar, fingerprint)
        else:
            record.update(_run_dask(todo, job_fn, out_dir, workers, scheduler, bar, fingerprint))
    bar.close()
    results = [_read_result(result_path(out_dir, j)) for j in jobs]
    ran = {j.key for j in todo}
    record["job_s"] = round(sum(r.get("wall_time_s", 0.0) for j, r in zip(jobs, results) if j.key in ran), 2)
    return results, len(jobs) - len(todo)


def _run_local(todo, job_fn, out_dir, workers, bar, fingerprint) -> None:
    if workers == 1:
        for job in todo:
            bar.write(_line(_run_one(job_fn, job, str(out_dir), fingerprint)))
            bar.update()
        return
    with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"), initializer=_worker_init,
                             initargs=(os.getpid(), workers)) as pool:
        futures = {pool.submit(_run_one, job_fn, job, str(out_dir), fingerprint): job for job in todo}
        for fut in as_completed(futures):
            bar.write(_line(fut.result()))
            bar.update()


SWEEP_MARK = ".dask-sweep"
"""In ``OUT`` while a Dask sweep runs: a random token of that sweep. A worker that reads the token
at the path of ``OUT`` it was given shares the client's filesystem and writes its job there
itself; any other worker runs the job in a scratch directory of its own and sends its files back."""


def _kept(rel: Path) -> bool:
    """Whether a file of a job's run directory (``rel``, relative to it) comes back from a worker:
    every record, and of the checkpoints the job's final ones (``checkpoints/pretrain_final``,
    ``checkpoints/transfer_best``: what ``evaluate`` and the notebooks read); not the intermediate
    checkpoints a resume reads (``checkpoints/<name>_<n>``, ``pretrain/checkpoints/``), the lock or
    a temporary file."""
    from ultra_lite.records import CHECKPOINTS, PRETRAIN_FINAL, TRANSFER_BEST

    if rel.name.startswith("."):
        return False
    if CHECKPOINTS not in rel.parts:
        return True
    return len(rel.parts) == 2 and rel.parts[0] == CHECKPOINTS and rel.name.split(".")[0] in (PRETRAIN_FINAL,
                                                                                           TRANSFER_BEST)


def _read_tree(root: Path, keep: Callable[[Path], bool]) -> dict[str, bytes]:
    """``{relative posix path: bytes}`` of the files under ``root`` that ``keep`` accepts."""
    if not root.is_dir():
        return {}
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*"))
            if p.is_file() and not p.is_symlink() and keep(p.relative_to(root))}


def _inside(root: Path, rel: str) -> Path:
    """``root / rel``, refused (``ValueError``) if ``rel`` is absolute or climbs out of ``root``."""
    parts = Path(rel).parts
    if not parts or Path(rel).is_absolute() or ".." in parts:
        raise ValueError(f"file {rel!r}: not a path inside {root}")
    return root / rel


def _identity() -> dict:
    """What a worker must share with the client for its results to be the sweep's: the code
    fingerprint of its package (the client's own, not a fingerprint the sweep was given) and the
    sha256 of its encoder weights (``$ULTRA_LITE_ENCODER`` or the committed ones; ``None`` where
    none loads)."""
    from ultra_lite.perception.encoder import EncoderError
    from ultra_lite.perception.features import default_encoder

    try:
        encoder = default_encoder().fingerprint
    except EncoderError:
        encoder = None
    return {"code": code_fingerprint(), "encoder": encoder}


def _check_worker(identity: dict, host: str) -> None:
    mine = _identity()
    fixes = {"code": "install the client's commit on every worker",
             "encoder": "give the workers the client's encoder file ($ULTRA_LITE_ENCODER)"}
    for what, theirs in identity.items():
        if theirs is not None and mine.get(what) != theirs:
            raise RuntimeError(f"worker {host} (PID {os.getpid()}): its {what} fingerprint is {mine.get(what)}, "
                               f"the sweep's {theirs}; {fixes[what]}, or its results would be recorded as "
                               "another code's")


def _remote_job(job_fn: Callable, job: Job, out_dir: str, fingerprint: str, mark: str, identity: dict,
                partial: dict[str, bytes] | None = None) -> dict:
    """A Dask worker's side of one job. Where ``out_dir`` holds the sweep's ``mark``
    (:data:`SWEEP_MARK`) the worker shares the client's filesystem and runs :func:`_run_one` into
    it; else it runs the job in a scratch directory of its own (under its ``tempfile.gettempdir()``,
    removed when the job ends), starting from ``partial`` (the files of the client's unfinished run
    directory of this code, if any), and returns the result and the run directory's files
    (:func:`_kept`) for the client to write (:func:`_deliver`)."""
    import socket
    import tempfile

    host = socket.gethostname()
    _check_worker(identity, host)
    if len(os.sched_getaffinity(0)) < 2:  # a worker of one core: a scene's first use on one thread
        from ultra_lite.perception.features import THREADS_ENV

        os.environ.setdefault(THREADS_ENV, "1")
    try:
        shared = (Path(out_dir) / SWEEP_MARK).read_text().strip() == mark
    except (OSError, UnicodeDecodeError):
        shared = False
    if shared:
        return {"files": "shared", "host": host, "result": _run_one(job_fn, job, out_dir, fingerprint)}
    root = Path(tempfile.gettempdir()) / "ultra-lite-scratch"
    root.mkdir(parents=True, exist_ok=True)
    scratch = Path(tempfile.mkdtemp(prefix=f"{job.key}-", dir=root))
    try:
        run_dir = scratch / "runs" / job.key
        for rel, data in (partial or {}).items():
            path = _inside(run_dir, rel)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(data)
        res = _run_one(job_fn, job, str(scratch), fingerprint)
        return {"files": "copied", "host": host, "result": res, "run_files": _read_tree(run_dir, _kept)}
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def _partial(out_dir: Path, job: Job, fingerprint: str) -> dict[str, bytes] | None:
    """The files of ``OUT/runs/<key>`` for a worker without ``OUT`` to resume from, when the
    directory holds an unfinished run of this code (else ``None``: the job starts afresh)."""
    run_dir = out_dir / "runs" / job.key
    stamp = run_dir / FINGERPRINT_FILE
    if not stamp.is_file() or stamp.is_symlink() or stamp.read_text().strip() != stamp_of(job, fingerprint):
        return None
    return _read_tree(run_dir, lambda rel: not rel.name.startswith(".")) or None


def _deliver(out_dir: Path, job: Job, reply: dict, fingerprint: str) -> dict:
    """Write a job that a worker ran in its scratch directory into ``out_dir`` as :func:`_run_one`
    writes it: under the run directory's lock (:func:`_claim_run_dir`: a live writer there is
    refused, a directory of other code moved to ``stale/``), every file atomically, the result last
    (a job is finished once its result is there: a sweep killed while delivering runs it again)."""
    from ultra_lite.provenance import atomic_write_bytes
    from ultra_lite.runs import locked

    res = reply["result"]
    with locked():
        run_dir = _claim_run_dir(out_dir, job, fingerprint)
        for rel, data in reply["run_files"].items():
            atomic_write_bytes(_inside(run_dir, rel), data)
        atomic_write_json(result_path(out_dir, job), res)
    return res


def _run_dask(todo, job_fn, out_dir, workers, scheduler, bar, fingerprint) -> dict:
    """The jobs on a Dask cluster (``scheduler``'s, or a LocalCluster of ``workers`` on
    127.0.0.1), each as :func:`_remote_job`; returns what the sweep record gains (``files``,
    ``hosts``, ``workers``)."""
    import secrets
    from collections import Counter

    try:
        from dask.distributed import Client, LocalCluster
        from dask.distributed import as_completed as dask_completed
    except ImportError:
        raise RuntimeError("backend='dask' needs the optional extra: pip install 'ultra_lite[cluster]'") from None
    from ultra_lite.provenance import atomic_write_text

    mark = secrets.token_hex(16)
    mark_path = out_dir / SWEEP_MARK
    atomic_write_text(mark_path, mark + "\n")
    identity = _identity()
    cluster = None
    modes, hosts, slots = Counter(), Counter(), 0
    try:
        if scheduler is None:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                                   dashboard_address=None)
            client = Client(cluster)
        else:
            client = Client(scheduler)
        try:
            futures = {}
            for job in todo:
                partial = _partial(out_dir, job, fingerprint)
                if partial:
                    partial = client.scatter([partial], hash=False)[0]
                fut = client.submit(_remote_job, job_fn, job, str(out_dir), fingerprint, mark, identity, partial,
                                    key=f"ultra-{job.key}-{mark[:8]}", pure=False)
                futures[fut] = job
            for fut in dask_completed(list(futures)):
                job, reply = futures[fut], fut.result()
                res = reply["result"] if reply["files"] == "shared" else _deliver(out_dir, job, reply, fingerprint)
                modes[reply["files"]] += 1
                hosts[reply["host"]] += 1
                slots = max(slots, sum(client.nthreads().values()))
                bar.write(_line(res))
                bar.update()
        finally:
            client.close()
    finally:
        if cluster is not None:
            cluster.close()
        try:
            if mark_path.read_text().strip() == mark:
                mark_path.unlink()
        except OSError:
            pass
    return {"files": "+".join(sorted(modes)), "hosts": dict(hosts), "workers": slots or workers}
