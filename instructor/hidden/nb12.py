"""Hidden tests of notebook 12: the Done-collapse arithmetic at random points."""

from __future__ import annotations

import math

from instructor.hidden import hidden
from instructor.hidden._common import as_float, rng
from ultra_lite.envs.tasks import REWARD_STEP, REWARD_SUCCESS
from ultra_lite.exercises.grading import Grader


@hidden("12", "done_bias")
def done_bias(student, seed):
    """coef · ln((1 − p)/p), the entropy's gradient on a Bernoulli head, from its definition."""
    r = rng(seed, "done_bias")
    g = Grader("hidden done_bias", student)
    with g:
        for c in range(8):
            p, coef = float(r.uniform(0.001, 0.999)), float(r.uniform(0.001, 0.1))
            got = as_float(g, g.call(p, coef), f"case {c}")
            g.close(got, coef * math.log((1 - p) / p), f"random case {c}", rtol=1e-6, atol=1e-9)
    return g.result()


@hidden("12", "break_even", preamble="import math\nfrom ultra_lite.envs.tasks import REWARD_STEP, REWARD_SUCCESS\n")
def break_even(student, seed):
    """q with  Σ_{i<k} γ^i c + γ^k (q S + (1 − q) c) = p S + (1 − p) c + bonus, at random k, γ, p, bonus."""
    r = rng(seed, "break_even")
    g = Grader("hidden break_even", student)
    S, cost = REWARD_SUCCESS, REWARD_STEP
    with g:
        for c in range(8):
            k, gamma = int(r.integers(0, 30)), float(r.uniform(0.9, 1.0))
            p, bonus = float(r.uniform(0, 0.5)), float(r.uniform(0, 0.2))
            moves = sum(gamma**i for i in range(k)) * cost
            want = (p * S + (1 - p) * cost + bonus - moves - gamma**k * cost) / (gamma**k * (S - cost))
            got = as_float(g, g.call(k, bonus, gamma, p), f"case {c}")
            g.close(got, want, f"random case {c} (k={k})", rtol=1e-6, atol=1e-9)
    return g.result()


@hidden("12", "disagreeing")
def disagreeing(student, seed):
    r = rng(seed, "disagreeing")
    g = Grader("hidden disagreeing", student)
    with g:
        for c in range(5):
            P = int(r.integers(5, 200))
            geo = r.random(P) < float(r.uniform(0.1, 0.9))
            counts = r.integers(0, 12, P)
            m = int(r.integers(1, 8))
            image = counts >= m
            got = g.call(geo.copy(), counts.copy(), m)
            g.true(isinstance(got, (tuple, list)) and len(got) == 2, f"case {c}", "expected two counts")
            g.equal((int(got[0]), int(got[1])), (int((geo & ~image).sum()), int((image & ~geo).sum())),
                    f"random case {c} ({P} poses)")
    return g.result()
