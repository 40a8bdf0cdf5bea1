"""Hidden tests of notebook 6."""

from __future__ import annotations

import numpy as np

from instructor.hidden import Policy, hidden, solution
from instructor.hidden._common import rng
from ultra_lite.exercises.grading import Grader


@hidden("06", "indifferent_success", policy=Policy())
def indifferent_success(student, seed):
    """6.5 (derive): random inputs, the reference computed after the answer."""
    r = rng(seed, "indifferent_success")
    g = Grader("hidden indifferent_success", student)
    with g:
        for c in range(8):
            args = (int(r.integers(0, 80)), float(r.uniform(0.2, 5)), float(r.uniform(0, 0.2)))
            case = f"random case {c} {args}"
            got = g.call(*args)
            want = solution("06").indifferent_success(*args)
            g.close(float(got), want, case, rtol=1e-7, atol=1e-9)
    return g.result()


@hidden("06", "generator_returns")
def generator_returns(student, seed):
    r = rng(seed, "generator_returns")
    g = Grader("hidden generator_returns", student)
    with g:
        for c in range(6):
            kl = r.uniform(0, 5, int(r.integers(1, 40)))
            args = (kl, float(r.uniform(0, 1)), float(r.uniform(0.5, 5)), float(r.uniform(0, 0.2)), float(r.uniform(0, 0.2)))
            got = g.call(kl.copy(), *args[1:])
            g.close(np.asarray(got, dtype=float), solution("06").generator_returns(*args), f"random walk {c} ({len(kl)} states)")
    return g.result()


@hidden("06", "curriculum_slope")
def curriculum_slope(student, seed):
    r = rng(seed, "curriculum_slope")
    g = Grader("hidden curriculum_slope", student)
    with g:
        for c in range(6):
            n, t0 = int(r.integers(3, 80)), int(r.integers(0, 500))
            key = str(r.choice(["generator/steps", "generator/distance", "reward"]))
            recs = [{"task": t0 + t, key: float(r.normal(r.uniform(-1, 1) * t, 1))} for t in range(n)]
            recs = [recs[i] for i in r.permutation(n)]
            got = g.call([dict(x) for x in recs], key)
            g.close(float(got), solution("06").curriculum_slope(recs, key), f"random log {c} ({n} tasks)", atol=1e-8)
    return g.result()
