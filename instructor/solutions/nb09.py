"""Solutions to notebook 09 (Table 2)."""

from __future__ import annotations

from ultra_lite.experiments.tables import METRICS
from ultra_lite.stats import mean_ci


def removal_costs(table, metric):
    """table: dict name -> four metrics; metric: one of METRICS. Returns dict ablation -> cost."""
    k = METRICS.index(metric)
    return {name: table["ULTRA"][k] - row[k] for name, row in table.items() if name.startswith("ULTRA - ")}


def paired_difference(a, b):
    """a, b: dict seed -> float. Returns (mean, half_width) of the paired differences."""
    seeds = sorted(set(a) & set(b))
    return mean_ci([a[s] - b[s] for s in seeds])


def sign_flip_p(differences):
    """differences: paired differences (a list of floats). Returns the exact two-sided p-value."""
    import itertools

    n = len(differences)
    observed = abs(sum(differences)) / n
    hits = 0
    for signs in itertools.product((1, -1), repeat=n):
        if abs(sum(s * d for s, d in zip(signs, differences))) / n >= observed - 1e-12:
            hits += 1
    return hits / 2 ** n


def min_seeds_sign_flip(alpha):
    """Returns the fewest paired seeds n for which the exact two-sided sign-flip test can reach p ≤ alpha (an int)."""
    n = 1
    while 2 / 2**n > alpha:
        n += 1
    return n
