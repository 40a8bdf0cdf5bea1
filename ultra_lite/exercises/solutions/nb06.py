"""Solutions to notebook 06 (Algorithm 1)."""

from __future__ import annotations

import numpy as np


def frames_per_task(config):
    """config: a MetaTrainConfig. Returns the learner's frames on one task (an int)."""
    rollouts = config.warmup_updates + config.joint_updates
    return int(rollouts * config.a2c.rollout_steps * config.num_envs)


def generator_returns(kl_per_state, success_rate, k, lam, eta):
    """kl_per_state: (n+1,) array. Returns the (n+1,) returns-to-go (a numpy array)."""
    reward = eta * np.asarray(kl_per_state, dtype=float)
    reward[:-1] -= lam  # one action executed from each state but the last
    reward[-1] += k * (1.0 - success_rate)
    return np.cumsum(reward[::-1])[::-1]


def curriculum_slope(records, key):
    """records: list of dicts with "task" and key. Returns the slope (a float)."""
    t = np.array([r["task"] for r in records], dtype=float)
    y = np.array([r[key] for r in records], dtype=float)
    return float(np.polyfit(t, y, 1)[0])
