"""Checks for notebook 08 (Table 1)."""

from __future__ import annotations

import math

from ultra_lite.exercises.grading import CheckResult, Grader, describe
from ultra_lite.exercises.reference import Reference

solution = Reference("nb08")


def check_relative_gain_percent(relative_gain_percent) -> CheckResult:
    from ultra_lite.experiments.report import relative_gain

    g = Grader("check_relative_gain_percent", relative_gain_percent,
               forbid=(relative_gain, solution.relative_gain_percent))
    with g:
        for ours, base in ((11.47, 7.48), (27.74, 19.20), (20.57, 9.43), (5.0, 10.0), (3.0, 3.0)):
            g.close(g.call(ours, base), relative_gain(ours, base), f"relative_gain_percent(ours={ours}, base={base})")
    return g.result()


def check_mean_ci95(mean_ci95) -> CheckResult:
    from ultra_lite.stats import mean_ci

    g = Grader("check_mean_ci95", mean_ci95, forbid=(mean_ci, solution.mean_ci95))
    with g:
        for values in ([27.7], [10.0, 12.0], [11.47, 10.2, 12.9], [float(v) for v in range(10)]):
            got = g.call(list(values))
            case = f"mean_ci95({values})"
            g.true(isinstance(got, (tuple, list)) and len(got) == 2, case, f"expected (mean, half_width), got {got!r}")
            want = mean_ci(values)
            g.close(got[0], want[0], case + ": the mean")
            if math.isnan(want[1]):
                g.true(isinstance(got[1], float) and math.isnan(got[1]), case,
                       f"a single value has no interval: expected nan as the half-width, got {got[1]!r}")
            else:
                g.close(got[1], want[1], case + ": the half-width", rtol=1e-4)
    return g.result()


def check_ranking(ranking) -> CheckResult:
    from ultra_lite.experiments.tables import METRICS, paper_rows

    made_up = {"a": [1.0, 9.0, 3.0, 0.0], "b": [2.0, 8.0, 1.0, 5.0], "c": [3.0, 7.0, 2.0, 4.0]}
    g = Grader("check_ranking", ranking, forbid=(solution.ranking,))
    with g:
        for name, table in (("paper_rows('table1')", paper_rows("table1")), ("paper_rows('table2')", paper_rows("table2")),
                            ("a made-up table", made_up)):
            for metric in METRICS:
                got = g.call(dict(table), metric)
                g.equal(list(got) if isinstance(got, (list, tuple)) else got, solution.ranking(table, metric),
                        f"ranking({name}, {metric!r})")
    return g.result()


def check_welch_t(welch_t) -> CheckResult:
    """Made-up seeds of equal and unequal sizes and spreads; the pooled-variance slip is named."""
    g = Grader("check_welch_t", welch_t, forbid=(solution.welch_t,))
    with g:
        for name, a, b in (("three seeds each", [11.47, 10.2, 12.9], [7.48, 8.1, 6.9]),
                           ("unequal spreads", [20.0, 20.5, 19.5, 21.0], [15.0, 25.0, 10.0]),
                           ("b above a", [1.0, 2.0], [3.0, 5.0, 4.0, 6.0]),
                           ("ten and three", [float(v) for v in range(10)], [2.0, 9.0, 4.0])):
            case = f"welch_t({name})"
            got = g.call(list(a), list(b))
            g.true(isinstance(got, (tuple, list)) and len(got) == 2, case, f"expected (t, dof), got {describe(got)}")
            t, dof = solution.welch_t(a, b)
            na, nb = len(a), len(b)
            ma, mb = sum(a) / na, sum(b) / nb
            pooled = (sum((x - ma) ** 2 for x in a) + sum((x - mb) ** 2 for x in b)) / (na + nb - 2)
            t_pooled = (ma - mb) / math.sqrt(pooled * (1 / na + 1 / nb))
            if na != nb and abs(float(got[0]) - t_pooled) < 1e-6 and abs(t_pooled - t) > 1e-6:
                g.fail(f"{case} — {float(got[0]):.6g} is Student's t with a pooled variance; Welch's divides each "
                       "sample's variance by its own size: (m_a − m_b) / sqrt(s_a²/n_a + s_b²/n_b)")
            g.close(got[0], t, case + ": t", rtol=1e-6)
            g.close(got[1], dof, case + ": the degrees of freedom (Welch–Satterthwaite)", rtol=1e-6)
    return g.result()


def check_seeds_needed(seeds_needed) -> CheckResult:
    """8.5 (design an experiment): the formula at fixed inputs against the reference's."""
    g = Grader("check_seeds_needed", seeds_needed, forbid=(solution.seeds_needed,))
    with g:
        for args in [(1.33, 1.0), (7.86, 5.0), (2.0, 4.0), (10.0, 3.0), (1.0, 0.5)]:
            case = f"seeds_needed{args}"
            got = g.call(*args)
            g.equal(got if not isinstance(got, bool) else got, solution.seeds_needed(*args), case)
    return g.result()
