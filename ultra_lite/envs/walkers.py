"""Walkers that need no observation: the uniform random policy and the oracle random walker, run
on the fixed object-goal episodes straight on the pose graph and the success table.

Stepping a :class:`~ultra_lite.envs.core.NavCore` is a look-up in the pose graph's transition
table (``next_pose``) and a Done is judged by the success table (:mod:`ultra_lite.envs.success`);
these walkers do exactly that without rendering an image or computing a feature, so a few
hundred episodes take a fraction of a second.

* ``oracle=False``: a uniform draw of the six actions at every step (Done included): the
  semantics of the Random row (:class:`ultra_lite.algos.baselines.RandomPolicy`), with its own
  random stream.
* ``oracle=True``: uniform random *moves*, and Done exactly when a Done would succeed: what a
  walker that recognises its target perfectly but never plans would score — the task's headroom
  for recognition alone.
"""

from __future__ import annotations

import numpy as np

from ultra_lite.envs.metrics import spl_term
from ultra_lite.envs.success import success_mask
from ultra_lite.envs.tasks import EVAL_MAX_STEPS, ObjectGoalEpisode
from ultra_lite.world.graph import pose_graph
from ultra_lite.world.lattice import NUM_ACTIONS, Action

__all__ = ["done_success_after_moves", "random_walk"]

_MOVES = NUM_ACTIONS - 1  # the five moves are actions 0..4, Done is 5
assert int(Action.Done) == _MOVES


def random_walk(episodes: list[ObjectGoalEpisode], *, oracle: bool = False, seed: int = 0,
                max_steps: int = EVAL_MAX_STEPS) -> list[dict]:
    """Each episode once -> records ``{scene, category, target, L, steps, success, spl}`` (what
    :func:`ultra_lite.envs.metrics.summarize` reads). Actions from ``default_rng(seed)``."""
    if max_steps < 1:
        raise ValueError(f"max_steps={max_steps}: need at least 1")
    rng = np.random.default_rng(seed)
    records = []
    for ep in episodes:
        graph = pose_graph(ep.scene)
        nxt = graph.next_pose
        ok = success_mask(ep.scene, ep.target)
        g = graph.index(ep.start)
        success, steps = False, max_steps
        for t in range(max_steps):
            if oracle:
                a = _MOVES if ok[g] else int(rng.integers(0, _MOVES))
            else:
                a = int(rng.integers(0, NUM_ACTIONS))
            g = int(nxt[g, a])
            if a == _MOVES:
                success, steps = bool(ok[g]), t + 1
                break
        records.append({"scene": ep.scene, "category": ep.category, "target": ep.target, "L": ep.L,
                        "steps": steps, "success": success, "spl": spl_term(success, ep.L, steps)})
    return records


def done_success_after_moves(episodes: list[ObjectGoalEpisode], max_moves: int, walks: int = 8,
                             seed: int = 0) -> np.ndarray:
    """``(max_moves + 1,)`` float: the probability that a Done succeeds after ``k`` uniform random
    moves from the episodes' starts, ``k = 0..max_moves`` (``walks`` walks from every start)."""
    rng = np.random.default_rng(seed)
    hits = np.zeros(max_moves + 1)
    n = 0
    for ep in episodes:
        graph = pose_graph(ep.scene)
        ok = success_mask(ep.scene, ep.target)
        g = np.full(walks, graph.index(ep.start), dtype=np.int64)
        hits[0] += ok[g].sum()
        for k in range(1, max_moves + 1):
            g = graph.next_pose[g, rng.integers(0, _MOVES, walks)].astype(np.int64)
            hits[k] += ok[g].sum()
        n += walks
    return hits / max(n, 1)
