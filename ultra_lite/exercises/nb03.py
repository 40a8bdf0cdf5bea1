"""Checks for notebook 03 (the task generator and Eq. 3)."""

from __future__ import annotations

import itertools

import numpy as np
import torch

from ultra_lite.exercises.grading import CheckResult, Grader
from ultra_lite.exercises.solutions import nb03 as solution


def check_eq3_reward(eq3_reward) -> CheckResult:
    """A grid of (r, n, kl, k, λ, η), against ``algos.generator.generator_reward``."""
    from ultra_lite.algos.generator import generator_reward

    g = Grader("check_eq3_reward", eq3_reward, forbid=(generator_reward, solution.eq3_reward))
    with g:
        for r, n, kl, (k, lam, eta) in itertools.product((0.0, 0.25, 1.0), (0, 7), (0.0, 1.3),
                                                         ((1.0, 0.02, 0.05), (2.5, 0.1, 1.0))):
            got = g.call(r, n, kl, k, lam, eta)
            g.close(got, generator_reward(r, n, kl, k, lam, eta).total,
                    f"eq3_reward(success_rate={r}, num_steps={n}, kl={kl}, k={k}, lam={lam}, eta={eta})")
    return g.result()


def check_diversity_term(diversity_term) -> CheckResult:
    """Random logits, identical policies, an empty Π, and an asymmetric pair (KL's direction)."""
    from ultra_lite.agents.core import categorical_kl
    from ultra_lite.algos.generator import diversity_kl

    gen = torch.Generator().manual_seed(0)
    cur = torch.randn(7, 6, generator=gen)
    olds = [torch.randn(7, 6, generator=gen) for _ in range(3)]
    peaked = torch.tensor([[6.0, 0, 0, 0, 0, 0]] * 4)
    flat = torch.zeros(4, 6)
    cases = [
        ("random logits, |Π| = 3", cur, olds),
        ("Π holds the current policy itself", cur, [cur.clone()]),
        ("empty Π", cur, []),
        ("current peaked, old uniform (the two directions differ)", peaked, [flat]),
        ("current uniform, old peaked", flat, [peaked]),
    ]
    g = Grader("check_diversity_term", diversity_term, forbid=(categorical_kl, diversity_kl, solution.diversity_term))
    with g:
        for name, c, ps in cases:
            want = sum(float(categorical_kl(p, c).sum()) for p in ps)
            assert abs(want - solution.diversity_term(c, ps)) < 1e-5
            got = g.call(c, ps)
            g.close(float(got) if isinstance(got, torch.Tensor) else got, want, f"diversity_term({name})", rtol=1e-4)
    return g.result()


def check_preferred_distance(preferred_distance) -> CheckResult:
    """Soft-edged learners of several reaches, a perfect learner, a hopeless one, a tie."""
    d = np.arange(31)
    curves = {f"reach {c}": 1 / (1 + np.exp((d - c) / 1.5)) for c in (3, 8, 15)}
    curves["solves everything"] = np.ones(31)
    curves["solves nothing"] = np.zeros(31)
    curves["a tie between d=2 and d=4"] = np.array([1.0, 1.0, 0.5, 0.5, 0.0] + [0.0] * 5)
    g = Grader("check_preferred_distance", preferred_distance, forbid=(solution.preferred_distance,))
    with g:
        for name, r in curves.items():
            for k, lam in ((1.0, 0.02), (1.0, 0.25), (3.0, 0.05)):
                if name.startswith("a tie") and (k, lam) != (1.0, 0.25):
                    continue
                got = g.call(r, k, lam)
                g.equal(got, solution.preferred_distance(r, k, lam),
                        f"preferred_distance(r: {name}, k={k}, lam={lam})")
    return g.result()
