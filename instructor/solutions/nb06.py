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


def toy_run_task(state, task):
    """state: the toy meta-learner (see toy_state); task: a ToyTask. Returns a dict."""
    import torch

    from ultra_lite.algos.a2c import Episodes, Runner, a2c_loss, collect_rollout, make_adam
    from ultra_lite.algos.reptile import reptile_step

    cfg, policy, env, gen = state.config, state.policy, state.env, state.gen
    env.set_task(task)
    policy.reset_master(gen)  # a fresh φ for every task (Section 3.4)
    policy.theta.load_state_dict(state.meta_theta.state_dict())  # the working copy starts at θ
    runner, episodes, K = Runner.start(env, policy), Episodes(), policy.num_options

    def update(optimizers, params):
        rollout = collect_rollout(runner, policy, cfg.a2c.rollout_steps, gen)
        loss, _ = a2c_loss(rollout, cfg.a2c, K)
        for opt in optimizers:
            opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(params, cfg.a2c.max_grad_norm)
        for opt in optimizers:
            opt.step()
        episodes.extend(rollout.episodes)

    policy.train_shared = False  # lines 9-12: warm-up, φ only
    phi_opt = make_adam(policy.master_parameters(), lr=cfg.master_lr)
    for _ in range(cfg.warmup_updates):
        update([phi_opt], policy.master_parameters())
    policy.train_shared = True  # line 13: θ̃ = θ; lines 14-18: joint period, φ and θ̃
    for _ in range(cfg.joint_updates):  # θ̃'s Adam is the run's one inner optimizer (state kept across tasks)
        update([phi_opt, state.theta_optimizer], list(policy.parameters()))
    step_norm = reptile_step(state.meta_theta.parameters(), policy.theta.parameters(), state.meta_optimizer)  # line 19
    return {"success_rate": episodes.success_rate(), "step_norm": step_norm}


def indifferent_success(n, k, lam):
    """Returns the learner's success rate r at which a task of n steps earns the generator R_G = 0 under Eq. 3 with η = 0 (a float; it may be negative)."""
    return 1.0 - lam * n / k
