"""Checks for notebook 04 (options)."""

from __future__ import annotations

import torch

from ultra_lite.exercises.grading import CheckResult, Grader
from ultra_lite.exercises.reference import Reference

solution = Reference("nb04")


def _random_first(T: int, B: int, p: float, seed: int) -> torch.Tensor:
    first = torch.rand(T, B, generator=torch.Generator().manual_seed(seed)) < p
    first[0] = True
    return first


def _real_rollout():
    """A short rollout of the hierarchical policy on the toy corridor (seconds, fixed seed)."""
    from ultra_lite.agents import HierarchicalPolicy
    from ultra_lite.algos.a2c import Runner, collect_rollout
    from ultra_lite.envs.toy import ToyCorridorEnv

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
            cases.append((f"random rollout of shape {(T, B)}", reward, solution.decision_mask(first, 4), done))
        rollout, _ = _real_rollout()
        cases.append(("a real rollout", rollout.reward, rollout.decision, rollout.done))
        for name, reward, decision, done in cases:
            got = g.call(reward, decision, done)
            g.close(got, option_rewards(reward, decision, done, 1.0)[0], f"option_return({name})")
    return g.result()


def _undiscounted_bootstrap(reward, value, done, decision, bootstrap_value, gamma):
    """A wrong answer on purpose: discounted within the option, but bootstrapped with one γ."""
    from ultra_lite.algos.a2c import option_rewards

    R, disc = option_rewards(reward, decision, done, gamma)
    one = torch.where(disc > 0, torch.full_like(disc, gamma), disc)
    return _with_discount(R, one, value, done, decision, bootstrap_value)


def _with_discount(R, disc, value, done, decision, bootstrap_value):
    T = R.shape[0]
    adv = torch.zeros_like(R)
    next_v = bootstrap_value.clone()
    for t in reversed(range(T)):
        if t + 1 < T:
            next_v = torch.where(decision[t + 1] & ~done[t], value[t + 1], next_v)
        adv[t] = torch.where(decision[t], R[t] + disc[t] * next_v - value[t], torch.zeros_like(R[t]))
    return adv


def check_option_advantage(option_advantage) -> CheckResult:
    """Random rollouts at γ = 0.99, 0.9 and 1, and a real rollout, against ``option_advantages`` at
    λ = 0 (the one-step semi-MDP TD error); two common slips are recognised by name."""
    from ultra_lite.algos.a2c import gae, option_advantages, option_rewards

    g = Grader("check_option_advantage", option_advantage,
               forbid=(option_advantages, option_rewards, gae, solution.option_advantage))
    with g:
        cases = []
        for T, B, seed, gamma in ((12, 3, 0, 0.99), (20, 4, 1, 0.9), (16, 2, 2, 1.0), (9, 5, 3, 0.5)):
            gen = torch.Generator().manual_seed(seed)
            reward = torch.where(torch.rand(T, B, generator=gen) < 0.15, 5.0, -0.01)
            done = torch.rand(T, B, generator=gen) < 0.12
            first = torch.ones(T, B, dtype=torch.bool)
            first[1:] = done[:-1]
            value = torch.randn(T, B, generator=gen)
            boot = torch.randn(B, generator=gen)
            cases.append((f"random rollout {(T, B)}, γ={gamma}", reward, value, done, solution.decision_mask(first, 3),
                          boot, gamma))
        rollout, _ = _real_rollout()
        cases.append(("a real rollout, γ=0.99", rollout.reward, rollout.value.detach(), rollout.done, rollout.decision,
                      rollout.bootstrap_value.detach(), 0.99))
        for name, reward, value, done, decision, boot, gamma in cases:
            case = f"option_advantage({name})"
            got = g.call(reward, value, done, decision, boot, gamma)
            want = option_advantages(reward, value, done, decision, boot, gamma, 0.0)
            got_a = got.detach() if isinstance(got, torch.Tensor) else torch.as_tensor(got)
            if got_a.shape == want.shape and not torch.allclose(got_a.float(), want, atol=1e-5):
                if (got_a[~decision] != 0).any():
                    g.fail(f"{case} — non-zero at {int((got_a[~decision] != 0).sum())} steps where the master does "
                           "not decide; the option-level advantage lives at decision steps only")
                if gamma < 1 and torch.allclose(got_a.float(), option_advantages(reward, value, done, decision, boot,
                                                                                  1.0, 0.0), atol=1e-5):
                    g.fail(f"{case} — this is the answer for γ = 1: discount within the option, "
                           "R_k = Σ_i γ^i r_(t_k+i)")
                if gamma < 1 and torch.allclose(got_a.float(), _undiscounted_bootstrap(reward, value, done, decision,
                                                                                       boot, gamma), atol=1e-5):
                    g.fail(f"{case} — the option's value is bootstrapped with γ; an option that ran L_k steps "
                           "bootstraps with γ^(L_k) V(s_(t_k+L_k)) (a semi-MDP step)")
            g.close(got_a, want, case, atol=1e-5)
    return g.result()


def check_decisions_in_episode(decisions_in_episode) -> CheckResult:
    """4.5 (derive): the formula at fixed inputs against the reference's."""
    g = Grader("check_decisions_in_episode", decisions_in_episode, forbid=(solution.decisions_in_episode,))
    with g:
        for args in [(1, 4), (4, 4), (5, 4), (12, 4), (13, 1), (100, 7)]:
            case = f"decisions_in_episode{args}"
            got = g.call(*args)
            g.equal(got if not isinstance(got, bool) else got, solution.decisions_in_episode(*args), case)
    return g.result()
