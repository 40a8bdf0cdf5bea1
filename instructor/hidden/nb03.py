"""Hidden tests of notebook 3 (the task generator): Eq. 3 and its diversity term at random inputs."""

from __future__ import annotations

import numpy as np
import torch

from instructor.hidden import Policy, hidden, solution
from instructor.hidden._common import as_float, rng, rooms, tgen
from ultra_lite.exercises.grading import Grader


@hidden("03", "eq3_reward")
def eq3_reward(student, seed):
    r = rng(seed, "eq3_reward")
    g = Grader("hidden eq3_reward", student)
    with g:
        for c in range(8):
            sr, n, kl = float(r.uniform(0, 1)), int(r.integers(1, 40)), float(r.uniform(0, 30))
            k, lam, eta = float(r.uniform(0.5, 20)), float(r.uniform(0, 0.2)), float(r.uniform(0, 0.1))
            got = as_float(g, g.call(sr, n, kl, k, lam, eta), f"case {c}")
            g.close(got, k * (1 - sr) - lam * n + eta * kl, f"random case {c}")
    return g.result()


@hidden("03", "diversity_term")
def diversity_term(student, seed):
    """Σ_previous Σ_t KL(π'_t ‖ π_t) on random logits of random lengths and history sizes."""
    r = rng(seed, "diversity_term")
    g = Grader("hidden diversity_term", student)
    with g:
        for c in range(5):
            gen = tgen(r)
            T, m = int(r.integers(1, 12)), int(r.integers(0, 5))
            cur = torch.randn(T, 6, generator=gen, dtype=torch.float64) * float(r.uniform(0.5, 3))
            prev = [torch.randn(T, 6, generator=gen, dtype=torch.float64) for _ in range(m)]
            lp = torch.log_softmax(cur, -1)
            want = sum(float((torch.log_softmax(o, -1).exp() * (torch.log_softmax(o, -1) - lp)).sum()) for o in prev)
            got = as_float(g, g.call(cur.clone(), [o.clone() for o in prev]), f"case {c}")
            g.close(got, want, f"random case {c} (T={T}, {m} previous)", rtol=1e-5, atol=1e-7)
    return g.result()


@hidden("03", "preferred_distance")
def preferred_distance(student, seed):
    r = rng(seed, "preferred_distance")
    g = Grader("hidden preferred_distance", student)
    with g:
        for c in range(8):
            D = int(r.integers(2, 30))
            rates = np.sort(r.uniform(0, 1, D + 1))[::-1].copy()
            k, lam = float(r.uniform(0.5, 10)), float(r.uniform(0, 0.5))
            want = int(np.argmax(k * (1.0 - rates) - lam * np.arange(D + 1)))
            got = g.call(rates.copy(), k, lam)
            g.equal(int(got), want, f"random case {c} (D={D})")
    return g.result()


@hidden("03", "best_distance_linear", policy=Policy())
def best_distance_linear(student, seed):
    """3.7 (derive): random inputs, the reference computed after the answer."""
    r = rng(seed, "best_distance_linear")
    g = Grader("hidden best_distance_linear", student)
    with g:
        for c in range(8):
            args = (int(r.integers(2, 60)), float(r.uniform(0.2, 5)), float(r.uniform(0, 0.3)))
            case = f"random case {c} {args}"
            got = g.call(*args)
            want = solution("03").best_distance_linear(*args)
            g.equal(got, want, case)
    return g.result()


@hidden("03", "generator_loss")
def generator_loss(student, seed):
    """The visible check's value-and-gradient comparisons on drawn walks (lengths, capped or not,
    coefficients), then a real walk from a drawn scene, seed and Eq. 3 constants."""
    from ultra_lite.exercises.nb03 import check_generator_loss

    r = rng(seed, "generator_loss")
    cases = []
    for _ in range(5):
        T = int(r.integers(1, 25))
        m = T if r.random() < 0.5 else max(T - 1, 1)  # a walk whose last state was capped has m = T
        cases.append((m, T, int(r.integers(10_000)), (float(r.uniform(0, 0.2)), float(r.uniform(0, 2)))))
    walk = {"scene": rooms(r, 1)[0], "seed": int(r.integers(10_000)), "k": float(r.uniform(0.5, 5)),
            "lam": float(r.uniform(0, 0.2)), "eta": float(r.uniform(0, 0.2)), "r": float(r.uniform(0, 1))}
    return check_generator_loss(student, cases=tuple(cases), walk=walk, name="hidden generator_loss")


@hidden("03", "learner_reach", policy=Policy(), kind="exhaustive")
def learner_reach(student, seed):
    """A design: any schedule with the experiment's properties is an answer, and the visible check
    tests them at every task the experiment has (0-149), so there is nothing left to draw."""
    from ultra_lite.exercises.nb03 import check_learner_reach

    return check_learner_reach(student)
