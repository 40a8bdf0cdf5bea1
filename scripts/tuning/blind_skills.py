"""Is the hand-written skills' edge their read of the walls? The row with MoveAhead never blocked.

    python scripts/tuning/blind_skills.py --seeds 0,2,4 --out DIR

Runs the row "Hand-written skills (frozen)" (``experiments.methods.run_method``, profile
``ref2m``, meta-testing and test only: the row has no pre-training) with one change, made only
here: the skills' read of the env's true state (``agents.skills.privileged_flags``) reports
MoveAhead as never blocked. So ``forward_left`` and ``forward_right`` become MoveAhead alone and
the wander may walk into a wall, as a learned sub-policy that sees only its view's features can;
the horizon read stays (the glances still return to level: a sub-policy could count its own
looks). Everything else is the row's: its K = 7, N, master, budget and seeds. Prints each seed's
test metrics, one JSON line a seed, beside the committed row's (``data/results/ref2m``).

The patch lives in this process only (the runner's workers are spawned and would not see it), so
run one process per group of seeds. Its run directories record this checkout's code fingerprint,
which does not name the patch: they are a probe, not results to commit.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch

import ultra_lite.agents.skills as skills
from ultra_lite.experiments.methods import run_method
from ultra_lite.experiments.runner import load_results, reference_results_dir

_read = skills.privileged_flags


def never_blocked(obs: dict) -> torch.Tensor:
    """:func:`agents.skills.privileged_flags` with the blocked flag always 0."""
    flags = _read(obs).clone()
    flags[:, 0] = 0.0
    return flags


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", default="0,1,2,3,4")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    skills.privileged_flags = never_blocked
    committed = {r["seed"]: r["metrics"] for r in load_results(reference_results_dir())
                 if r["method_key"] == "handwritten"}
    for seed in (int(s) for s in args.seeds.split(",")):
        res = run_method("handwritten", seed, "ref2m", args.out / f"handwritten__seed{seed}")
        print(json.dumps({"seed": seed, "blind": res["metrics"], "committed": committed.get(seed)}), flush=True)


if __name__ == "__main__":
    main()
