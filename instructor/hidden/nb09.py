"""Hidden tests of notebook 9 (Table 2): random paired seeds and differences."""

from __future__ import annotations

import itertools

from instructor.hidden import PREAMBLES, Policy, hidden, solution
from instructor.hidden._common import as_float, rng
from ultra_lite.exercises.grading import Grader


@hidden("09", "sign_flip_p", preamble=PREAMBLES["09"])
def sign_flip_p(student, seed):
    """The exact two-sided p by enumeration, on differences of random length and signs (ties too)."""
    r = rng(seed, "sign_flip_p")
    g = Grader("hidden sign_flip_p", student)
    with g:
        for c in range(7):
            n = int(r.integers(1, 10))
            diffs = [round(float(v), int(r.integers(0, 3))) for v in r.normal(r.uniform(-1, 2), 1.0, n)]
            got = as_float(g, g.call(list(diffs)), f"case {c}")
            obs = abs(sum(diffs)) / n
            hits = sum(abs(sum(s * d for s, d in zip(signs, diffs))) / n >= obs - 1e-12
                       for signs in itertools.product((1, -1), repeat=n))
            g.close(got, hits / 2**n, f"random case {c} ({n} seeds)")
    return g.result()


@hidden("09", "paired_difference", policy=Policy(kit=("stats.py",)), preamble=PREAMBLES["09"])
def paired_difference(student, seed):
    """Seeds present on one side only must be left out; the interval of the differences."""
    r = rng(seed, "paired_difference")
    sol = solution("09")
    g = Grader("hidden paired_difference", student)
    with g:
        for c in range(5):
            seeds = [int(s) for s in r.choice(20, size=int(r.integers(3, 8)), replace=False)]
            a = {s: float(r.uniform(10, 70)) for s in seeds}
            b = {s: a[s] - float(r.normal(2, 3)) for s in seeds[1:]}
            b[100 + c] = float(r.uniform(10, 70))
            got = g.call(dict(a), dict(b))
            g.true(isinstance(got, (tuple, list)) and len(got) == 2, f"case {c}", "expected (mean, half_width)")
            g.close([float(x) for x in got], list(sol.paired_difference(a, b)), f"random case {c}")
    return g.result()


@hidden("09", "removal_costs", policy=Policy(kit=("experiments/tables.py",)), preamble=PREAMBLES["09"])
def removal_costs(student, seed):
    from ultra_lite.experiments.tables import METRICS

    r = rng(seed, "removal_costs")
    sol = solution("09")
    g = Grader("hidden removal_costs", student)
    with g:
        for c in range(4):
            names = ["ULTRA", "A3C", "Random"] + [f"ULTRA - {x}" for x in r.choice(
                ["Meta", "Hier", "Curriculum", "Generator", "Reptile"], size=int(r.integers(1, 5)), replace=False)]
            table = {n: [float(v) for v in r.uniform(1, 70, 4)] for n in names}
            metric = str(r.choice(METRICS))
            got = g.call({k: list(v) for k, v in table.items()}, metric)
            want = sol.removal_costs(table, metric)
            g.true(isinstance(got, dict) and set(got) == set(want), f"case {c}", f"expected the keys {sorted(want)}")
            for k in want:
                g.close(float(got[k]), want[k], f"random table {c}, {metric}: {k}")
    return g.result()


@hidden("09", "min_seeds_sign_flip", policy=Policy())
def min_seeds_sign_flip(student, seed):
    """9.4 (design an experiment): random inputs, the reference computed after the answer."""
    r = rng(seed, "min_seeds_sign_flip")
    g = Grader("hidden min_seeds_sign_flip", student)
    with g:
        for c in range(8):
            args = (float(r.uniform(0.001, 0.6)),)
            case = f"random case {c} {args}"
            got = g.call(*args)
            want = solution("09").min_seeds_sign_flip(*args)
            g.equal(got, want, case)
    return g.result()
