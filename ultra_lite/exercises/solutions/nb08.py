"""Solutions to notebook 08 (Table 1)."""

from __future__ import annotations

import math

from ultra_lite.experiments.tables import METRICS


def relative_gain_percent(ours, base):
    """Returns 100 (ours - base) / base (a float)."""
    return 100.0 * (ours - base) / base


def mean_ci95(values):
    """values: a list of floats. Returns (mean, half_width)."""
    from ultra_lite.experiments.stats import t975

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
