"""The fixed object-goal evaluation episodes (``data/episodes/val.json``, ``test.json``).

Every method is scored on the same episodes. For each scene of the split, target classes (spread
evenly over the scene's) and start poses are drawn from a seeded generator, the starts from the
env's own start distribution (``ObjectGoalSpec.start_poses``: uniform over the reachable poses at
horizon 0, as SAVN's ``randomize_state``; a start may already see its target, L = 1), until each
category has its quota (SAVN: about 250 per category on test). L comes from the success table
(:mod:`ultra_lite.envs.success`). ``python -m ultra_lite.envs.episodes`` rewrites the files; ``--check``
verifies that they regenerate byte for byte.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from ultra_lite.envs.core import ObjectGoalSpec
from ultra_lite.envs.scene_cache import SceneTable
from ultra_lite.envs.tasks import EPISODES_DIR, ObjectGoalEpisode, load_episodes, save_episodes
from ultra_lite.world.lattice import LatticePose, from_lattice
from ultra_lite.world.scene import CATEGORIES
from ultra_lite.world.splits import split_scenes

PER_CATEGORY = {"val": 100, "test": 250}
SEEDS = {"val": 2020_1, "test": 2020_2}


def generate_episodes(split: str, per_category: int | None = None, seed: int | None = None) -> list[ObjectGoalEpisode]:
    if split not in PER_CATEGORY:
        raise ValueError(f"split={split!r}: fixed episodes exist for {sorted(PER_CATEGORY)}")
    per_category = per_category or PER_CATEGORY[split]
    rng = np.random.default_rng(SEEDS[split] if seed is None else seed)
    scenes = list(split_scenes(split))
    goals = ObjectGoalSpec(SceneTable(scenes))
    out: list[ObjectGoalEpisode] = []
    for cat in CATEGORIES:
        cat_scenes = [k for k, s in enumerate(scenes) if s.startswith(cat)]
        for n in range(per_category):
            k = cat_scenes[n % len(cat_scenes)]
            classes = sorted(goals.success[k])
            target = classes[(n // len(cat_scenes)) % len(classes)]
            graph = goals.table.runtimes[k].graph
            d = goals.dist[k][target]
            ok = goals.start_poses(k, target)
            local = int(ok[rng.integers(len(ok))])
            start = from_lattice(LatticePose(*map(int, graph.poses[local])))
            out.append(ObjectGoalEpisode(scenes[k], cat, start, target, int(d[local]) + 1))
    return out


def write_episodes(split: str, out_dir: Path = EPISODES_DIR) -> Path:
    eps = generate_episodes(split)
    long = sum(e.L >= 5 for e in eps)
    meta = {"split": split, "seed": SEEDS[split], "per_category": PER_CATEGORY[split], "n": len(eps),
            "n_l5": long, "L": "poses on the shortest path to any pose where a Done succeeds (ultra_lite.envs.success), start included"}
    path = Path(out_dir) / f"{split}.json"
    save_episodes(path, eps, meta)
    return path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--check", action="store_true", help="verify the committed files regenerate exactly")
    args = ap.parse_args(argv)
    for split in PER_CATEGORY:
        if args.check:
            if load_episodes(split) != generate_episodes(split):
                print(f"{split}: committed episodes differ from the generator", file=sys.stderr)
                return 1
            print(f"{split}: ok")
        else:
            path = write_episodes(split)
            meta = json.loads(path.read_text())["meta"]
            print(f"wrote {path}: {meta['n']} episodes, {meta['n_l5']} with L >= 5")
    return 0


if __name__ == "__main__":
    sys.exit(main())
