"""Hidden tests of notebook 6."""

from __future__ import annotations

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
