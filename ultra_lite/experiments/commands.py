"""``ultra-lite reproduce`` and ``ultra-lite report``.

``reproduce TABLE --profile P --seeds N --workers W --backend local|dask [--scheduler ADDR] --out DIR``
runs one job per (method, seed) (``experiments.runner``; resumable: rerun the same command after an
interruption; a job finished by other code or data is run again, its old files kept in
``DIR/stale/``), then writes into DIR: ``jobs/*.json`` (per-job results), ``table1.md``/``.csv`` and
``table2.md``/``.csv`` (for the tables whose rows were run), ``fig3_learning_curves.png``,
``fig5_k_sweep.png`` (when those jobs are there) and ``summary.md``. It ends by printing the
tables beside the paper's numbers, the verdict on each of the paper's claims, and the files it wrote.

``report --results DIR --readme README.md`` rewrites the README's section between
``<!-- results:start -->`` and ``<!-- results:end -->`` from DIR (``experiments.report``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ultra_lite.cli import out_dir_arg
from ultra_lite.experiments.profiles import PROFILES, get_profile
from ultra_lite.experiments.registry import METHODS, TABLES, get_method, methods_for


def _positive(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"{n}: must be at least 1")
    return n


def _seed_count(text: str) -> int:
    """``--seeds N``: how many seeds (0..N-1), a whole number >= 1."""
    try:
        return _positive(text)
    except argparse.ArgumentTypeError as e:
        raise argparse.ArgumentTypeError(f"{e}; --seeds N runs the seeds 0..N-1 (N >= 1)") from None


def register(subparsers) -> None:
    p = subparsers.add_parser("reproduce", help="run a table's or figure's sweep and write its tables and figures",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("table", help=f"what to reproduce: {', '.join(TABLES)}")
    p.add_argument("--profile", default="quick", help=f"budget: {', '.join(PROFILES)} (default quick)")
    p.add_argument("--seeds", type=_seed_count, default=None, help="seeds 0..N-1 (default: the profile's)")
    p.add_argument("--methods", default=None,
                   help="comma-separated method keys instead of the table's (valid: " + ", ".join(METHODS) + ")")
    p.add_argument("--workers", type=_positive, default=2, help="parallel jobs (default 2)")
    p.add_argument("--backend", default="local", help="local (process pool) or dask")
    p.add_argument("--scheduler", default=None, help="dask scheduler address (default: a LocalCluster)")
    p.add_argument("--out", type=out_dir_arg, default=None, help="output directory (default runs/<table>_<profile>)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_reproduce)

    r = subparsers.add_parser("report", help="write the README's Results section from a results directory")
    r.add_argument("--results", default="data/results/full", help="a reproduce output directory")
    r.add_argument("--readme", default="README.md", help="the README to rewrite")
    r.add_argument("--check", action="store_true", help="only say whether the README is up to date (exit 1 if not)")
    r.add_argument("--section", default="results",
                   help="the README section to write, between <!-- SECTION:start --> and <!-- SECTION:end --> "
                        "(default results)")
    r.set_defaults(func=cmd_report)


def _fail(msg: str) -> int:
    print(f"ultra-lite: error: {msg}", file=sys.stderr)
    return 2


def cmd_reproduce(args) -> int:
    from ultra_lite.experiments.methods import run_method
    from ultra_lite.experiments.report import console_report, write_outputs
    from ultra_lite.experiments.runner import Job, load_results, run_sweep
    from ultra_lite.provenance import check_output_path
    from ultra_lite.runs import check_run_dir, locked

    try:
        keys = methods_for(args.table)
        prof = get_profile(args.profile)
        if args.methods:
            keys = [get_method(k.strip()).key for k in args.methods.split(",") if k.strip()]
        if args.backend not in ("local", "dask"):
            raise ValueError(f"backend {args.backend!r} is not known; valid backends: local, dask")
        out = check_run_dir(check_output_path(args.out or f"runs/{args.table}_{prof.name}"), marker="jobs")
    except ValueError as e:
        return _fail(str(e))
    seeds = args.seeds or prof.default_seeds
    # Longest first (pre-training, then meta-testing only, then Random), so that workers finish together.
    keys = sorted(keys, key=lambda k: (get_method(k).pretrain == "none", get_method(k).transfer == "none"))
    jobs = [Job(k, s, prof.name) for s in range(seeds) for k in keys]
    print(f"reproduce {args.table}: {len(keys)} methods x {seeds} seeds = {len(jobs)} jobs, profile {prof.name}, "
          f"{args.workers} workers ({args.backend}), into {out}")
    with locked(out):  # one sweep at a time into `out` (experiments.runner, "One writer")
        run_sweep(jobs, run_method, out, workers=args.workers, backend=args.backend, scheduler=args.scheduler,
                  progress=not args.no_progress)
        written = write_outputs(out, args.table)
    print()
    print(console_report(load_results(out)))
    print(f"files in {out}:")
    for path in written:
        print(f"  {path}")
    print(f"  {out / 'jobs'}/ (one result per job), {out / 'runs'}/ (their run directories)")
    return 0


def cmd_report(args) -> int:
    from ultra_lite.experiments.report import update_readme

    try:
        changed = update_readme(Path(args.results), Path(args.readme), check=args.check, section=args.section)
    except (ValueError, FileNotFoundError) as e:
        return _fail(str(e))
    if args.check:
        print(f"{args.readme} ({args.section}): {'out of date' if changed else 'up to date'}")
        return 1 if changed else 0
    print(f"{'rewrote' if changed else 'unchanged'}: the {args.section} section of {args.readme}")
    return 0
