"""Solutions to notebook 08 (Table 1)."""

from __future__ import annotations

import math

from ultra_lite.experiments.tables import METRICS


def relative_gain_percent(ours, base):
    """Returns 100 (ours - base) / base (a float)."""
    return 100.0 * (ours - base) / base


def mean_ci95(values):
    """values: a list of floats. Returns (mean, half_width)."""
    from ultra_lite.stats import t975

    n = len(values)
    mean = sum(values) / n
    if n < 2:
        return mean, float("nan")
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
    return mean, t975(n - 1) * sd / math.sqrt(n)


def ranking(table, metric):
    """table: dict name -> [success_all, spl_all, success_l5, spl_l5]. Returns a list of names."""
    k = METRICS.index(metric)
    return sorted(table, key=lambda name: -table[name][k])


def welch_t(a, b):
    """a, b: lists of floats (at least two each). Returns (t, dof): Welch's t statistic and its
    Welch–Satterthwaite degrees of freedom."""
    na, nb = len(a), len(b)
    ma, mb = sum(a) / na, sum(b) / nb
    va = sum((x - ma) ** 2 for x in a) / (na - 1)
    vb = sum((x - mb) ** 2 for x in b) / (nb - 1)
    se2 = va / na + vb / nb
    t = (ma - mb) / math.sqrt(se2)
    dof = se2 ** 2 / ((va / na) ** 2 / (na - 1) + (vb / nb) ** 2 / (nb - 1))
    return t, dof


def seeds_needed(sd, half_width):
    """Seeds whose results spread with standard deviation sd. Returns the fewest seeds n ≥ 2 whose 95% interval half-width t975(n − 1) · sd / √n is at most half_width (an int)."""
    import math

    from ultra_lite.stats import t975

    n = 2
    while t975(n - 1) * sd / math.sqrt(n) > half_width:
        n += 1
    return n
