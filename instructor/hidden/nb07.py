"""Hidden tests of notebook 7."""

from __future__ import annotations

import numpy as np

from instructor.hidden import ENV_CODE, Policy, hidden, solution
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


@hidden("07", "nearest_targets")
def nearest_targets(student, seed):
    r = rng(seed, "nearest_targets")
    g = Grader("hidden nearest_targets", student)
    with g:
        for c in range(6):
            n, d = int(r.integers(3, 30)), int(r.integers(2, 20))
            vecs = r.normal(size=(n, d)) * r.uniform(0.1, 10, size=(n, 1))  # norms differ: cosine, not dot
            classes = [f"class_{i}" for i in r.permutation(n)]
            query, k = str(r.choice(classes)), int(r.integers(1, n))
            got = g.call(vecs.copy(), list(classes), query, k)
            g.equal(list(got), solution("07").nearest_targets(vecs, classes, query, k), f"random vectors {c}")
    return g.result()


@hidden("07", "select_best")
def select_best(student, seed):
    r = rng(seed, "select_best")
    g = Grader("hidden select_best", student)
    with g:
        for c in range(6):
            n = int(r.integers(1, 12))
            hist = [{"updates": 50 * (i + 1), "val/spl_all": float(r.integers(0, 6)), "val/success_all": float(r.uniform(0, 9))}
                    for i in range(n)]  # integer SPLs: ties, which the earliest wins
            metric = str(r.choice(["spl_all", "success_all"]))
            got = g.call([dict(h) for h in hist], metric)
            want = solution("07").select_best(hist, metric)
            g.equal(dict(got) if isinstance(got, dict) else got, want, f"random history {c} ({n} checkpoints), {metric}")
    return g.result()


@hidden("07", "master_scalars")
def master_scalars(student, seed):
    """7.2 (derive): random goal sizes, K and LSTM widths, against policies built with them after
    the answer returns; no kit function."""
    from ultra_lite.exercises.nb07 import phi_scalars

    r = rng(seed, "master_scalars")
    g = Grader("hidden master_scalars", student)
    with g:
        for c in range(6):
            args = (int(r.integers(1, 600)), int(r.integers(2, 13)), int(r.integers(8, 200)))
            got = g.call(*args)
            got = int(got) if isinstance(got, (int, np.integer)) else got
            g.equal(got, phi_scalars(*args), f"random sizes {c}: goal_dim={args[0]}, K={args[1]}, hidden={args[2]}")
    return g.result()


@hidden("07", "toy_transfer", policy=Policy(kit=ENV_CODE + ("agents/", "algos/", "configs.py", "exercises/nb06.py"),
                                            refuse=("transfer.py:train_master", "transfer.py:meta_test")))
def toy_transfer(student, seed):
    """The visible check at two drawn (seed, task, updates)."""
    from ultra_lite.exercises.nb07 import check_toy_transfer

    r = rng(seed, "toy_transfer")
    cases = tuple((int(r.integers(10_000)), tuple(int(c) for c in r.choice(6, size=2, replace=False)),
                   int(r.integers(2, 8))) for _ in range(2))
    return check_toy_transfer(student, cases=cases, name="hidden toy_transfer")
