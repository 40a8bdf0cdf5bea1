"""Solutions to notebook 10 (the sub-policies)."""

from __future__ import annotations

import numpy as np


def action_distribution(actions, num_actions):
    """actions: list of ints. Returns a (num_actions,) float array summing to 1."""
    counts = np.bincount(np.asarray(actions, dtype=int), minlength=num_actions)[:num_actions].astype(float)
    return counts / counts.sum()


def jensen_shannon(p, q):
    """p, q: probability vectors (numpy arrays). Returns the JSD in bits (a float)."""
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    m = 0.5 * (p + q)

    def kl(a, b):
        nz = a > 0
        return float(np.sum(a[nz] * np.log2(a[nz] / b[nz])))

    return 0.5 * kl(p, m) + 0.5 * kl(q, m)


def consistency(distributions):
    """distributions: dict scene -> probability vector. Returns a float in [0, 1] (or nan)."""
    names = list(distributions)
    pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1:]]
    if not pairs:
        return float("nan")
    return 1.0 - float(np.mean([jensen_shannon(distributions[a], distributions[b]) for a, b in pairs]))
