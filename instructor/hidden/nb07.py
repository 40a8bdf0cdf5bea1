"""Hidden tests of notebook 7."""

from __future__ import annotations

from instructor.hidden import Policy, hidden, solution
from instructor.hidden._common import rng
from ultra_lite.exercises.grading import Grader


@hidden("07", "expected_best_of_two", policy=Policy())
def expected_best_of_two(student, seed):
    """7.5 (derive, then run): random inputs, the reference computed after the answer."""
    r = rng(seed, "expected_best_of_two")
    g = Grader("hidden expected_best_of_two", student)
    with g:
        for c in range(8):
            args = (float(r.uniform(-50, 50)), float(r.uniform(0, 10)))
            case = f"random case {c} {args}"
            got = g.call(*args)
            want = solution("07").expected_best_of_two(*args)
            g.close(float(got), want, case, rtol=1e-7, atol=1e-9)
    return g.result()
