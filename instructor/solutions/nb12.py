"""Solutions to notebook 12 (what it takes to learn)."""

from __future__ import annotations

import math

from ultra_lite.envs.tasks import REWARD_STEP, REWARD_SUCCESS


def done_bias(p_done, coef):
    """What an entropy bonus of weight coef on a Bernoulli Done head adds to Done's advantage
    at a step where P(Done) = p_done. Returns a float."""
    return coef * math.log((1 - p_done) / p_done)


def break_even(k, bonus, gamma, p_now):
    """The success probability q that a Done after k more moves needs for "k moves, then Done" to
    be worth as much as Done now (which succeeds with probability p_now and whose advantage the
    gradient raises by bonus), at discount gamma. Returns a float (it may exceed 1)."""
    moves = sum(gamma**i for i in range(k)) * REWARD_STEP  # the k moves, each paying the step cost
    stop_now = p_now * REWARD_SUCCESS + (1 - p_now) * REWARD_STEP + bonus
    # moves + gamma^k (q S + (1 - q) c) = stop_now, solved for q
    return (stop_now - moves - gamma**k * REWARD_STEP) / (gamma**k * (REWARD_SUCCESS - REWARD_STEP))


def disagreeing(geometric, counts, min_pixels):
    """geometric: (P,) bool, the geometric test; counts: (P,) int, target pixels within 1.5 m.
    Returns (geometric_only, image_only): how many poses only the geometric test accepts, and how
    many only the image rule (counts >= min_pixels) accepts, as ints."""
    image = counts >= min_pixels
    return int((geometric & ~image).sum()), int((image & ~geometric).sum())
