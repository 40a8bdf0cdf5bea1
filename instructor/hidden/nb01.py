"""Hidden tests of notebook 1."""

from __future__ import annotations

from instructor.hidden import Policy, hidden, solution
from instructor.hidden._common import rng
from ultra_lite.exercises.grading import Grader


@hidden("01", "turns_to_face", policy=Policy())
def turns_to_face(student, seed):
    """1.4 (derive): random inputs, the reference computed after the answer."""
    r = rng(seed, "turns_to_face")
    g = Grader("hidden turns_to_face", student)
    with g:
        for c in range(8):
            args = (int(r.integers(8)), int(r.integers(8)))
            case = f"random case {c} {args}"
            got = g.call(*args)
            want = solution("01").turns_to_face(*args)
            g.equal(got, want, case)
    return g.result()
