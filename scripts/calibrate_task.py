"""The task's difficulty on the fixed test episodes: the uniform random walker's Success and the
share of episodes with L >= 5 (environment.md, "Calibration").

    python scripts/calibrate_task.py                 # data/episodes/test.json, walker seeds 0-19
    python scripts/calibrate_task.py --split val --seeds 20
    python scripts/calibrate_task.py --fresh         # episodes the generator would write now
    python scripts/calibrate_task.py --evaluate 2    # also the kit's evaluation loop, seeds 0-1
    python scripts/calibrate_task.py --fresh --no-seen-starts   # the rule before 2026-12-16

The walker takes one of the six actions uniformly at random at every step (Done included: a Done
ends the episode, a success where :mod:`ultra_lite.envs.success` says so), for at most
``EVAL_MAX_STEPS`` = 100 steps, as the "Random" row of Table 1 (paper: 8.21 %). It is stepped on
the pose graphs' transition tables (the env's own tables; no images are needed), with one
``numpy.random.default_rng(seed)`` per walker seed. The 95 % interval is the normal
approximation over all (seed, episode) runs. ``exact`` is the walker's expected Success computed
without sampling (the distribution over poses propagated step by step), which the sampled figure
estimates. ``--evaluate N`` also scores the Random row's own policy
(``ultra_lite.algos.baselines.RandomPolicy``) with the kit's evaluation loop
(``ultra_lite.algos.transfer.evaluate``, the batched env and its images) at seeds 0..N-1: the same
walker through the code every method is scored with (slower: it renders what it visits).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ultra_lite.envs.episodes import generate_episodes  # noqa: E402
from ultra_lite.envs.success import success_mask  # noqa: E402
from ultra_lite.envs.tasks import EVAL_MAX_STEPS, load_episodes  # noqa: E402
from ultra_lite.world.graph import pose_graph  # noqa: E402
from ultra_lite.world.lattice import NUM_ACTIONS, Action, to_lattice  # noqa: E402


def _by_scene(episodes):
    """(scene, target) -> start pose indices."""
    groups = defaultdict(list)
    for ep in episodes:
        groups[(ep.scene, ep.target)].append(pose_graph(ep.scene).index(to_lattice(ep.start)))
    return groups


def sampled_success(episodes, seed: int, max_steps: int = EVAL_MAX_STEPS) -> np.ndarray:
    """(E,) bool: which episodes the walker with ``seed`` solves (episodes in file order)."""
    rng = np.random.default_rng(seed)
    out = np.zeros(len(episodes), dtype=bool)
    order = defaultdict(list)
    for k, ep in enumerate(episodes):
        order[(ep.scene, ep.target)].append(k)
    for key, starts in _by_scene(episodes).items():
        graph, ok = pose_graph(key[0]), success_mask(*key)
        pose = np.array(starts, dtype=np.int64)
        alive = np.ones(len(pose), dtype=bool)
        won = np.zeros(len(pose), dtype=bool)
        actions = rng.integers(0, NUM_ACTIONS, size=(max_steps, len(pose)))
        for t in range(max_steps):
            a = actions[t]
            pose = np.where(alive, graph.next_pose[pose, a], pose)
            done = alive & (a == Action.Done)
            won |= done & ok[pose]
            alive &= ~done
        out[order[key]] = won
    return out


def exact_success(episodes, max_steps: int = EVAL_MAX_STEPS) -> float:
    """The walker's expected Success (%) over the episodes, without sampling."""
    total = 0.0
    for key, starts in _by_scene(episodes).items():
        graph, ok = pose_graph(key[0]), success_mask(*key)
        P, E = graph.num_poses, len(starts)
        p = np.zeros((E, P))
        p[np.arange(E), starts] += 1.0
        base = (np.arange(E) * P)[:, None]
        for _ in range(max_steps):
            total += p[:, ok].sum() / NUM_ACTIONS
            nxt = np.zeros(E * P)
            for a in range(NUM_ACTIONS):
                if a != Action.Done:
                    nxt += np.bincount((base + graph.next_pose[:, a][None, :]).ravel(), p.ravel(), E * P)
            p = nxt.reshape(E, P) / NUM_ACTIONS
    return 100.0 * total / len(episodes)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--split", default="test", choices=["val", "test"])
    ap.add_argument("--seeds", type=int, default=20, help="walker seeds 0..N-1 (default 20)")
    ap.add_argument("--fresh", action="store_true", help="generate the episodes instead of loading the file")
    ap.add_argument("--no-seen-starts", action="store_true",
                    help="with --fresh: forbid starts where Done already succeeds (the kit's rule before 2026-12-16)")
    ap.add_argument("--evaluate", type=int, default=0, metavar="N",
                    help="also run the evaluation loop with the Random policy at seeds 0..N-1")
    args = ap.parse_args(argv)
    if args.no_seen_starts:
        if not args.fresh:
            ap.error("--no-seen-starts changes how episodes are drawn: it needs --fresh")
        import ultra_lite.envs.core as core

        core.START_MAY_SUCCEED = False
    episodes = generate_episodes(args.split) if args.fresh else load_episodes(args.split)
    L = np.array([ep.L for ep in episodes])
    runs = np.stack([sampled_success(episodes, s) for s in range(args.seeds)])
    p, n = runs.mean(), runs.size
    half = 1.96 * math.sqrt(p * (1 - p) / n)
    seeds = 100 * runs.mean(axis=1)
    print(f"{args.split}: {len(episodes)} episodes{' (fresh)' if args.fresh else ''}")
    print(f"random walker Success: {100 * p:.2f} % (95 % interval {100 * (p - half):.2f}-{100 * (p + half):.2f}, "
          f"{args.seeds} seeds x {len(episodes)} episodes; seeds range {seeds.min():.1f}-{seeds.max():.1f}); "
          f"exact {exact_success(episodes):.2f} %")
    print(f"L >= 5: {100 * (L >= 5).mean():.1f} % of episodes; median L {np.median(L):g}; "
          f"L = 1 (start already succeeds): {100 * (L == 1).mean():.1f} %")
    cats = np.array([ep.category for ep in episodes])
    for cat in dict.fromkeys(cats):
        sel = cats == cat
        print(f"  {cat:12s} {sel.sum():4d} episodes: walker {100 * runs[:, sel].mean():5.2f} %, "
              f"L >= 5 {100 * (L[sel] >= 5).mean():5.1f} %, median L {np.median(L[sel]):g}")
    if args.evaluate:
        from ultra_lite.algos.baselines import RandomPolicy
        from ultra_lite.algos.transfer import evaluate
        from ultra_lite.provenance import setup_torch

        setup_torch()
        figures = [evaluate(RandomPolicy(), episodes, seed=s, trace=False)["summary"]["success_all"]
                   for s in range(args.evaluate)]
        print(f"evaluation loop, Random policy, seeds 0-{args.evaluate - 1}: Success "
              f"{', '.join(f'{f:.1f}' for f in figures)} % (mean {np.mean(figures):.2f} %)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
