"""Reptile on the sub-policies (Section 3.5): θ ← θ + β(θ̃ − θ) (Algorithm 1, line 19).

As the paper says, (θ − θ̃) is treated as a gradient and applied with SGD: the pseudo-gradient is
written into ``.grad`` of the meta parameters θ and any torch optimizer takes the step
(learn2learn's habit). With ``torch.optim.SGD(θ, lr=β)`` this is exactly the update above.
Only what is handed in moves: in ULTRA that is θ = the sub-policies (and, learned from pixels,
the conv encoder), never the master φ.

The inner loop (θ̃'s steps in the joint period, lines 14-18) follows Nichol et al. 2018 ("On
First-Order Meta-Learning Algorithms", Section 5 and the appendix's settings): Adam with β1 = 0
(no momentum carried from one task into the next) whose *state persists across tasks*: their
reference code saves and restores only the trainable variables between tasks, so Adam's
second-moment estimates live on (:func:`inner_optimizer`). A fresh Adam per task has no
estimate of the gradients' scale and, with bias correction, takes steps of about ``lr`` a
parameter whatever the gradient says; the persistent one scales each step by what the
gradients of earlier tasks looked like.

Diagnostics (logged per task by ``algos.ultra``): :func:`relative_change` is ‖θ̃ − θ‖ / ‖θ‖,
:func:`subpolicy_diagnostics` each sub-policy's action entropy and the mean pairwise
Jensen–Shannon divergence between sub-policies on a fixed set of frames.
"""

from __future__ import annotations

import math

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


def params_norm(params) -> float:
    """‖θ‖: the Euclidean norm of all the tensors together."""
    return math.sqrt(sum(float(p.detach().pow(2).sum()) for p in params))


def relative_change(meta_params, adapted_params) -> float:
    """‖θ̃ − θ‖ / ‖θ‖ over all the tensors together (0 when θ is all zeros and θ̃ = θ)."""
    meta_params, adapted_params = list(meta_params), list(adapted_params)
    diff = math.sqrt(sum(float((q.detach() - p.detach()).pow(2).sum()) for p, q in zip(meta_params, adapted_params)))
    norm = params_norm(meta_params)
    return diff / norm if norm > 0 else (0.0 if diff == 0 else math.inf)


def inner_optimizer(params, lr: float) -> torch.optim.Adam:
    """θ̃'s optimizer for the joint periods of *all* tasks (Nichol et al. 2018: Adam, β1 = 0, its
    state kept from task to task; module docstring). Create it once per meta-training run."""
    return torch.optim.Adam(params, lr=lr, betas=(0.0, 0.999), fused=True)


def categorical_entropy(logits: torch.Tensor) -> torch.Tensor:
    """Entropy in nats of softmax(``logits``) over the last dimension."""
    logp = torch.log_softmax(logits, dim=-1)
    return -(logp.exp() * logp).sum(-1)


def pairwise_jsd(probs: torch.Tensor) -> torch.Tensor:
    """``probs (N, K, A)``: K distributions per frame -> ``(K, K)`` Jensen–Shannon divergences in
    bits (0 identical, 1 disjoint), each averaged over the N frames."""
    p = probs.unsqueeze(2)  # (N, K, 1, A)
    q = probs.unsqueeze(1)  # (N, 1, K, A)
    m = 0.5 * (p + q)

    def kl(a, b):
        return torch.where(a > 0, a * (torch.log2(a.clamp_min(1e-30)) - torch.log2(b.clamp_min(1e-30))),
                           torch.zeros(())).sum(-1)

    return (0.5 * kl(p, m) + 0.5 * kl(q, m)).mean(0)


@torch.no_grad()
def subpolicy_diagnostics(subpolicies, features: torch.Tensor) -> dict:
    """What the K sub-policies do on a fixed set of frames ``features (N, F)`` (their input):
    ``entropy`` (K,) each one's mean action entropy in nats (uniform over the 5 moves: ln 5 ≈
    1.609), ``mean_entropy``, and ``pairwise_jsd``, the mean over pairs k < j of the per-frame
    Jensen–Shannon divergence between π_k(·|x) and π_j(·|x) in bits (0: the sub-policies act
    alike, so the master's choice does nothing), and ``action_mix`` (K, 5) each one's mean action
    probabilities on the frames. Entropy and divergence are met by an untrained θ too (0.6-1.2
    nats at ``sub_init_gain = 1``): they say the sub-policies differ, not that they are skills."""
    logits = subpolicies(features)  # (N, K, A)
    ent = categorical_entropy(logits).mean(0)  # (K,)
    mix = torch.softmax(logits, -1).mean(0)  # (K, A)
    K = logits.shape[1]
    if K > 1:
        jsd = pairwise_jsd(torch.softmax(logits, -1))
        iu = torch.triu_indices(K, K, offset=1)
        mean_jsd = float(jsd[iu[0], iu[1]].mean())
    else:
        mean_jsd = 0.0
    return {"entropy": [float(e) for e in ent], "mean_entropy": float(ent.mean()), "pairwise_jsd": mean_jsd,
            "action_mix": mix.tolist()}
