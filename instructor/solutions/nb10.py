"""Solutions to notebook 10 (the sub-policies)."""

from __future__ import annotations

import numpy as np


def action_distribution(actions, num_actions):
    """actions: list of ints. Returns a (num_actions,) float array summing to 1."""
    counts = np.bincount(np.asarray(actions, dtype=int), minlength=num_actions)[:num_actions].astype(float)
    return counts / counts.sum()


def jensen_shannon(p, q):
    """p, q: probability vectors (numpy arrays). Returns the JSD in bits (a float)."""
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    m = 0.5 * (p + q)

    def kl(a, b):
        nz = a > 0
        return float(np.sum(a[nz] * np.log2(a[nz] / b[nz])))

    return 0.5 * kl(p, m) + 0.5 * kl(q, m)


def consistency(distributions):
    """distributions: dict scene -> probability vector. Returns a float in [0, 1] (or nan)."""
    names = list(distributions)
    pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1:]]
    if not pairs:
        return float("nan")
    return 1.0 - float(np.mean([jensen_shannon(distributions[a], distributions[b]) for a, b in pairs]))


def run_subpolicy(policy, k, scene, steps):
    """policy: a HierarchicalPolicy; k: a sub-policy; scene: a scene id. Returns the list of actions."""
    import torch

    from ultra_lite.agents.core import MOVE_ACTIONS
    from ultra_lite.envs.scene_cache import SceneTable, get_runtime
    from ultra_lite.viz.rollouts import central_start

    graph = get_runtime(scene).graph
    table = SceneTable([scene], observation="features")
    encoder, subs = policy.theta["encoder"], policy.theta["subpolicies"]
    idx, actions = central_start(graph), []
    with torch.no_grad():
        for _ in range(steps):
            x = encoder.encode(table.observe(np.array([idx]))[encoder.obs_key])  # the frozen features of the view
            move = int(subs(x)[0, k].argmax())  # sub-policy k's most probable move
            a = int(MOVE_ACTIONS[move])
            actions.append(a)
            idx = int(graph.next_pose[idx, a])
    return actions


def jsd_point_vs_uniform(A):
    """Returns the Jensen–Shannon divergence in bits between a sub-policy that always takes one action and the uniform distribution over A actions (a float)."""
    import math

    kl_point = math.log2(2 * A / (A + 1))
    kl_uniform = math.log2(2 / (A + 1)) / A + (A - 1) / A
    return 0.5 * (kl_point + kl_uniform)
