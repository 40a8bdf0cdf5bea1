"""Hidden tests of notebook 6."""

from __future__ import annotations

import numpy as np

from instructor.hidden import ENV_CODE, Policy, hidden, solution
from instructor.hidden._common import rng, rooms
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


@hidden("06", "frames_per_task")
def frames_per_task(student, seed):
    """The profiles' configs, four drawn ones (W, J, B and the rollout length) and a real task in a
    drawn scene."""
    from ultra_lite.exercises.nb06 import check_frames_per_task

    r = rng(seed, "frames_per_task")
    odd = tuple((int(r.integers(0, 12)), int(r.integers(1, 30)), int(r.integers(1, 17)), int(r.integers(2, 40)))
                for _ in range(4))
    return check_frames_per_task(student, odd=odd, scene=rooms(r, 1)[0], name="hidden frames_per_task")


@hidden("06", "toy_run_task", policy=Policy(kit=ENV_CODE + ("agents/", "algos/", "configs.py", "exercises/nb06.py"),
                                            refuse=("ultra.py:run_task",)))
def toy_run_task(student, seed):
    """The visible check from a drawn seed, on two or three drawn tasks in a row."""
    from ultra_lite.exercises.nb06 import check_toy_run_task

    r = rng(seed, "toy_run_task")
    tasks = tuple((int(a), int(b)) for a, b in (r.choice(6, size=2, replace=False) for _ in range(int(r.integers(2, 4)))))
    return check_toy_run_task(student, seed=int(r.integers(10_000)), tasks=tasks, name="hidden toy_run_task")
