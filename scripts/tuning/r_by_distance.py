"""Where Algorithm 1's learner can succeed, and whether that moves over meta-training.

    python scripts/tuning/r_by_distance.py data/results/ref2m/runs/ultra__seed0 [more run dirs]

For each run directory (a job's, whose log is ``pretrain/meta_train.jsonl``, or a
``scripts/tuning/frontier.py --out`` directory's ``meta_train.jsonl``): the task's success rate r
(``learner/success_rate``, Eq. 3's r over the joint period) by the task's distance (fewest actions
from s_0 to s*, ``generator/distance``) in the first and the second half of the run's tasks, with
how many tasks each mean is over, and the share of the run's tasks at distance 1. One line a
directory.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


def log_of(run: Path) -> Path:
    for p in (run / "pretrain" / "meta_train.jsonl", run / "meta_train.jsonl"):
        if p.is_file():
            return p
    raise SystemExit(f"{run}: no pretrain/meta_train.jsonl or meta_train.jsonl")


def r_by_distance(path: Path, distances=(1, 2, 3)) -> dict:
    recs = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    recs = [x for x in recs if "learner/success_rate" in x and "generator/distance" in x]
    r = np.array([x["learner/success_rate"] for x in recs], dtype=float)
    d = np.array([x["generator/distance"] for x in recs], dtype=int)
    half = len(r) // 2
    out = {"tasks": len(r), "distance_1_share": round(float(np.mean(d == 1)), 3)}
    for k in distances:
        for name, sl in (("first", slice(0, half)), ("second", slice(half, None))):
            m = d[sl] == k
            out[f"r_d{k}_{name}_half"] = round(float(r[sl][m].mean()), 3) if m.any() else None
            out[f"n_d{k}_{name}_half"] = int(m.sum())
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", type=Path)
    args = ap.parse_args()
    for run in args.runs:
        print(json.dumps({"run": str(run), **r_by_distance(log_of(run))}))


if __name__ == "__main__":
    main()
