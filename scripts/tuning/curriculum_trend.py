"""Does the generator's curriculum rise? Slope of generator steps, distance s0->s* and the
learner's success rate r against the task index, with a one-sided permutation test.

    python scripts/tuning/curriculum_trend.py runs/train_quick/meta_train.jsonl [more logs ...]

For each log: blocks of a fifth of the tasks, the least-squares slope per 100 tasks, and
p = P(slope of a random reordering >= the observed slope) over 5000 reorderings (seed 0).
A small p means the rise is unlikely to be an accident of the order.
"""

import json
import sys

import numpy as np

KEYS = (("generator/steps", "steps"), ("generator/distance", "distance"), ("learner/success_rate", "r"))


def trend(y: np.ndarray, rng: np.random.Generator, n: int = 5000) -> tuple[float, float]:
    t = np.arange(len(y))
    slope = np.polyfit(t, y, 1)[0]
    perm = np.array([np.polyfit(t, rng.permutation(y), 1)[0] for _ in range(n)])
    return 100 * slope, float((perm >= slope).mean())


def main(paths) -> int:
    if not paths:
        print(__doc__)
        return 2
    for path in paths:
        recs = [json.loads(line) for line in open(path) if line.strip()]
        print(f"{path}: {len(recs)} tasks")
        if len(recs) < 10:
            print("  too few tasks for a trend")
            continue
        blocks = np.array_split(np.arange(len(recs)), 5)
        for key, name in KEYS:
            y = np.array([r[key] for r in recs], dtype=float)
            slope, p = trend(y, np.random.default_rng(0))
            means = " -> ".join(f"{y[b].mean():.2f}" for b in blocks)
            print(f"  {name:9s} by fifths {means}; slope {slope:+.2f} per 100 tasks, permutation p = {p:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
