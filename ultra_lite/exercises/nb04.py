"""Checks for notebook 04 (options)."""

from __future__ import annotations

import torch

from ultra_lite.exercises.grading import CheckResult, Grader
from ultra_lite.exercises.solutions import nb04 as solution


def _random_first(T: int, B: int, p: float, seed: int) -> torch.Tensor:
    first = torch.rand(T, B, generator=torch.Generator().manual_seed(seed)) < p
    first[0] = True
    return first


def _real_rollout():
    """A short rollout of the hierarchical policy on the toy corridor (seconds, fixed seed)."""
    from ultra_lite.agents import HierarchicalPolicy
    from ultra_lite.algos.a2c import Runner, collect_rollout
    from ultra_lite.algos.toy import ToyCorridorEnv

    env = ToyCorridorEnv(num_envs=4, seed=0, max_steps=9)
    policy = HierarchicalPolicy(num_options=3, option_len=3, generator=torch.Generator().manual_seed(0))
    with torch.no_grad():
        rollout = collect_rollout(Runner.start(env, policy), policy, 24, torch.Generator().manual_seed(0))
    first = torch.ones_like(rollout.done)
    first[1:] = rollout.done[:-1]
    return rollout, first


def check_decision_mask(decision_mask) -> CheckResult:
    g = Grader("check_decision_mask", decision_mask, forbid=(solution.decision_mask,))
    with g:
        for T, B, p, n, seed in ((12, 3, 0.0, 4, 0), (20, 5, 0.15, 4, 1), (16, 4, 0.3, 3, 2), (9, 2, 0.2, 1, 3)):
            first = _random_first(T, B, p, seed)
            got = g.call(first, n)
            g.equal(got, solution.decision_mask(first, n),
                    f"decision_mask(first of shape {(T, B)} with {int(first.sum())} episode starts, option_len={n})")
        rollout, first = _real_rollout()
        got = g.call(first, 3)
        g.equal(got, rollout.decision, "decision_mask(first of a real rollout, option_len=3)")
    return g.result()


def check_route(route) -> CheckResult:
    from ultra_lite.algos.a2c import route_to_subpolicies

    g = Grader("check_route", route, forbid=(route_to_subpolicies, solution.route))
    with g:
        for T, B, K, seed in ((5, 3, 4, 0), (10, 6, 7, 1), (3, 1, 2, 2)):
            gen = torch.Generator().manual_seed(seed)
            option = torch.randint(0, K, (T, B), generator=gen)
            sub_acted = torch.rand(T, B, generator=gen) < 0.8
            got = g.call(option, sub_acted, K)
            g.equal(got, route_to_subpolicies(option, sub_acted, K),
                    f"route(option {tuple(option.shape)}, sub_acted with {int((~sub_acted).sum())} Done steps, K={K})")
    return g.result()


def check_option_return(option_return) -> CheckResult:
    from ultra_lite.algos.a2c import option_advantages, option_rewards

    g = Grader("check_option_return", option_return, forbid=(option_rewards, option_advantages, solution.option_return))
    with g:
        cases = []
        for T, B, seed in ((12, 3, 0), (20, 4, 1)):
            gen = torch.Generator().manual_seed(seed)
            reward = torch.where(torch.rand(T, B, generator=gen) < 0.1, 5.0, -0.01)
            done = torch.rand(T, B, generator=gen) < 0.15
            first = torch.ones(T, B, dtype=torch.bool)
            first[1:] = done[:-1]
            from ultra_lite.exercises.solutions.nb04 import decision_mask

            cases.append((f"random rollout of shape {(T, B)}", reward, decision_mask(first, 4), done))
        rollout, _ = _real_rollout()
        cases.append(("a real rollout", rollout.reward, rollout.decision, rollout.done))
        for name, reward, decision, done in cases:
            got = g.call(reward, decision, done)
            g.close(got, option_rewards(reward, decision, done, 1.0)[0], f"option_return({name})")
    return g.result()
