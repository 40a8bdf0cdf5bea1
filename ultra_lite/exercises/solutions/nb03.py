"""Solutions to notebook 03 (the task generator and Eq. 3)."""

from __future__ import annotations

import numpy as np
import torch


def eq3_reward(success_rate, num_steps, kl, k, lam, eta):
    """Returns R_G = k (1 - r) - λ n + η · kl (a float)."""
    return float(k * (1.0 - success_rate) - lam * num_steps + eta * kl)


def diversity_term(current_logits, previous_logits):
    """current_logits: (T, 6) tensor; previous_logits: list of (T, 6) tensors. Returns a float."""
    log_pi = torch.log_softmax(current_logits, dim=-1)
    total = 0.0
    for old in previous_logits:
        log_old = torch.log_softmax(old, dim=-1)
        total += float((log_old.exp() * (log_old - log_pi)).sum())  # KL(π' ‖ π), summed over states
    return total


def preferred_distance(r, k, lam):
    """r: (D+1,) success rates by task distance. Returns the best distance (an int)."""
    r = np.asarray(r, dtype=float)
    d = np.arange(len(r))
    return int(np.argmax(k * (1.0 - r) - lam * d))  # argmax returns the first maximum
