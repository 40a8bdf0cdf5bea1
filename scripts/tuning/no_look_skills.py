"""Do the hand-written skills' glances matter? The row with its two glances replaced by moves.

    python scripts/tuning/no_look_skills.py --seeds 0,2,4 --out DIR

Runs the row "Hand-written skills (frozen)" (``experiments.methods.run_method``, profile
``ref2m``, meta-testing and test only: the row has no pre-training) with one change, made only
here: its skill set. ``glance_down`` and ``glance_up`` (look away and back, the only skills that
change the camera's horizon) become a second ``forward_left`` and ``forward_right``, so K stays 7
and no skill ever looks up or down; the read of the walls stays. Algorithm 1's generator has no
LookUp / LookDown (image-goal success ignores the horizon), so ULTRA's meta-training never asks
its θ to look; this measures what looking is worth to the frozen-option design at object goals,
where a target may be in view only at another horizon. Prints each seed's test metrics, one JSON
line a seed, beside the committed row's (``data/results/ref2m``).

The patch lives in this process only (the runner's workers are spawned and would not see it), so
run one process per group of seeds. Its run directories record this checkout's code fingerprint,
which does not name the patch: they are a probe, not results to commit.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import ultra_lite.experiments.methods as methods
from ultra_lite.experiments.methods import run_method
from ultra_lite.experiments.runner import load_results, reference_results_dir

NO_LOOKS = ("forward_left", "forward_right", "rotate_left", "rotate_right", "forward_left", "forward_right", "wander")
"""The row's seven skills with the two glances replaced by the two forward skills."""
_spec_for = methods.policy_spec_for


def without_looks(kind: str, **kwargs) -> dict:
    """``policy_spec_for`` with :data:`NO_LOOKS` as the hand-written policy's skills."""
    if kind == "handwritten":
        kwargs["skills"] = list(NO_LOOKS)
    return _spec_for(kind, **kwargs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", default="0,1,2,3,4")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    methods.policy_spec_for = without_looks
    committed = {r["seed"]: r["metrics"] for r in load_results(reference_results_dir())
                 if r["method_key"] == "handwritten"}
    for seed in (int(s) for s in args.seeds.split(",")):
        res = run_method("handwritten", seed, "ref2m", args.out / f"handwritten__seed{seed}")
        print(json.dumps({"seed": seed, "no_looks": res["metrics"], "committed": committed.get(seed)}), flush=True)


if __name__ == "__main__":
    main()
