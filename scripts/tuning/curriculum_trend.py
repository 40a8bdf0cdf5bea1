"""Does the generator's curriculum rise? Slope of generator steps, distance s0->s* and the
learner's success rate r against the task index, with a one-sided permutation test.

    python scripts/tuning/curriculum_trend.py runs/train_quick/meta_train.jsonl [more logs ...]
    python scripts/tuning/curriculum_trend.py --pooled runs/train_quick_seed{0,1,2}/meta_train.jsonl

For each log: blocks of a fifth of the tasks, the least-squares slope per 100 tasks, and
p = P(slope of a random reordering >= the observed slope) over 5000 reorderings (seed 0).
A small p means the rise is unlikely to be an accident of the order.

``--pooled`` adds one test over all the logs together (runs of the same profile, other seeds):
the statistic is the mean of the runs' slopes, and each reordering shuffles every run's tasks
within that run (a stratified permutation test), so a run's level never passes for a trend.
"""

import argparse
import json
import sys

import numpy as np

KEYS = (("generator/steps", "steps"), ("generator/distance", "distance"), ("learner/success_rate", "r"))
REORDERINGS = 5000


def slope(y: np.ndarray) -> float:
    return float(np.polyfit(np.arange(len(y)), y, 1)[0])


def trend(y: np.ndarray, rng: np.random.Generator, n: int = REORDERINGS) -> tuple[float, float]:
    """Slope per 100 tasks and its one-sided permutation p."""
    s = slope(y)
    perm = np.array([slope(rng.permutation(y)) for _ in range(n)])
    return 100 * s, float((perm >= s).mean())


def pooled_trend(ys: list[np.ndarray], rng: np.random.Generator, n: int = REORDERINGS) -> tuple[float, float]:
    """Mean slope per 100 tasks over runs, and its stratified one-sided permutation p."""
    s = np.mean([slope(y) for y in ys])
    perm = np.array([np.mean([slope(rng.permutation(y)) for y in ys]) for _ in range(n)])
    return 100 * s, float((perm >= s).mean())


def load(path: str) -> list[dict]:
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("logs", nargs="+", help="meta_train.jsonl files")
    ap.add_argument("--pooled", action="store_true", help="also one test over all the logs together")
    args = ap.parse_args(argv)
    runs = []
    for path in args.logs:
        recs = load(path)
        print(f"{path}: {len(recs)} tasks")
        if len(recs) < 10:
            print("  too few tasks for a trend")
            continue
        runs.append(recs)
        blocks = np.array_split(np.arange(len(recs)), 5)
        for key, name in KEYS:
            y = np.array([r[key] for r in recs], dtype=float)
            s, p = trend(y, np.random.default_rng(0))
            means = " -> ".join(f"{y[b].mean():.2f}" for b in blocks)
            print(f"  {name:9s} by fifths {means}; slope {s:+.2f} per 100 tasks, permutation p = {p:.3f}")
    if args.pooled:
        if len(runs) < 2:
            print("--pooled needs at least two logs with 10 or more tasks", file=sys.stderr)
            return 2
        print(f"pooled over {len(runs)} runs ({sum(map(len, runs))} tasks):")
        for key, name in KEYS:
            ys = [np.array([r[key] for r in recs], dtype=float) for recs in runs]
            s, p = pooled_trend(ys, np.random.default_rng(0))
            print(f"  {name:9s} mean slope {s:+.2f} per 100 tasks, stratified permutation p = {p:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
