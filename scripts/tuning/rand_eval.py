"""The random policy on the fixed validation episodes (100 evenly spaced, then all 400).

    python scripts/tuning/rand_eval.py   # docs/tuning.md, "Reference points"
"""

import torch

from ultra_lite.algos.baselines import RandomPolicy
from ultra_lite.algos.transfer import evaluate
from ultra_lite.provenance import setup_torch


class RandomWithoutOptions(RandomPolicy):
    """`evaluate` records an option per step; the random policy has none (-1)."""

    def act(self, obs, state, first, gen):
        out, s = super().act(obs, state, first, gen)
        out.option = torch.full_like(out.action, -1)
        return out, s


setup_torch()
for limit in (100, 0):
    s = evaluate(RandomWithoutOptions(), "val", seed=0, limit=limit)["summary"]
    print(limit, {k: round(v, 2) if isinstance(v, float) else v for k, v in s.items()})
