"""Hidden tests of notebook 4 (options): random rollouts of random shapes, option lengths and γ."""

from __future__ import annotations

import torch

from instructor.hidden import Policy, hidden, solution
from instructor.hidden._common import rng, tgen
from ultra_lite.exercises.grading import Grader


def _rollout(r):
    T, B = int(r.integers(3, 30)), int(r.integers(1, 6))
    gen = tgen(r)
    done = torch.rand(T, B, generator=gen) < float(r.uniform(0.02, 0.3))
    first = torch.ones(T, B, dtype=torch.bool)
    first[1:] = done[:-1]
    reward = torch.where(torch.rand(T, B, generator=gen) < 0.1, 5.0, -0.01) + 0.1 * torch.randn(T, B, generator=gen)
    value = torch.randn(T, B, generator=gen)
    boot = torch.randn(B, generator=gen)
    return T, B, first, done, reward, value, boot


@hidden("04", "decision_mask")
def decision_mask(student, seed):
    r = rng(seed, "decision_mask")
    sol = solution("04")
    g = Grader("hidden decision_mask", student)
    with g:
        for c in range(6):
            T, B, first, *_ = _rollout(r)
            n = int(r.integers(1, 7))
            got = g.call(first, n)
            g.equal(torch.as_tensor(got).bool(), sol.decision_mask(first, n), f"random rollout {c} ({T}x{B}, N={n})")
    return g.result()


@hidden("04", "route")
def route(student, seed):
    r = rng(seed, "route")
    g = Grader("hidden route", student)
    with g:
        for c in range(6):
            T, B, K = int(r.integers(1, 20)), int(r.integers(1, 5)), int(r.integers(1, 9))
            gen = tgen(r)
            option = torch.randint(0, K, (T, B), generator=gen)
            acted = torch.rand(T, B, generator=gen) < 0.7
            want = (option.unsqueeze(-1) == torch.arange(K)) & acted.unsqueeze(-1)
            got = g.call(option, acted, K)
            g.equal(torch.as_tensor(got).bool(), want, f"random case {c} ({T}x{B}, K={K})")
    return g.result()


@hidden("04", "option_return")
def option_return(student, seed):
    r = rng(seed, "option_return")
    sol = solution("04")
    g = Grader("hidden option_return", student)
    with g:
        for c in range(5):
            T, B, first, done, reward, *_ = _rollout(r)
            decision = sol.decision_mask(first, int(r.integers(1, 6)))
            got = g.call(reward, decision, done)
            g.close(torch.as_tensor(got), sol.option_return(reward, decision, done), f"random rollout {c} ({T}x{B})")
    return g.result()


@hidden("04", "option_advantage")
def option_advantage(student, seed):
    """A_k = R_k + γ^{L_k} V − V(s_{t_k}) with random γ < 1, option lengths and episode ends."""
    r = rng(seed, "option_advantage")
    sol = solution("04")
    g = Grader("hidden option_advantage", student)
    with g:
        for c in range(5):
            T, B, first, done, reward, value, boot = _rollout(r)
            decision = sol.decision_mask(first, int(r.integers(1, 6)))
            gamma = float(r.uniform(0.8, 0.999))
            got = g.call(reward, value, done, decision, boot, gamma)
            want = sol.option_advantage(reward, value, done, decision, boot, gamma)
            g.close(torch.as_tensor(got).detach(), want, f"random rollout {c} ({T}x{B}, γ={gamma:.3f})", rtol=1e-4, atol=1e-5)
    return g.result()


@hidden("04", "decisions_in_episode", policy=Policy())
def decisions_in_episode(student, seed):
    """4.5 (derive): random inputs, the reference computed after the answer."""
    r = rng(seed, "decisions_in_episode")
    g = Grader("hidden decisions_in_episode", student)
    with g:
        for c in range(8):
            args = (int(r.integers(1, 300)), int(r.integers(1, 12)))
            case = f"random case {c} {args}"
            got = g.call(*args)
            want = solution("04").decisions_in_episode(*args)
            g.equal(got, want, case)
    return g.result()
