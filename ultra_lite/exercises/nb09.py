"""Checks for notebook 09 (Table 2)."""

from __future__ import annotations

import math

from ultra_lite.exercises.grading import CheckResult, Grader
from ultra_lite.exercises.reference import Reference

solution = Reference("nb09")


def check_removal_costs(removal_costs) -> CheckResult:
    from ultra_lite.experiments.tables import METRICS, paper_rows

    made_up = {"ULTRA": [10.0, 5.0, 8.0, 4.0], "ULTRA - x": [7.0, 5.5, 2.0, 1.0], "A3C": [1.0, 1.0, 1.0, 1.0]}
    g = Grader("check_removal_costs", removal_costs, forbid=(solution.removal_costs,))
    with g:
        for name, table in (("paper_rows('table2')", paper_rows("table2")), ("a made-up table", made_up)):
            for metric in METRICS:
                got = g.call(dict(table), metric)
                want = solution.removal_costs(table, metric)
                case = f"removal_costs({name}, {metric!r})"
                g.true(isinstance(got, dict), case, f"expected a dict ablation -> cost, got {got!r}")
                g.equal(sorted(got), sorted(want), case + ": the ablations")
                for row in want:
                    g.close(got[row], want[row], f"{case}[{row!r}]")
    return g.result()


def check_paired_difference(paired_difference) -> CheckResult:
    cases = [
        ("three paired seeds", {0: 12.0, 1: 10.5, 2: 11.0}, {0: 9.0, 1: 9.5, 2: 8.0}),
        ("a seed missing from b", {0: 12.0, 1: 10.5, 2: 11.0, 3: 30.0}, {0: 9.0, 1: 9.5, 2: 8.0}),
        ("one common seed", {0: 5.0, 4: 1.0}, {4: 0.5, 7: 2.0}),
    ]
    g = Grader("check_paired_difference", paired_difference, forbid=(solution.paired_difference,))
    with g:
        for name, a, b in cases:
            got = g.call(a, b)
            case = f"paired_difference({name})"
            g.true(isinstance(got, (tuple, list)) and len(got) == 2, case, f"expected (mean, half_width), got {got!r}")
            want = solution.paired_difference(a, b)
            g.close(got[0], want[0], case + ": the mean")
            if math.isnan(want[1]):
                g.true(math.isnan(float(got[1])), case, f"one pair has no interval: expected nan, got {got[1]!r}")
            else:
                g.close(got[1], want[1], case + ": the half-width", rtol=1e-4)
    return g.result()


def check_sign_flip_p(sign_flip_p) -> CheckResult:
    """Differences of 1 to 8 seeds, all positive, mixed, zero, against the exact enumeration."""
    cases = [("three positive seeds", [1.2, 0.8, 2.0]), ("one seed", [3.0]), ("mixed signs", [1.0, -0.5, 2.0, -0.1]),
             ("all zero", [0.0, 0.0, 0.0]), ("five seeds", [0.3, 0.9, 1.1, 0.4, 0.7]),
             ("eight seeds, one negative", [2.0, 1.5, 1.8, 2.2, -0.4, 1.9, 2.1, 1.7])]
    g = Grader("check_sign_flip_p", sign_flip_p, forbid=(solution.sign_flip_p,))
    with g:
        for name, diffs in cases:
            case = f"sign_flip_p({name}: {diffs})"
            got = g.call(list(diffs))
            want = solution.sign_flip_p(diffs)
            if isinstance(got, (int, float)) and abs(float(got) - want / 2) < 1e-9 and want < 1:
                g.fail(f"{case} — {float(got):.6g} is the one-sided p-value; count the sign patterns whose mean is at "
                       "least as far from 0 as the observed one, on either side")
            g.close(got, want, case)
    return g.result()


def check_min_seeds_sign_flip(min_seeds_sign_flip) -> CheckResult:
    """9.4 (design an experiment): the formula at fixed inputs against the reference's."""
    g = Grader("check_min_seeds_sign_flip", min_seeds_sign_flip, forbid=(solution.min_seeds_sign_flip,))
    with g:
        for args in [(0.05,), (0.01,), (0.5,), (0.25,), (0.001,), (1.0,)]:
            case = f"min_seeds_sign_flip{args}"
            got = g.call(*args)
            g.equal(got if not isinstance(got, bool) else got, solution.min_seeds_sign_flip(*args), case)
    return g.result()
