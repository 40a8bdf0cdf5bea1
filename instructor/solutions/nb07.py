"""Solutions to notebook 07 (transfer)."""

from __future__ import annotations

import numpy as np


def nearest_targets(vectors, classes, query, k):
    """Returns a list of k class names, most similar first."""
    v = np.asarray(vectors, dtype=float)
    v = v / np.linalg.norm(v, axis=1, keepdims=True)
    q = list(classes).index(query)
    sim = v @ v[q]
    order = [i for i in np.argsort(-sim, kind="stable") if i != q]
    return [classes[i] for i in order[:k]]


def master_scalars(goal_dim, num_options, hidden):
    """goal_dim, num_options (K), hidden: ints. Returns the number of φ's scalars (an int)."""
    goal = goal_dim * 64 + 64 + 2 * 64 + 64 * 64 + 64  # Linear(goal_dim, 64), LayerNorm(64), gate Linear(64, 64)
    view = 256 * 64 + 64 + 2 * 64  # Linear(256, 64), LayerNorm(64)
    lstm = 4 * hidden * (64 + 64 + 6 + hidden) + 8 * hidden  # LSTMCell(134, hidden)
    heads = (num_options + 2) * (hidden + 1)  # Linear(hidden, K + 2)
    return goal + view + lstm + heads


def select_best(history, metric):
    """history: list of dicts; metric: e.g. "spl_all". Returns the chosen dict."""
    best = None
    for record in history:
        if best is None or record[f"val/{metric}"] > best[f"val/{metric}"]:
            best = record
    return best


def toy_transfer(state, task, updates):
    """state: toy_state(seed) (notebook 6); task: a ToyTask; updates: int. Returns the success rate."""
    import torch

    from ultra_lite.algos.a2c import Episodes, Runner, a2c_loss, collect_rollout, make_adam

    cfg, policy, env = state.config, state.policy, state.env
    env.set_task(task)
    policy.theta.load_state_dict(state.meta_theta.state_dict())  # the meta-trained θ ...
    policy.reset_master(state.gen, goal="vector", goal_dim=env.length)  # ... and a new master, word-vector goal
    policy.train_shared = False  # θ frozen: no gradient, not in the optimizer
    opt = make_adam(policy.master_parameters(), lr=cfg.master_lr)
    runner, episodes = Runner.start(env, policy), Episodes()
    for _ in range(updates):
        rollout = collect_rollout(runner, policy, cfg.a2c.rollout_steps, state.gen)
        loss, _ = a2c_loss(rollout, cfg.a2c, policy.num_options)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(policy.master_parameters(), cfg.a2c.max_grad_norm)
        opt.step()
        episodes.extend(rollout.episodes)
    return episodes.success_rate()


def expected_best_of_two(mu, sigma):
    """Two checkpoints whose validation scores are independent N(mu, sigma²). Returns the expected validation score of the better one (a float)."""
    import math

    return mu + sigma / math.sqrt(math.pi)
