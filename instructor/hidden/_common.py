"""Helpers of the randomized hidden tests."""

from __future__ import annotations

import numpy as np
import torch


def rng(seed: int, salt: str) -> np.random.Generator:
    """The test's generator: the grading run's seed and the exercise's name."""
    return np.random.default_rng([seed, *salt.encode()])


def tgen(r: np.random.Generator) -> torch.Generator:
    return torch.Generator().manual_seed(int(r.integers(2**31)))


def as_float(g, got, case):
    try:
        return float(got)
    except (TypeError, ValueError):
        g.fail(f"{case} — expected a number, got {type(got).__name__}")


def rooms(r: np.random.Generator, n: int) -> list[str]:
    """``n`` distinct single-room scenes (the apartments are left out: the tests stay quick)."""
    from ultra_lite.world.scene import scene_ids

    ids = [s for s in scene_ids() if not s.startswith("apartment")]
    return [ids[i] for i in r.choice(len(ids), size=n, replace=False)]
