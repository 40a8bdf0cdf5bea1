"""Where Algorithm 1's learner can succeed, and whether that moves over meta-training.

    python scripts/tuning/r_by_distance.py data/results/ref2m/runs/ultra__seed0 [more run dirs]

For each run directory (a job's, whose log is ``pretrain/meta_train.jsonl``, or a
``scripts/tuning/frontier.py --out`` directory's ``meta_train.jsonl``): the task's success rate r
(``learner/success_rate``, Eq. 3's r over the joint period) by the task's distance (fewest actions
from s_0 to s*, ``generator/distance``) in the first and the second half of the run's tasks, with
how many tasks each mean is over, the share of the run's tasks at distance 1, and at each
distance the share of the run's tasks with r = 0 (``zero_dK``; ``zero_d4+``: distance 4 or more).
One line a directory.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ultra_lite.algos.ultra import halves_at_distance
from ultra_lite.runs import RunDir


def log_dir(run: Path) -> Path:
    for d in (run / "pretrain", run):
        if (d / "meta_train.jsonl").is_file():
            return d
    raise SystemExit(f"{run}: no pretrain/meta_train.jsonl or meta_train.jsonl")


def r_by_distance(records: list[dict], distances=(1, 2, 3)) -> dict:
    recs = [x for x in records if "learner/success_rate" in x and "generator/distance" in x]
    r = [x["learner/success_rate"] for x in recs]
    d = [x["generator/distance"] for x in recs]
    out = {"tasks": len(r), "distance_1_share": round(sum(k == 1 for k in d) / max(1, len(d)), 3)}
    for k in distances:
        for name, v in zip(("first", "second"), halves_at_distance(r, d, k)):
            out[f"r_d{k}_{name}_half"] = round(float(v.mean()), 3) if len(v) else None
            out[f"n_d{k}_{name}_half"] = len(v)
    for k in distances:
        at = [x == 0 for x, dk in zip(r, d) if dk == k]
        out[f"zero_d{k}"] = round(sum(at) / len(at), 3) if at else None
    far = [x == 0 for x, dk in zip(r, d) if dk > max(distances)]
    out[f"zero_d{max(distances) + 1}+"] = round(sum(far) / len(far), 3) if far else None
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", type=Path)
    args = ap.parse_args()
    for run in args.runs:
        print(json.dumps({"run": str(run), **r_by_distance(RunDir(log_dir(run)).read_log("meta_train"))}))


if __name__ == "__main__":
    main()
