"""The Done-collapse arithmetic (ultra_lite.algos.done_arithmetic): the entropy bias equals the
autograd gradient of the bonus, and the break-even probability makes the two plans equal."""

import math

import pytest
import torch

from ultra_lite.algos.done_arithmetic import break_even_success, done_entropy_bias, plan_return
from ultra_lite.envs.tasks import REWARD_STEP, REWARD_SUCCESS


@pytest.mark.parametrize("p", [1 / 6, 0.02, 0.3, 0.5, 0.8])
def test_bias_is_the_entropy_gradient_over_the_policy_gradient(p):
    z = torch.tensor(math.log(p / (1 - p)), dtype=torch.float64, requires_grad=True)
    q = torch.sigmoid(z)
    (0.01 * -(q * torch.log(q) + (1 - q) * torch.log(1 - q))).backward()
    # E[A * dlog pi / dz] for an advantage A on Done is A p (1 - p): the bias is the ratio
    assert done_entropy_bias(p, 0.01) == pytest.approx(float(z.grad) / (p * (1 - p)), rel=1e-9)


def test_bias_favours_done_below_one_half_and_names_a_bad_probability():
    assert done_entropy_bias(1 / 6, 0.01) == pytest.approx(0.01 * math.log(5))
    assert done_entropy_bias(0.5, 0.01) == 0.0 and done_entropy_bias(0.9, 0.01) < 0
    with pytest.raises(ValueError, match="p_done=0"):
        done_entropy_bias(0, 0.01)


@pytest.mark.parametrize("k,bonus,gamma,p_now", [(5, 0.0, 0.99, 0.0), (10, 0.039, 0.99, 0.08), (1, 0.016, 1.0, 0.0),
                                                 (0, 0.02, 0.9, 0.1)])
def test_at_break_even_the_two_plans_are_worth_the_same(k, bonus, gamma, p_now):
    q = break_even_success(k, bonus, gamma, p_now)
    stop = p_now * REWARD_SUCCESS + (1 - p_now) * REWARD_STEP + bonus
    assert plan_return(k, q, gamma) == pytest.approx(stop, abs=1e-12)
    assert plan_return(k, q + 0.01, gamma) > stop  # above it, exploring pays


def test_break_even_rises_with_k_and_with_the_bonus():
    qs = [break_even_success(k, 0.0, 0.99, 0.05) for k in range(0, 20)]
    assert qs[0] == pytest.approx(0.05) and all(b > a for a, b in zip(qs, qs[1:]))
    assert break_even_success(5, 0.039, 0.99, 0.05) > break_even_success(5, 0.016, 0.99, 0.05) > qs[5]
    with pytest.raises(ValueError, match="gamma=0"):
        break_even_success(5, 0.0, 0.0)
