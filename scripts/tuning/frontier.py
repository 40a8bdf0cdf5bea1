"""Algorithm 1's curriculum, episodes and Reptile direction under --set overrides of its config.

Runs ``algos.ultra.meta_train`` at the ref2m profile's per-task settings (B = 32, T = 10, W, J)
for ``--tasks`` tasks and prints ``algos.ultra.meta_training_stats`` of its log, for each
``--try`` (a comma-separated list of FIELD=VALUE overrides of ``MetaTrainConfig``):

    python scripts/tuning/frontier.py --tasks 120 --try "" --try "lam=0.05" --try "meta_batch=4"

``--out DIR`` keeps each try's run directory (``DIR/<n>``; an existing one is resumed).
``--skills`` adds the skill report's class counts of the last θ (``algos.skills.SkillProbe``, its
default probe) and of θ_0, and the share of their movers' MoveAhead tries the walls refused over
40 steps (a pure MoveAhead: 0.86-0.89 from the probe's starts; a mover that reads the walls, less).
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

from ultra_lite.algos.skills import SkillProbe
from ultra_lite.algos.ultra import make_learner, meta_train, meta_training_stats
from ultra_lite.configs import override
from ultra_lite.experiments.methods import job_configs
from ultra_lite.runs import STREAM_INIT, RunDir, seeded


def config_for(overrides: str, tasks: int, seed: int):
    cfg = job_configs("ultra", "ref2m", seed).pretrain
    cfg = override(cfg, "num_tasks", str(tasks), "num_tasks")[0]
    for item in filter(None, (x.strip() for x in overrides.split(","))):
        field, _, value = item.partition("=")
        cfg = override(cfg, field, value, field)[0]
    return cfg


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tasks", type=int, default=120)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--try", dest="tries", action="append", default=None)
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--skills", action="store_true")
    args = ap.parse_args()
    probe = SkillProbe() if args.skills else None
    for n, tried in enumerate(args.tries or [""]):
        cfg = config_for(tried, args.tasks, args.seed)
        out = (args.out / str(n)) if args.out else Path(tempfile.mkdtemp(prefix="frontier-"))
        ms = meta_train(cfg, out=out, progress=False)
        stats = meta_training_stats(RunDir(out).read_log("meta_train"))
        if probe is not None:
            n = ms.policy.option_len
            theta_0 = make_learner(cfg, seeded(cfg.seed, STREAM_INIT)[1]).theta["subpolicies"]
            for suffix, subs in (("", ms.meta_theta["subpolicies"]), ("_theta_0", theta_0)):
                measured = probe.measure(subs, n)
                stats["skill_counts" + suffix] = measured["counts"]
                stats["mover_blocked_40" + suffix] = [round(sp["steps_40"]["blocked_move_share"], 3)
                                                      for sp in measured["subpolicies"] if "mover" in sp["classes"]]
        print(json.dumps({"try": tried or "(defaults)", "seed": args.seed, **{k: round(v, 4) if isinstance(v, float)
                                                                          else v for k, v in stats.items()}}))


if __name__ == "__main__":
    main()
