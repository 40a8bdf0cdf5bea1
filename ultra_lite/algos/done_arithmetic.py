"""The Done-collapse arithmetic: why, before commit e096233, stopping at once beat exploring.

Two numbers decide whether an actor-critic agent learns to explore before its Done: what
exploring costs (every step pays ``REWARD_STEP``, a failed Done too; a successful Done pays
``REWARD_SUCCESS`` instead, :mod:`ultra_lite.envs.tasks`) and what the gradient adds to Done.

**The entropy bonus on a Bernoulli Done head.** With ``p = sigmoid(z)`` the probability of Done
and ``c`` the entropy coefficient, the bonus's gradient with respect to Done's logit is
``c * dH/dz = c * p (1 - p) ln((1 - p) / p)``. The policy gradient of an advantage ``A`` given to
Done, in expectation over the Bernoulli draw, is ``A * p (1 - p)``. So the bonus acts exactly like
adding ``c ln((1 - p)/p)`` to Done's advantage at every step (:func:`done_entropy_bias`): positive
for every ``p < 1/2``, and larger the rarer Done is. The kit no longer takes an entropy of Done
(``ultra_lite.algos.a2c``, "Entropy"); this module keeps the arithmetic for notebook 12.

**The break-even success probability** (:func:`break_even_success`). At some pose, stopping now
succeeds with probability ``p_now``; the plan "k more moves, then Done" has a Done that succeeds
with probability ``q``. Its return is ``sum_{i<k} gamma^i REWARD_STEP + gamma^k (q REWARD_SUCCESS
+ (1 - q) REWARD_STEP)``; stopping now is worth ``p_now REWARD_SUCCESS + (1 - p_now) REWARD_STEP``
plus the bias the gradient gives Done. The ``q`` at which the two are equal is the success
probability that exploring must reach before it pays; above 1, nothing pays.
"""

from __future__ import annotations

import math

from ultra_lite.envs.tasks import REWARD_STEP, REWARD_SUCCESS

__all__ = ["break_even_success", "done_entropy_bias", "plan_return"]


def done_entropy_bias(p_done: float, coef: float) -> float:
    """``coef * ln((1 - p)/p)``: what an entropy bonus of weight ``coef`` on a Bernoulli Done head
    adds to Done's advantage at a step where P(Done) = ``p_done`` (see the module docstring)."""
    if not 0.0 < p_done < 1.0:
        raise ValueError(f"p_done={p_done!r}: a probability strictly between 0 and 1")
    return float(coef * math.log((1.0 - p_done) / p_done))


def _steps_value(k: int, gamma: float) -> float:
    """``sum_{i<k} gamma^i``."""
    return float(k) if gamma == 1.0 else (1.0 - gamma**k) / (1.0 - gamma)


def plan_return(k: int, q: float, gamma: float = 1.0, step: float = REWARD_STEP, success: float = REWARD_SUCCESS) -> float:
    """Expected discounted return of "k moves, then a Done that succeeds with probability q"."""
    if k < 0:
        raise ValueError(f"k={k!r}: the number of moves before Done is at least 0")
    return step * _steps_value(k, gamma) + gamma**k * (q * success + (1.0 - q) * step)


def break_even_success(k: int, bonus: float = 0.0, gamma: float = 1.0, p_now: float = 0.0,
                       step: float = REWARD_STEP, success: float = REWARD_SUCCESS) -> float:
    """The success probability a Done after ``k`` more moves needs for exploring to equal stopping
    now, when stopping now succeeds with probability ``p_now`` and the gradient adds ``bonus`` to
    Done's advantage (:func:`done_entropy_bias`). May exceed 1 (no plan of k moves pays)."""
    if not 0.0 < gamma <= 1.0:
        raise ValueError(f"gamma={gamma!r}: a discount in (0, 1]")
    stop = p_now * success + (1.0 - p_now) * step + bonus
    return (stop - step * _steps_value(k, gamma) - gamma**k * step) / (gamma**k * (success - step))
