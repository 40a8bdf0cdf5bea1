"""Run ``ultra-lite reproduce`` on a SLURM cluster: one SLURM job per Dask worker, each worker one
core and one torch thread (``docs/cluster.md``).

    python scripts/slurm_sweep.py --jobs 16 --memory 3GB --walltime 08:00:00 [--account A] [--queue Q] \\
        [--interface ib0] [--python PATH] [--prologue 'source ~/ultra_lite/.venv/bin/activate'] [--cache DIR] \\
        -- reproduce all --profile ref2m --out runs/ref2m

It starts a Dask scheduler in this process (on the login node, or in a small SLURM job of its
own), asks SLURM for ``--jobs`` worker jobs (``dask_jobqueue.SLURMCluster``), and runs the
``reproduce`` command after ``--`` on them (``--backend dask --scheduler`` added). The workers need
the same commit of ``ultra_lite`` installed (a worker of other code or encoder weights is refused)
but no shared filesystem: each job runs in a scratch directory under the worker's ``$TMPDIR`` and
its files come back into ``--out`` here. ``--print-job-script`` prints the batch script one worker
job would be submitted with, and submits nothing.

``--memory`` is per worker job (one worker): a job's peak RSS plus headroom; ``docs/cluster.md``
gives the measured peak. ``--walltime`` is per worker job, which runs sweep jobs one after another
until the sweep ends: make it the expected wall time of the whole sweep on ``--jobs`` workers
(``python scripts/expected_wall_time.py --workers N``) plus the longest job. A worker job that SLURM
ends early loses only the sweep job it was running, which Dask runs again on another worker.

PBS: ``dask_jobqueue.PBSCluster`` takes the same arguments (``job_cpu`` aside); this script builds
SLURM's only.
"""

from __future__ import annotations

import argparse
import sys


def slurm_cluster_kwargs(memory: str, walltime: str, account: str | None = None, queue: str | None = None,
                         interface: str | None = None, prologue: list[str] | None = None,
                         cache: str | None = None, python: str | None = None) -> dict:
    """The arguments of ``SLURMCluster`` for this recipe: a job of one task on one core, holding one
    Dask worker process of one thread, one torch thread and one feature thread, ``memory`` each."""
    env = ["export OMP_NUM_THREADS=1", "export MKL_NUM_THREADS=1", "export ULTRA_LITE_FEATURE_THREADS=1"]
    if cache:
        env.append(f"export ULTRA_LITE_CACHE={cache}")  # a feature cache the workers share (else each computes its own)
    kw = {"cores": 1, "processes": 1, "job_cpu": 1, "memory": memory, "walltime": walltime,
          "job_script_prologue": list(prologue or []) + env,
          "scheduler_options": {"dashboard_address": "127.0.0.1:8787"}}  # the dashboard: through an ssh tunnel
    if account:
        kw["account"] = account
    if queue:
        kw["queue"] = queue
    if interface:
        kw["interface"] = interface  # the network the compute nodes reach the scheduler on
    if python:
        kw["python"] = python  # the interpreter on the compute nodes (default: this one's path)
    return kw


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    rest = []
    if "--" in argv:
        i = argv.index("--")
        argv, rest = argv[:i], argv[i + 1:]
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--jobs", type=int, default=4, help="SLURM jobs, one Dask worker each (default 4)")
    ap.add_argument("--memory", required=True, help="memory per worker job, e.g. 3GB")
    ap.add_argument("--walltime", required=True, help="time limit per worker job, HH:MM:SS")
    ap.add_argument("--account", default=None)
    ap.add_argument("--queue", default=None, help="the SLURM partition")
    ap.add_argument("--interface", default=None, help="network interface of the scheduler, e.g. ib0")
    ap.add_argument("--prologue", action="append", default=[], help="a shell line run before the worker starts "
                    "(e.g. activating the environment); repeatable")
    ap.add_argument("--python", default=None, help="the Python on the compute nodes (default: this one's path)")
    ap.add_argument("--cache", default=None, help="a shared ULTRA_LITE_CACHE for the workers (default: each its own)")
    ap.add_argument("--print-job-script", action="store_true", help="print one worker job's batch script and exit")
    a = ap.parse_args(argv)
    if a.jobs < 1:
        ap.error(f"--jobs {a.jobs}: need at least 1")
    if not a.print_job_script and (not rest or rest[0] != "reproduce"):
        ap.error("give the reproduce command after --, e.g. -- reproduce table1 --profile ref2m --out runs/t1")
    from dask_jobqueue import SLURMCluster

    kw = slurm_cluster_kwargs(a.memory, a.walltime, a.account, a.queue, a.interface, a.prologue, a.cache, a.python)
    if a.print_job_script:  # nothing will connect: the scheduler listens on this host only
        kw = {**kw, "interface": None, "scheduler_options": {"host": "127.0.0.1", "dashboard_address": "127.0.0.1:0"}}
    cluster = SLURMCluster(**kw)
    try:
        if a.print_job_script:
            print(cluster.job_script())
            return 0
        cluster.scale(jobs=a.jobs)
        from ultra_lite.cli import main as cli

        return cli(rest + ["--backend", "dask", "--scheduler", cluster.scheduler_address, "--workers", str(a.jobs)])
    finally:
        cluster.close()


if __name__ == "__main__":
    sys.exit(main())
