"""Do the sub-policies read the walls? P(MoveAhead) where it is blocked against where it is free.

    python scripts/tuning/wall_reading.py data/results/ref2m [MORE_RESULTS_DIRS ...] [--methods ultra,a3c]

For every hierarchical job of each results directory with a θ kept (``experiments.skills.
job_thetas``: the pre-trained θ, θ_0 rebuilt from the seed, and the θ meta-testing trained where
the row fine-tunes it), each sub-policy's mean P(MoveAhead) over the level poses of the skill
report's scenes (``algos.skills.SkillProbe``'s table) where MoveAhead is blocked and where it is
free (``SceneTable.privileged``, which no learner reads). A sub-policy that reads the walls moves
less where blocked: its *wall read* 1 − P(MA | blocked) / P(MA | free) is 1 for the hand-written
``forward_left`` and 0 for a blind one. Printed for the sub-policies with P(MoveAhead) ≥ 0.3 over
all level poses (the skill report's movers' action-mix threshold), one JSON line a θ; θ_0 is the
null (a random head's output also varies with the features, so its read is not exactly 0).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from ultra_lite.algos.skills import LEVEL, MOVER_P_MOVE, SkillProbe
from ultra_lite.experiments.skills import job_dirs, job_thetas
from ultra_lite.world.lattice import Action


@torch.no_grad()
def wall_read(subpolicies, x: torch.Tensor, blocked: np.ndarray) -> list[dict]:
    p = torch.softmax(subpolicies(x), -1)[..., int(Action.MoveAhead)].numpy()  # (P, K): MoveAhead is move 0
    rows = []
    for k in range(p.shape[1]):
        mean, at_wall, free = float(p[:, k].mean()), float(p[blocked, k].mean()), float(p[~blocked, k].mean())
        if mean >= MOVER_P_MOVE:
            rows.append({"k": k, "p_move": round(mean, 3), "p_move_blocked": round(at_wall, 3),
                         "p_move_free": round(free, 3), "wall_read": round(1 - at_wall / free, 3)})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dirs", nargs="+", type=Path)
    ap.add_argument("--methods", default="ultra,a3c,ultra_finetune")
    args = ap.parse_args()
    torch.set_num_threads(1)
    methods = set(args.methods.split(","))
    probe = SkillProbe()
    table = probe.table
    poses = np.concatenate([rt.graph.poses for rt in table.runtimes])
    level = np.flatnonzero(poses[:, 3] == LEVEL)
    x = torch.from_numpy(probe.features()[level])
    blocked = table.privileged(level)["privileged_blocked"]
    print(json.dumps({"level_poses": int(len(level)), "blocked_share": round(float(blocked.mean()), 4)}))
    for d in args.dirs:
        for key, run_dir in job_dirs(d):
            if key.split("__")[0] not in methods:
                continue
            j = job_thetas(run_dir)
            for which in ("theta", "theta_0", "theta_tested"):
                if j.get(which) is not None:
                    movers = wall_read(j[which], x, blocked)
                    mean = round(float(np.mean([m["wall_read"] for m in movers])), 3) if movers else None
                    print(json.dumps({"dir": str(d), "job": key, "theta": which, "mean_wall_read": mean,
                                      "movers": movers}), flush=True)


if __name__ == "__main__":
    main()
