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
    # A model answer, read off the plot of this notebook's default run (seeds 0 and 1, 150 tasks,
    # the committed encoder, the schedule above); another schedule tells another story.
    return """
    Seed 0 says nothing: within about 30 tasks both generators learned to stop at once (task
    distance 0, slope -0.005 per task for both), before the growing reach could matter - a
    collapse that one run alone would have hidden. Seed 1 shows the effect for a while: with the
    growing reach the tasks rose from about 4 to about 10 actions by task 50 and stayed above the
    frozen learner's (about 4 to 5) until task 120, because as the learner's reach moves out, the
    easiest task it still fails moves out too, and only tasks beyond its edge pay k(1 - r). Then
    they fell back, so the straight-line slope (+0.001) hides a rise and fall. The step cost
    lambda = 0.02 asks each extra step to lower r by 2%, and one room from one start may hold few
    tasks longer than about 10 actions, so the generator stops following. Two seeds are not
    enough to say more; more seeds and a longer run would.
    """


def best_distance_linear(D, k, lam):
    """The generator's best task distance d in 0..D (an int) when the learner's success falls linearly, r(d) = 1 − d / D, and η = 0."""
    return int(D) if k / D > lam else 0
