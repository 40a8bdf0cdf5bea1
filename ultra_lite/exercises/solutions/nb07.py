"""Solutions to notebook 07 (transfer)."""

from __future__ import annotations

import numpy as np


def nearest_targets(vectors, classes, query, k):
    """Returns a list of k class names, most similar first."""
    v = np.asarray(vectors, dtype=float)
    v = v / np.linalg.norm(v, axis=1, keepdims=True)
    q = list(classes).index(query)
    sim = v @ v[q]
    order = [i for i in np.argsort(-sim, kind="stable") if i != q]
    return [classes[i] for i in order[:k]]


def transfer_parameters(policy):
    """policy: a HierarchicalPolicy. Returns a list of torch parameters."""
    return list(policy.phi.parameters())


def select_best(history, metric):
    """history: list of dicts; metric: e.g. "spl_all". Returns the chosen dict."""
    best = None
    for record in history:
        if best is None or record[f"val/{metric}"] > best[f"val/{metric}"]:
            best = record
    return best
