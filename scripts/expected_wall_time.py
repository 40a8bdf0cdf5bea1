"""Expected wall time of rerunning a results directory's jobs on N workers, from the jobs' recorded
times (``docs/cluster.md``).

    python scripts/expected_wall_time.py [--results data/results/ref2m] [--workers 1,2,4,8,16,32,86]

Each finished job's ``wall_time_s`` (``OUT/jobs/*.json``, as it ran: for the reference results,
one of two workers on this two-core machine) is scheduled longest first onto the worker that
frees first (LPT list scheduling, what a Dask cluster does with jobs submitted longest first);
printed per N: the makespan, the lower bound ``max(longest job, total / N)`` no schedule can beat,
and the parallel efficiency the makespan implies (total / (N x makespan)); then the fewest
workers whose makespan is the longest job's time. Worker start-up, the
transfer of files and a scene's first use on a fresh worker are not in the recorded times.
"""

from __future__ import annotations

import argparse
import heapq
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def job_times(results: Path) -> dict[str, float]:
    """``{job file stem: wall_time_s}`` of every finished job in ``results``."""
    times = {}
    for path in sorted((results / "jobs").glob("*.json")):
        rec = json.loads(path.read_text())
        if "wall_time_s" not in rec:
            raise ValueError(f"{path}: no wall_time_s")
        times[path.stem] = float(rec["wall_time_s"])
    if not times:
        raise ValueError(f"{results}: no finished jobs in {results / 'jobs'}")
    return times


def lpt_makespan(durations, workers: int) -> float:
    """Finish time of the last job when ``durations`` run longest first, each on the worker free first."""
    if workers < 1:
        raise ValueError(f"workers={workers}: need at least 1")
    free = [0.0] * workers
    for d in sorted(durations, reverse=True):
        heapq.heappush(free, heapq.heappop(free) + d)
    return max(free)


def _workers_arg(text: str) -> list[int]:
    try:
        ns = [int(part) for part in text.split(",") if part.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"--workers {text!r}: expected integers such as 1,2,8") from None
    if not ns or min(ns) < 1:
        raise argparse.ArgumentTypeError(f"--workers {text!r}: each must be at least 1")
    return ns


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--results", type=Path, default=ROOT / "data" / "results" / "ref2m")
    ap.add_argument("--workers", type=_workers_arg, default=[1, 2, 4, 8, 16, 32, 86])
    a = ap.parse_args(argv)
    try:
        times = job_times(a.results)
    except ValueError as e:
        print(f"expected_wall_time: error: {e}", file=sys.stderr)
        return 2
    total, longest = sum(times.values()), max(times.values())
    name = max(times, key=times.get)
    shown = a.results.resolve().relative_to(ROOT) if a.results.resolve().is_relative_to(ROOT) else a.results
    print(f"{len(times)} jobs in {shown}: {total / 60:.1f} min together, {min(times.values()) / 60:.1f}-"
          f"{longest / 60:.1f} min each (the longest: {name})")
    print(f"{'workers':>7}  {'wall time (LPT)':>15}  {'lower bound':>11}  {'efficiency':>10}")
    for n in a.workers:
        span = lpt_makespan(times.values(), n)
        bound = max(longest, total / n)
        print(f"{n:>7}  {span / 60:>11.1f} min  {bound / 60:>7.1f} min  {total / (n * span):>10.0%}")
    fewest = next(n for n in range(1, len(times) + 1) if lpt_makespan(times.values(), n) <= longest)
    print(f"the fewest workers that finish in the time of the longest job ({longest / 60:.1f} min): {fewest}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
