"""Reptile on the sub-policies (Section 3.5): θ ← θ + β(θ̃ − θ).

As the paper says, (θ − θ̃) is treated as a gradient and applied with SGD: the pseudo-gradient is
written into ``.grad`` of the meta parameters θ and any torch optimizer takes the step
(learn2learn's habit). With ``torch.optim.SGD(θ, lr=β)`` this is exactly the update above.
Only what is handed in moves: in ULTRA that is θ = encoder + sub-policies, never the master φ.
"""

from __future__ import annotations

import torch


def reptile_step(meta_params, adapted_params, optimizer: torch.optim.Optimizer) -> float:
    """One outer step. ``meta_params``: θ (the optimizer's parameters); ``adapted_params``: θ̃,
    the same tensors after the joint period, in the same order. Returns ‖θ̃ − θ‖ before the step."""
    meta_params, adapted_params = list(meta_params), list(adapted_params)
    if len(meta_params) != len(adapted_params):
        raise ValueError(f"reptile_step: {len(meta_params)} meta parameters but {len(adapted_params)} adapted ones")
    sq = 0.0
    for p, q in zip(meta_params, adapted_params):
        if p.shape != q.shape:
            raise ValueError(f"reptile_step: shape {tuple(p.shape)} vs {tuple(q.shape)}")
        p.grad = p.detach() - q.detach()  # the pseudo-gradient θ − θ̃
        sq += float(p.grad.pow(2).sum())
    optimizer.step()
    optimizer.zero_grad(set_to_none=True)
    return sq**0.5
