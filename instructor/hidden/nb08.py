"""Hidden tests of notebook 8 (Table 1): random seeds' values, by the formulas' definitions."""

from __future__ import annotations

import math

from instructor.hidden import PREAMBLES, Policy, hidden, solution
from instructor.hidden._common import as_float, rng
from ultra_lite.exercises.grading import Grader

# The interval needs Student's t quantile; the kit's table of it (stats.t975) may be used, mean_ci may not.
T975 = Policy(kit=("stats.py:t975",))


@hidden("08", "relative_gain_percent", preamble=PREAMBLES["08"])
def relative_gain_percent(student, seed):
    r = rng(seed, "relative_gain_percent")
    g = Grader("hidden relative_gain_percent", student)
    with g:
        for c in range(8):
            ours, base = float(r.uniform(0.5, 90)), float(r.uniform(0.5, 90))
            g.close(as_float(g, g.call(ours, base), f"case {c}"), 100 * (ours - base) / base, f"random case {c}")
    return g.result()


@hidden("08", "mean_ci95", policy=T975, preamble=PREAMBLES["08"])
def mean_ci95(student, seed):
    from ultra_lite.stats import t975

    r = rng(seed, "mean_ci95")
    g = Grader("hidden mean_ci95", student)
    with g:
        for c in range(6):
            n = int(r.integers(2, 12))
            values = [float(v) for v in r.normal(r.uniform(0, 60), r.uniform(0.1, 8), n)]
            got = g.call(list(values))
            mean = sum(values) / n
            sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
            g.true(isinstance(got, (tuple, list)) and len(got) == 2, f"case {c}", "expected (mean, half_width)")
            g.close([float(got[0]), float(got[1])], [mean, t975(n - 1) * sd / math.sqrt(n)], f"random case {c} (n={n})")
    return g.result()


@hidden("08", "welch_t", preamble=PREAMBLES["08"])
def welch_t(student, seed):
    r = rng(seed, "welch_t")
    g = Grader("hidden welch_t", student)
    with g:
        for c in range(6):
            a = [float(v) for v in r.normal(r.uniform(0, 60), r.uniform(0.5, 8), int(r.integers(2, 9)))]
            b = [float(v) for v in r.normal(r.uniform(0, 60), r.uniform(0.5, 8), int(r.integers(2, 9)))]
            got = g.call(list(a), list(b))
            na, nb = len(a), len(b)
            ma, mb = sum(a) / na, sum(b) / nb
            va = sum((x - ma) ** 2 for x in a) / (na - 1)
            vb = sum((x - mb) ** 2 for x in b) / (nb - 1)
            se2 = va / na + vb / nb
            dof = se2**2 / ((va / na) ** 2 / (na - 1) + (vb / nb) ** 2 / (nb - 1))
            g.true(isinstance(got, (tuple, list)) and len(got) == 2, f"case {c}", "expected (t, dof)")
            g.close([float(got[0]), float(got[1])], [(ma - mb) / math.sqrt(se2), dof], f"random case {c}")
    return g.result()


@hidden("08", "seeds_needed", policy=Policy(kit=("stats.py:t975",)))
def seeds_needed(student, seed):
    """8.5 (design an experiment): random inputs, the reference computed after the answer."""
    r = rng(seed, "seeds_needed")
    g = Grader("hidden seeds_needed", student)
    with g:
        for c in range(8):
            args = (float(r.uniform(0.5, 10)), float(r.uniform(1, 8)))
            case = f"random case {c} {args}"
            got = g.call(*args)
            want = solution("08").seeds_needed(*args)
            g.equal(got, want, case)
    return g.result()


@hidden("08", "ranking", policy=Policy(kit=("experiments/tables.py",)), preamble=PREAMBLES["08"])
def ranking(student, seed):
    from ultra_lite.experiments.tables import METRICS

    r = rng(seed, "ranking")
    g = Grader("hidden ranking", student)
    with g:
        for c in range(6):
            names = [f"method_{i}" for i in r.permutation(int(r.integers(2, 10)))]
            table = {m: [float(v) for v in r.uniform(0, 70, 4)] for m in names}
            metric = str(r.choice(METRICS))
            got = g.call({k: list(v) for k, v in table.items()}, metric)
            g.equal(list(got) if isinstance(got, (list, tuple)) else got, solution("08").ranking(table, metric),
                    f"random table {c}, {metric}")
    return g.result()
