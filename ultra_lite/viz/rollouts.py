"""Episode records from trained policies, for the figures (Figure 4 and the trajectory maps).

``subpolicy_records`` runs each sub-policy θ_k *alone* (no master) for a fixed number of steps from
the same start pose in several scenes: the paper's Figure 4 ("each sub-policy behaves
consistently across scenes"). Actions are the sub-policy's most probable move at each step
(deterministic, so a record shows the skill rather than sampling noise). The sub-policies see
what their perception reads (the frozen features of each pose, or its image for a pixels policy).
"""

from __future__ import annotations

import numpy as np
import torch

from ultra_lite.agents.core import MOVE_ACTIONS
from ultra_lite.envs.scene_cache import SceneTable, get_runtime
from ultra_lite.perception.modes import observation_mode
from ultra_lite.world.lattice import LatticePose, from_lattice


def central_start(graph) -> int:
    """The pose index at the reachable position nearest the room's centre, heading 0, horizon 0."""
    centre = np.array(graph.scene.bounds()).reshape(2, 2).mean(axis=0) / 0.25
    k = int(np.argmin(np.hypot(*(graph.positions - centre).T)))
    return graph.index(LatticePose(int(graph.positions[k][0]), int(graph.positions[k][1]), 0, 1))


@torch.no_grad()
def subpolicy_records(policy, scenes, steps: int = 16, width: int = 64, height: int = 64) -> dict:
    """``{(k, scene): record}`` for every sub-policy k of ``policy`` (a HierarchicalPolicy)."""
    encoder, subs = policy.theta["encoder"], policy.theta["subpolicies"]
    out = {}
    mode = observation_mode(getattr(policy, "perception", "pixels"))
    for sid in scenes:
        rt = get_runtime(sid, width, height)
        table = SceneTable([sid], width, height, observation=mode)
        start = central_start(rt.graph)
        K = subs.num_options
        idx = np.full(K, start, dtype=np.int64)
        poses = [[from_lattice(LatticePose(*map(int, rt.graph.poses[start])))] for _ in range(K)]
        actions = [[] for _ in range(K)]
        for _ in range(steps):
            obs = table.observe(idx)
            if getattr(policy, "privileged", False):  # the hand-written skills read the true state
                obs.update(table.privileged(idx))
            x = policy.subpolicy_input(obs, encoder.encode(obs[encoder.obs_key]))
            logits = subs(x)[torch.arange(K), torch.arange(K)]  # (K, moves): head k on its own trajectory
            moves = logits.argmax(-1).numpy()
            for k in range(K):
                a = int(MOVE_ACTIONS[moves[k]])
                idx[k] = rt.graph.next_pose[idx[k], a]
                actions[k].append(a)
                poses[k].append(from_lattice(LatticePose(*map(int, rt.graph.poses[idx[k]]))))
        for k in range(K):
            out[(k, sid)] = {"scene": sid, "target": None, "poses": [list(p) for p in poses[k]],
                             "actions": actions[k], "options": [k] * steps, "success": False}
    return out
