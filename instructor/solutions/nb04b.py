"""Solutions to notebook 4b (the actor-critic)."""

from __future__ import annotations

import torch


def gae_by_hand(reward, value, done, bootstrap_value, gamma, lam):
    """(T, B) advantages GAE(gamma, lam); done[t] ends the episode after step t."""
    T = reward.shape[0]
    adv = torch.zeros_like(reward)
    running = torch.zeros_like(bootstrap_value)
    next_value = bootstrap_value
    for t in reversed(range(T)):
        live = (~done[t]).to(reward.dtype)
        delta = reward[t] + gamma * next_value * live - value[t]
        running = delta + gamma * lam * live * running
        adv[t] = running
        next_value = value[t]
    return adv


def actor_critic_loss(logp, value, returns, entropy, value_coef, entropy_coef):
    """The scalar A2C loss: actor (A = returns - value, a constant), value and entropy terms."""
    adv = (returns - value).detach()
    actor = -(logp * adv).mean()
    critic = 0.5 * ((returns - value) ** 2).mean()
    return actor + value_coef * critic - entropy_coef * entropy.mean()


def gae_constant_delta(delta, gamma, lam, T):
    """The first advantage of T steps with no episode end and every TD error delta (a float)."""
    x = gamma * lam
    if x == 1.0:
        return float(delta * T)
    return float(delta * (1.0 - x**T) / (1.0 - x))  # Σ_{l<T} (γλ)^l δ, a geometric series
