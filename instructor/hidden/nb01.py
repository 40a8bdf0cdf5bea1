"""Hidden tests of notebook 1."""

from __future__ import annotations

from instructor.hidden import ENV_CODE, PREAMBLES, Policy, hidden, solution
from instructor.hidden._common import rng, rooms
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


@hidden("01", "apply_action", policy=Policy(kit=("world/lattice.py",)))
def apply_action(student, seed):
    """Every action from random poses (headings and horizons at their limits included)."""
    from ultra_lite.world.lattice import Action, LatticePose

    r = rng(seed, "apply_action")
    g = Grader("hidden apply_action", student)
    with g:
        for c in range(12):
            pose = LatticePose(int(r.integers(-20, 20)), int(r.integers(-20, 20)), int(r.integers(8)), int(r.integers(3)))
            for a in Action:
                got = g.call(pose, a)
                want = solution("01").apply_action(pose, a)
                g.equal(tuple(int(x) for x in got), tuple(want), f"random pose {c} {tuple(pose)}, {a.name}")
    return g.result()


@hidden("01", "pose_from_index")
def pose_from_index(student, seed):
    """Random cell tables and indices."""
    r = rng(seed, "pose_from_index")
    g = Grader("hidden pose_from_index", student)
    with g:
        for c in range(8):
            positions = r.integers(0, 60, size=(int(r.integers(1, 40)), 2))
            idx = int(r.integers(24 * len(positions)))
            got = g.call(positions.copy(), idx)
            want = solution("01").pose_from_index(positions, idx)
            g.close(tuple(float(x) for x in got), tuple(float(x) for x in want), f"random table {c}, index {idx}")
    return g.result()


@hidden("01", "run_random_episodes", policy=Policy(kit=ENV_CODE), preamble=PREAMBLES["01"])
def run_random_episodes(student, seed):
    """The visible check at drawn scenes, episode count and env seed (the reference run after the
    answer, on an env of its own)."""
    from ultra_lite.exercises.nb01 import check_run_random_episodes

    r = rng(seed, "run_random_episodes")
    return check_run_random_episodes(student, scenes=tuple(rooms(r, int(r.integers(1, 4)))),
                                     num_episodes=int(r.integers(2, 7)), seed=int(r.integers(10_000)),
                                     name="hidden run_random_episodes")
