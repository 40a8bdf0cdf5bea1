"""Whether the generator rows' image-goal pre-training still collapses to an immediate Done.

Runs ``algos.baselines.pretrain_random_gen`` / ``pretrain_handcrafted`` with the ``ref2m`` job's
config for ``--updates`` updates and prints the loop's summary with its frames an episode (a
collapsed loop ends every episode at once: 1-1.5 frames an episode and no success):

    python scripts/tuning/image_goal_pretraining.py a3c_random_gen --updates 200
    python scripts/tuning/image_goal_pretraining.py a3c_handcrafted_gen --updates 200 --set done_init=prior

The rows' default has the Done prior (``algos.baselines.IMAGE_GOAL_DONE_KL``);
``--set a2c.done_kl_coef=0`` runs the loop without it, which collapsed the random generator's
between 800 and 1,600 updates (docs/tuning.md).
"""

from __future__ import annotations

import argparse
import dataclasses
import json

from ultra_lite.algos.baselines import pretrain_handcrafted, pretrain_random_gen
from ultra_lite.configs import override
from ultra_lite.experiments.methods import job_configs
from ultra_lite.provenance import setup_torch

LOOPS = {"a3c_random_gen": pretrain_random_gen, "a3c_handcrafted_gen": pretrain_handcrafted}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("method", choices=sorted(LOOPS))
    ap.add_argument("--updates", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="FIELD=VALUE")
    args = ap.parse_args()
    setup_torch(1)
    cfg = dataclasses.replace(job_configs(args.method, "ref2m", args.seed).pretrain, updates=args.updates)
    for item in args.sets:
        field, _, value = item.partition("=")
        cfg = override(cfg, field, value, field)[0]
    _, summary = LOOPS[args.method](cfg)
    summary["frames_per_episode"] = summary["frames"] / max(1, summary["episodes"])
    print(json.dumps({"method": args.method, "set": args.sets, **summary}))


if __name__ == "__main__":
    main()
