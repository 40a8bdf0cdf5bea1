"""The sweep runner behind ``ultra-lite reproduce``: one job per (method, seed).

* **Resumable.** A finished job's result is written atomically to ``OUT/jobs/<key>__seed<k>.json``
  and never recomputed; an unfinished job keeps its checkpoints in ``OUT/runs/<key>__seed<k>/``
  and resumes from them. Stop the sweep at any moment and rerun the same command.
* **Backends.** ``local``: a process pool, one torch thread per process. ``dask``: the same jobs
  on a Dask distributed cluster (``--scheduler ADDRESS``, or a LocalCluster on 127.0.0.1).
* **Progress.** One overall bar, and a line per finished job with its figures.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from pathlib import Path

from tqdm.auto import tqdm

from ultra_lite.provenance import atomic_write_json, provenance


@dataclass(frozen=True)
class Job:
    method: str
    """Registry key of the method (``ultra``, ``a3c``, ...)."""
    seed: int
    profile: str

    @property
    def key(self) -> str:
        return f"{self.method}__seed{self.seed}"


def reference_results_dir() -> Path:
    """The committed reference results the notebooks and README read: ``data/results/full``
    (``ultra-lite reproduce all --profile full``, copied by ``scripts/commit_results.py``)."""
    from ultra_lite.world.scene import DATA_DIR

    return DATA_DIR / "results" / "full"


def result_path(out_dir: Path, job: Job) -> Path:
    return Path(out_dir) / "jobs" / f"{job.key}.json"


def load_results(out_dir: Path) -> list[dict]:
    """Every finished job's result in ``out_dir`` (unreadable files are reported, not skipped silently)."""
    out = []
    for p in sorted((Path(out_dir) / "jobs").glob("*.json")):
        try:
            out.append(json.loads(p.read_text()))
        except json.JSONDecodeError as e:
            raise ValueError(f"{p}: corrupt result file ({e.msg}); delete it to rerun that job") from None
    return out


def _run_one(job_fn: Callable, job: Job, out_dir: str) -> dict:
    from ultra_lite.provenance import setup_torch

    setup_torch(1)
    t0 = time.time()
    run_dir = Path(out_dir) / "runs" / job.key
    run_dir.mkdir(parents=True, exist_ok=True)
    res = job_fn(job.method, job.seed, job.profile, run_dir)
    res = {"method_key": job.method, "seed": job.seed, "profile": job.profile, **res,
           "wall_time_s": round(time.time() - t0, 2), "provenance": provenance()}
    atomic_write_json(result_path(Path(out_dir), job), res)
    return res


def _line(res: dict) -> str:
    m = res.get("metrics", {})
    figs = "  ".join(f"{k} {m[k]:.1f}" for k in ("success_all", "spl_all", "success_l5", "spl_l5") if k in m)
    return f"done {res.get('method', res['method_key'])} seed {res['seed']}: {figs}  ({res['wall_time_s']:.0f} s)"


def run_sweep(jobs: Sequence[Job], job_fn: Callable, out_dir: Path, workers: int = 2, backend: str = "local",
              scheduler: str | None = None, progress: bool = True) -> list[dict]:
    """Run every job not yet finished in ``out_dir``; return all results of ``jobs``.

    ``job_fn(method, seed, profile, run_dir) -> dict`` must be importable (picklable) and return
    at least ``method`` and ``metrics``.
    """
    out_dir = Path(out_dir)
    (out_dir / "jobs").mkdir(parents=True, exist_ok=True)
    if backend not in ("local", "dask"):
        raise ValueError(f"backend={backend!r}: expected 'local' or 'dask'")
    if workers < 1:
        raise ValueError(f"workers={workers}: need at least 1")
    todo = [j for j in jobs if not result_path(out_dir, j).is_file()]
    bar = tqdm(total=len(jobs), initial=len(jobs) - len(todo), desc="sweep", unit="job", disable=not progress)
    if todo:
        if len(todo) < len(jobs):
            bar.write(f"resuming: {len(jobs) - len(todo)} of {len(jobs)} jobs already finished in {out_dir}")
        if backend == "local":
            _run_local(todo, job_fn, out_dir, workers, bar)
        else:
            _run_dask(todo, job_fn, out_dir, workers, scheduler, bar)
    bar.close()
    return [json.loads(result_path(out_dir, j).read_text()) for j in jobs]


def _run_local(todo, job_fn, out_dir, workers, bar) -> None:
    if workers == 1:
        for job in todo:
            bar.write(_line(_run_one(job_fn, job, str(out_dir))))
            bar.update()
        return
    with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
        futures = {pool.submit(_run_one, job_fn, job, str(out_dir)): job for job in todo}
        for fut in as_completed(futures):
            bar.write(_line(fut.result()))
            bar.update()


def _run_dask(todo, job_fn, out_dir, workers, scheduler, bar) -> None:
    try:
        from dask.distributed import Client, LocalCluster
        from dask.distributed import as_completed as dask_completed
    except ImportError:
        raise RuntimeError("backend='dask' needs the optional extra: pip install 'ultra_lite[cluster]'") from None
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    try:
        futures = [client.submit(_run_one, job_fn, job, str(out_dir), key=f"ultra-{job.key}", pure=False) for job in todo]
        for fut in dask_completed(futures):
            bar.write(_line(fut.result()))
            bar.update()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def describe(jobs: Sequence[Job]) -> list[dict]:
    return [asdict(j) for j in jobs]
