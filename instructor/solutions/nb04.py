"""Solutions to notebook 04 (options)."""

from __future__ import annotations

import torch


def decision_mask(first, option_len):
    """first: (T, B) bool tensor (first[0] all True). Returns (T, B) bool: the master decides."""
    T, B = first.shape
    decision = torch.zeros(T, B, dtype=torch.bool)
    steps_in_option = torch.zeros(B, dtype=torch.int64)
    for t in range(T):
        decision[t] = first[t] | (steps_in_option >= option_len)
        steps_in_option = torch.where(decision[t], torch.ones_like(steps_in_option), steps_in_option + 1)
    return decision


def route(option, sub_acted, num_options):
    """option: (T, B) int64; sub_acted: (T, B) bool. Returns a (T, B, K) bool tensor."""
    k = torch.arange(num_options)
    return (option.unsqueeze(-1) == k) & sub_acted.unsqueeze(-1)


def option_return(reward, decision, done):
    """reward: (T, B) float; decision, done: (T, B) bool. Returns (T, B) float."""
    T = reward.shape[0]
    out = torch.zeros_like(reward)
    running = torch.zeros_like(reward[0])
    for t in reversed(range(T)):
        # The option running at t ends after t if the episode ends there or the master decides at t + 1.
        ends_after_t = done[t] | (decision[t + 1] if t + 1 < T else torch.ones_like(done[t]))
        running = torch.where(ends_after_t, reward[t], reward[t] + running)
        out[t] = torch.where(decision[t], running, torch.zeros_like(running))
    return out


def option_advantage(reward, value, done, decision, bootstrap_value, gamma):
    """reward, value: (T, B) float; done, decision: (T, B) bool; bootstrap_value: (B,).
    Returns (T, B): A_k = R_k + γ^{L_k} V(s_{t_k + L_k}) − V(s_{t_k}) at decision steps, 0 elsewhere."""
    T = reward.shape[0]
    value = value.detach()
    adv = torch.zeros_like(reward)
    ret = torch.zeros_like(bootstrap_value)  # Σ_i γ^i r_{t+i} from t to the option's last step
    disc = torch.ones_like(bootstrap_value)  # γ^(steps from t to just after the option's last step)
    ended = torch.zeros_like(done[0])  # the option's last step ended the episode: nothing to bootstrap
    next_v = bootstrap_value.clone()  # V of the state just after the option's last step
    for t in reversed(range(T)):
        last = done[t] | (decision[t + 1] if t + 1 < T else torch.ones_like(done[t]))
        if t + 1 < T:
            next_v = torch.where(last, value[t + 1], next_v)
        ret = torch.where(last, reward[t], reward[t] + gamma * ret)
        disc = torch.where(last, torch.full_like(disc, gamma), gamma * disc)
        ended = torch.where(last, done[t], ended)
        a = ret + torch.where(ended, torch.zeros_like(disc), disc) * next_v - value[t]
        adv[t] = torch.where(decision[t], a, torch.zeros_like(a))
    return adv


def decisions_in_episode(T, N):
    """An episode of T steps with no Done before its end, options of N steps. Returns how many times the master decides (an int)."""
    return -(-int(T) // int(N))
