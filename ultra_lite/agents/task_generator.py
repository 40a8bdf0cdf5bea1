"""The task generator's policy π_μ^G (Section 3.3).

It walks from s_0 with its own egocentric view and stops at s_T; the view o_T there becomes the
meta-learner's goal. Actions: the five movement actions (``Action`` 0..4) and ``Stop`` (index 5,
where ``Action.Done`` sits); the walk is capped at ``max_steps`` moves, after which it stops.

Inputs: the view and the fraction of the cap already walked ``(T,)`` (without
it a memoryless walker could not learn "walk about n steps, then stop", which is what the step
penalty of Eq. 3 asks it to tune). The first policy stops with probability 1/6 at every step,
so the first tasks are short (the start of the curriculum).

The view is, with ``perception="features"`` (the default), the frozen pretrained features of the
pose ``(T, FEATURE_DIM)``, read directly by the MLP's first layer; with ``perception="pixels"``
the image ``(T, 3, H, W)`` through a small conv encoder of the generator's own. Either way the
view o_T where it stops is the meta-learner's goal: that pose's features (``obs["goal_features"]``)
or its image.

===================  ===================  ==========================================
``forward`` input    shape                meaning
===================  ===================  ==========================================
``views``            (T, FEATURE_DIM)     views along the walk: frozen features, or
                     (T, 3, H, W) float   images (``images_to_tensor``) with pixels
``step_frac``        (T,) float           steps taken / ``max_steps``
output ``logits``    (T, 6)               MoveAhead..LookDown, Stop
output ``value``     (T,)                 baseline for REINFORCE
===================  ===================  ==========================================
"""

from __future__ import annotations

import math

import torch
from torch import nn
from torch.nn import functional as F

from ultra_lite.agents.core import default_init_, head_init_, make_perception
from ultra_lite.world.lattice import NUM_ACTIONS

STOP = NUM_ACTIONS - 1
"""The generator's Stop action (index 5, in place of Done)."""


def stop_bias_for(p_stop: float, num_allowed: int) -> float:
    """The Stop logit that gives a fresh generator P(Stop) = ``p_stop`` at a state where
    ``num_allowed`` actions (Stop included) are allowed, the others' logits being 0."""
    if not 0.0 < p_stop < 1.0:
        raise ValueError(f"p_stop={p_stop}: must lie in (0, 1)")
    return math.log(p_stop * (num_allowed - 1) / (1.0 - p_stop))


class GeneratorPolicy(nn.Module):
    """π_μ^G: the view (frozen features, or a small conv encoder of its own on pixels) + an MLP
    with the step fraction -> 6 logits, value. ``feature_dim`` is the conv encoder's width (pixels).
    ``stop_bias``: Stop's initial logit, the others' being 0 (:func:`stop_bias_for`)."""

    def __init__(self, max_steps: int = 30, height: int = 64, width: int = 64, feature_dim: int = 128,
                 hidden: int = 128, generator: torch.Generator | None = None, perception: str = "features",
                 stop_bias: float = 0.0):
        super().__init__()
        if max_steps < 1:
            raise ValueError(f"max_steps={max_steps}: the generator needs at least one step")
        self.max_steps = max_steps
        self.encoder = make_perception(perception, height, width, feature_dim)
        self.perception = self.encoder.perception
        self.body = nn.Linear(self.encoder.feature_dim + 1, hidden)
        self.policy_head = nn.Linear(hidden, NUM_ACTIONS)
        self.value_head = nn.Linear(hidden, 1)
        generator = generator if generator is not None else torch.Generator().manual_seed(0)
        default_init_(self, generator)
        head_init_(self.policy_head, generator, gain=0.01)
        head_init_(self.value_head, generator, gain=1.0)
        self.policy_head.bias.data[STOP] = stop_bias  # how eager the first walks are to stop: how short

    def forward(self, views: torch.Tensor, step_frac: torch.Tensor):
        z = F.relu(self.body(torch.cat([self.encoder(views), step_frac.unsqueeze(-1)], dim=-1)))
        return self.policy_head(z), self.value_head(z).squeeze(-1)
