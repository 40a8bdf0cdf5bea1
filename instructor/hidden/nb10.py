"""Hidden tests of notebook 10 (the sub-policies): random distributions of random sizes."""

from __future__ import annotations

import numpy as np

from instructor.hidden import ENV_CODE, Policy, hidden, solution
from instructor.hidden._common import as_float, rng, rooms
from ultra_lite.exercises.grading import Grader


def _jsd_bits(p, q):
    m = 0.5 * (p + q)

    def kl(a, b):
        nz = a > 0
        return float(np.sum(a[nz] * np.log2(a[nz] / b[nz])))

    return 0.5 * kl(p, m) + 0.5 * kl(q, m)


def _dist(r, n):
    p = r.dirichlet(np.full(n, float(r.uniform(0.2, 3))))
    if r.random() < 0.4:  # zeros, where a careless log fails
        p[r.integers(n)] = 0.0
        p = p / p.sum()
    return p


@hidden("10", "jensen_shannon")
def jensen_shannon(student, seed):
    r = rng(seed, "jensen_shannon")
    g = Grader("hidden jensen_shannon", student)
    with g:
        for c in range(8):
            n = int(r.integers(2, 9))
            p, q = _dist(r, n), _dist(r, n)
            got = as_float(g, g.call(p.copy(), q.copy()), f"case {c}")
            g.close(got, _jsd_bits(p, q), f"random case {c} ({n} actions)", rtol=1e-6, atol=1e-9)
    return g.result()


@hidden("10", "consistency")
def consistency(student, seed):
    r = rng(seed, "consistency")
    g = Grader("hidden consistency", student)
    with g:
        for c in range(5):
            n, m = int(r.integers(2, 7)), int(r.integers(2, 6))
            dists = {f"scene_{i}": _dist(r, n) for i in range(m)}
            names = list(dists)
            pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1:]]
            want = 1.0 - float(np.mean([_jsd_bits(dists[a], dists[b]) for a, b in pairs]))
            got = as_float(g, g.call({k: v.copy() for k, v in dists.items()}), f"case {c}")
            g.close(got, want, f"random case {c} ({m} scenes)", rtol=1e-6, atol=1e-9)
    return g.result()


@hidden("10", "action_distribution")
def action_distribution(student, seed):
    r = rng(seed, "action_distribution")
    g = Grader("hidden action_distribution", student)
    with g:
        for c in range(6):
            n = int(r.integers(2, 9))
            actions = [int(a) for a in r.integers(0, n - int(r.integers(0, 2)), int(r.integers(1, 40)))]
            counts = np.bincount(actions, minlength=n)[:n].astype(float)
            got = g.call(list(actions), n)
            g.close(np.asarray(got, dtype=float), counts / counts.sum(), f"random case {c} ({n} actions)")
    return g.result()


@hidden("10", "jsd_point_vs_uniform", policy=Policy())
def jsd_point_vs_uniform(student, seed):
    """10.5 (derive): random inputs, the reference computed after the answer."""
    r = rng(seed, "jsd_point_vs_uniform")
    g = Grader("hidden jsd_point_vs_uniform", student)
    with g:
        for c in range(8):
            args = (int(r.integers(1, 60)),)
            case = f"random case {c} {args}"
            got = g.call(*args)
            want = solution("10").jsd_point_vs_uniform(*args)
            g.close(float(got), want, case, rtol=1e-7, atol=1e-9)
    return g.result()


@hidden("10", "run_subpolicy", policy=Policy(kit=ENV_CODE + ("agents/", "viz/rollouts.py:central_start"),
                                             refuse=("rollouts.py:subpolicy_records",)))
def run_subpolicy(student, seed):
    """Every sub-policy of a θ drawn from a drawn seed, with a drawn K, in two drawn scenes, for a
    drawn number of steps, against ``subpolicy_records``."""
    from ultra_lite.exercises.nb10 import check_run_subpolicy

    r = rng(seed, "run_subpolicy")
    return check_run_subpolicy(student, seed=int(r.integers(10_000)), num_options=int(r.integers(2, 7)),
                               scenes=tuple(rooms(r, 2)), steps=int(r.integers(3, 16)), name="hidden run_subpolicy")
