"""Means and 95% confidence intervals across seeds (Student's t; no SciPy needed).

The package's one statistics module: the tables and the report (``experiments``) and the figures
(``viz``) all use it, so an interval means the same everywhere; with a single seed there is no
interval (the half width is NaN), never a zero-width one. It imports nothing of ``ultra_lite``
(``docs/design.md``: a base module every layer may use).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

# Two-sided 97.5% quantiles of Student's t for 1..30 degrees of freedom.
_T975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145,
         2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048,
         2.045, 2.042)


def t975(dof: int) -> float:
    """The t quantile for a two-sided 95% interval (the normal 1.960 beyond 30 dof)."""
    if dof < 1:
        raise ValueError(f"dof={dof}: a confidence interval needs at least two values")
    return _T975[dof - 1] if dof <= len(_T975) else 1.960


def mean_ci(values: Sequence[float]) -> tuple[float, float]:
    """``(mean, half_width)`` of the 95% CI; half width is NaN for a single value."""
    xs = [float(v) for v in values if v is not None and not math.isnan(float(v))]
    if not xs:
        return float("nan"), float("nan")
    m = sum(xs) / len(xs)
    if len(xs) < 2:
        return m, float("nan")
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1))
    return m, t975(len(xs) - 1) * sd / math.sqrt(len(xs))


def mean_ci_along(values, axis: int = 0) -> tuple[np.ndarray, np.ndarray, int]:
    """:func:`mean_ci` of each position along ``axis`` of an array (the seeds of a learning
    curve): ``(mean, half_width, n)`` with ``n = values.shape[axis]``; the half width is NaN
    everywhere when ``n`` is 1. Every value counts (no NaN is dropped, unlike :func:`mean_ci`)."""
    v = np.asarray(values, dtype=float)
    n = v.shape[axis]
    mean = v.mean(axis=axis)
    if n < 2:
        return mean, np.full_like(mean, np.nan), n
    return mean, t975(n - 1) * v.std(axis=axis, ddof=1) / math.sqrt(n), n


def fmt_ci(mean: float, half: float, digits: int = 2) -> str:
    if math.isnan(mean):
        return "—"
    if math.isnan(half):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ± {half:.{digits}f}"


def censored_values(values: Sequence[float | None], limits: Sequence[float]) -> tuple[list[float], int]:
    """Right-censored observations (a seed's frames to a threshold it may never reach): each value,
    or its limit where it is None (the seed had not reached it when the run ended, so its true
    value is above the limit). Returns the values with the limits in place and how many were
    censored; :func:`mean_ci` of them is a lower bound on the mean when any was."""
    if len(values) != len(limits):
        raise ValueError(f"{len(values)} values but {len(limits)} limits: one limit per value")
    out = [float(lim) if v is None else float(v) for v, lim in zip(values, limits)]
    return out, sum(v is None for v in values)
