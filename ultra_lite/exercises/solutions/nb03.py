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


def generator_loss(logp, value, entropy, returns, entropy_coef, value_coef):
    """logp, entropy: (m,) tensors; value, returns: (T,) tensors (m <= T). Returns a scalar tensor."""
    T, m = value.shape[0], logp.shape[0]
    advantage = (returns - value.detach())[:m]  # the baseline is not trained by the policy term
    loss_policy = -(logp * advantage).sum()
    loss_value = 0.5 * ((returns - value) ** 2).sum()
    return (loss_policy + value_coef * loss_value - entropy_coef * entropy.sum()) / T


def learner_reach(task):
    """task: how many tasks the learner has trained on. Returns its reach in actions (a float)."""
    return min(2.0 + 0.1 * task, 20.0)  # starts weak, gains an action every ten tasks, saturates


def interpretation():
    """Returns your interpretation of the experiment (a string)."""
    return """
    With a fixed reach the generator settles on tasks near the learner's edge and the task distance
    stays flat (its slope is about zero). With the growing reach the task distance rises over the
    run: every time the learner's reach moves out, the easiest task it still fails moves out too,
    so the generator is paid k(1 - r) only for longer tasks, and the step cost lambda keeps it from
    overshooting. That is a curriculum, and it comes from the learner improving, not from the
    generator alone. The trend is noisy: one seed can collapse to distance 0 (the generator learns
    to stop at once before the learner's reach grows), so compare two or more seeds before trusting
    a slope; and since no task beyond k/lambda = 50 steps can pay, the 30-step cap binds first.
    """
