"""DIAYN: the pseudo-reward log q(z|s) − log p(z) on hand-made tensors, and the networks' shapes."""

import math

import numpy as np
import pytest
import torch

from ultra_lite.agents.core import FEATURE_DIM
from ultra_lite.algos.diayn import Discriminator, SkillCritic, diayn_reward


def test_reward_is_log_q_minus_log_p():
    probs = torch.tensor([[0.5, 0.25, 0.25], [0.1, 0.1, 0.8]])
    logits = probs.log() + 3.0  # softmax is shift-invariant: q = probs
    z = torch.tensor([0, 2])
    r = diayn_reward(logits, z, num_skills=3)
    expected = torch.tensor([math.log(0.5) - math.log(1 / 3), math.log(0.8) - math.log(1 / 3)])
    assert torch.allclose(r, expected, atol=1e-6)


def test_reward_is_zero_at_chance_and_negative_below():
    K = 7
    uniform = torch.zeros(4, K)
    assert torch.allclose(diayn_reward(uniform, torch.arange(4), K), torch.zeros(4), atol=1e-6)
    wrong = torch.full((1, K), -10.0)
    wrong[0, 1] = 10.0  # q puts its mass on skill 1
    assert float(diayn_reward(wrong, torch.tensor([0]), K)) < 0.0
    assert float(diayn_reward(wrong, torch.tensor([1]), K)) > 0.0


def test_reward_keeps_leading_shape():
    logits = torch.randn(5, 3, 4)
    z = torch.randint(0, 4, (5, 3))
    assert diayn_reward(logits, z, 4).shape == (5, 3)


def test_networks_shapes():
    disc = Discriminator(num_skills=5, image_size=64, feature_dim=32)  # frozen features by default
    assert disc(disc.encode_obs(np.random.rand(2, FEATURE_DIM).astype(np.float32))).shape == (2, 5)
    pix = Discriminator(num_skills=5, image_size=64, feature_dim=32, perception="pixels")
    assert pix(pix.encode_obs(np.zeros((2, 64, 64, 3), np.uint8))).shape == (2, 5)
    with pytest.raises(ValueError, match="perception='rgb'"):
        Discriminator(num_skills=5, perception="rgb")
    critic = SkillCritic(feature_dim=16, num_skills=5)
    assert critic(torch.rand(3, 16), torch.tensor([0, 4, 2])).shape == (3,)
