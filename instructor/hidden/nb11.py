"""Hidden tests of notebook 11 (the viewer)."""

from __future__ import annotations

import math

from instructor.hidden import Policy, hidden, solution
from instructor.hidden._common import as_float, rng, rooms
from ultra_lite.exercises.grading import Grader


@hidden("11", "path_length_m")
def path_length_m(student, seed):
    r = rng(seed, "path_length_m")
    g = Grader("hidden path_length_m", student)
    with g:
        for c in range(6):
            x, y, poses = float(r.uniform(0, 5)), float(r.uniform(0, 5)), []
            for _ in range(int(r.integers(1, 30))):
                if r.random() < 0.6:
                    x, y = x + 0.25 * int(r.integers(-1, 2)), y + 0.25 * int(r.integers(-1, 2))
                poses.append((x, y, 45 * int(r.integers(8)), (-30, 0, 30)[int(r.integers(3))]))
            want = sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(poses, poses[1:]))
            got = as_float(g, g.call({"poses": list(poses)}), f"case {c}")
            g.close(got, want, f"random walk {c} ({len(poses)} poses)")
    return g.result()


@hidden("11", "metres_ahead", policy=Policy())
def metres_ahead(student, seed):
    """11.3 (predict, then run): random inputs, the reference computed after the answer."""
    r = rng(seed, "metres_ahead")
    g = Grader("hidden metres_ahead", student)
    with g:
        for c in range(8):
            args = (int(r.integers(0, 40)), 45 * int(r.integers(8)))
            case = f"random case {c} {args}"
            got = g.call(*args)
            want = solution("11").metres_ahead(*args)
            g.close(float(got), want, case, rtol=1e-7, atol=1e-9)
    return g.result()


@hidden("11", "record_from_actions", policy=Policy(kit=("world/",)))
def record_from_actions(student, seed):
    """Walks of drawn lengths from drawn starts in three drawn scenes."""
    from ultra_lite.exercises.nb11 import _walks, check_record_from_actions

    r = rng(seed, "record_from_actions")
    lengths = tuple(int(n) for n in r.integers(0, 40, size=3))
    walks = _walks(seed=int(r.integers(10_000)), scenes=tuple(rooms(r, 3)), lengths=lengths)
    return check_record_from_actions(student, walks=walks, name="hidden record_from_actions")
