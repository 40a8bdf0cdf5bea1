"""Does a master that is *not* fresh for every task let Algorithm 1's sub-policies differentiate?

    python scripts/tuning/persistent_master.py --tasks 400 --seed 0 [--persistent | --fresh] [--try "FIELD=VALUE,..."]

Runs ``algos.ultra.meta_train`` at the ref2m profile's settings (``job_configs("ultra", "ref2m")``,
today's defaults) for ``--tasks`` tasks. With ``--persistent`` the master φ is drawn once, for the
first task, and then kept from task to task (its Adam is still new each task): a departure from
Algorithm 1 (section 3.4 re-initialises φ for every task), made here only to test a cause — that
a fresh master chooses its options near evenly over a task's W + J updates, so every sub-policy
receives about the same gradient. ``--fresh`` (the default) is Algorithm 1 itself, the control.
``--try``: overrides of ``MetaTrainConfig``, read by ``frontier.py``'s ``config_for`` (a comma-separated list).
Prints ``algos.ultra.meta_training_stats`` of the log, the master's option-choice evenness
(``skills_at_meta_test.choice_evenness``) and the skill report's class counts of the last θ
(``algos.skills.SkillProbe``, its default probe), one JSON line.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import tempfile
from pathlib import Path

from ultra_lite.agents.hierarchical import HierarchicalPolicy
from ultra_lite.algos.skills import SkillProbe
from ultra_lite.algos.ultra import meta_train, meta_training_stats
from ultra_lite.runs import RunDir


def _sibling_script(name: str):
    spec = importlib.util.spec_from_file_location(name, Path(__file__).with_name(f"{name}.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


_sibling = _sibling_script("skills_at_meta_test")
_frontier = _sibling_script("frontier")


def keep_the_first_master() -> None:
    """Patch ``HierarchicalPolicy.reset_master`` so that only a policy's first call draws φ."""
    draw = HierarchicalPolicy.reset_master

    def reset_once(self, generator, goal=None, goal_dim=None):
        if goal is None and getattr(self, "_master_drawn", False):
            return
        self._master_drawn = True
        draw(self, generator, goal, goal_dim)

    HierarchicalPolicy.reset_master = reset_once


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tasks", type=int, default=400)
    ap.add_argument("--seed", type=int, default=0)
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--persistent", action="store_true")
    mode.add_argument("--fresh", action="store_true")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--try", dest="tried", default="")
    args = ap.parse_args()
    if args.persistent:
        keep_the_first_master()
    cfg = _frontier.config_for(args.tried, args.tasks, args.seed)  # the ref2m job's config, its overrides
    out = args.out or Path(tempfile.mkdtemp(prefix="persistent-master-"))
    ms = meta_train(cfg, out=out, progress=False)
    stats = meta_training_stats(RunDir(out).read_log("meta_train"))
    even = _sibling.choice_evenness(out / "meta_train.jsonl")
    counts = SkillProbe().measure(ms.meta_theta["subpolicies"], ms.policy.option_len)["counts"]
    print(json.dumps({"master": "persistent" if args.persistent else "fresh", "try": args.tried or "(defaults)",
                      "seed": args.seed, "tasks": args.tasks,
                      **{k: round(v, 4) if isinstance(v, float) else v for k, v in stats.items()},
                      "option_share_entropy_over_log_k": round(even["entropy_over_log_k"], 4),
                      "largest_option_share": round(even["largest_share"], 4), "skill_counts": counts}))


if __name__ == "__main__":
    main()
