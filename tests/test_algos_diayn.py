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


# --------------------------------------------------------------------------- first-order MAML (phase 2)


def test_the_two_phases_spend_exactly_the_budget():
    from ultra_lite.algos.diayn import DIAYNConfig

    for updates in (1, 4, 7, 10, 300):
        for frac in (0.0, 0.5, 0.9):
            for inner in (1, 2, 3):
                cfg = DIAYNConfig(updates=updates, fomaml_fraction=frac, inner_steps=inner)
                assert cfg.skill_updates + cfg.fomaml_tasks * (inner + 1) == updates
                assert cfg.skill_updates >= 0 and cfg.fomaml_tasks >= 0
    assert DIAYNConfig(updates=300).fomaml_tasks == 75  # half the budget, two updates a task
    assert DIAYNConfig(updates=300, fomaml_fraction=0.0).fomaml_tasks == 0


def _fomaml_setup(seed=0):
    from ultra_lite.algos.a2c import A2CConfig
    from ultra_lite.algos.baselines import GoalFreeEnv, env_kwargs, make_hierarchical
    from ultra_lite.algos.diayn import DIAYNConfig
    from ultra_lite.algos.icm import GoalFreeRecorder
    from ultra_lite.world.splits import split_scenes

    cfg = DIAYNConfig(seed=seed, updates=4, num_envs=4, num_options=3, inner_lr=0.5, a2c=A2CConfig(rollout_steps=4))
    policy = make_hierarchical(cfg, "vector", 1, torch.Generator().manual_seed(1))
    base = GoalFreeEnv(split_scenes("meta_train")[:1], **env_kwargs(cfg))
    disc = Discriminator(3, feature_dim=16)
    return cfg, policy, GoalFreeRecorder(base, "features"), disc


def test_fomaml_restores_theta_and_applies_the_gradient_taken_at_the_adapted_weights():
    """θ ← θ − η ∇L(θ̃), with θ̃ = θ − α ∇L(θ) (first-order MAML): replayed by hand on an identical
    policy and env, the meta step's result must match; and with η = 0 the weights are θ again."""
    import copy

    from ultra_lite.algos.diayn import _clipped, _task_loss, fomaml_task

    cfg, policy, env, disc = _fomaml_setup()
    ref_policy, ref_env = copy.deepcopy(policy), copy.deepcopy(env)
    theta0 = [p.detach().clone() for p in policy.parameters()]
    eta = 0.05
    rec = fomaml_task(policy, env, disc, 2, torch.optim.SGD(policy.parameters(), lr=eta), cfg,
                      torch.Generator().manual_seed(7))
    assert rec["fomaml/theta_shift"] > 0  # the inner loop moved θ̃

    # the same by hand
    from ultra_lite.algos.a2c import Runner

    params = list(ref_policy.parameters())
    g = torch.Generator().manual_seed(7)
    runner = Runner.start(ref_env, ref_policy)
    loss, _ = _task_loss(ref_policy, runner, ref_env, disc, 2, cfg, g)
    grads = _clipped(torch.autograd.grad(loss, params, allow_unused=True), params, cfg.a2c.max_grad_norm)
    with torch.no_grad():
        for p, gr in zip(params, grads):
            p.sub_(cfg.inner_lr * gr)
    loss, _ = _task_loss(ref_policy, runner, ref_env, disc, 2, cfg, g)
    outer = _clipped(torch.autograd.grad(loss, params, allow_unused=True), params, cfg.a2c.max_grad_norm)
    changed = 0
    for p, p0, gr in zip(policy.parameters(), theta0, outer):
        assert torch.allclose(p.detach(), p0 - eta * gr, atol=1e-6)
        changed += int(bool((p.detach() != p0).any()))
    assert changed > 0

    # η = 0: the adapted θ̃ is thrown away, θ is untouched
    cfg, policy, env, disc = _fomaml_setup()
    theta0 = [p.detach().clone() for p in policy.parameters()]
    fomaml_task(policy, env, disc, 0, torch.optim.SGD(policy.parameters(), lr=0.0), cfg,
                torch.Generator().manual_seed(3))
    assert all(torch.equal(p.detach(), p0) for p, p0 in zip(policy.parameters(), theta0))


def test_bad_fomaml_settings_are_refused_by_name():
    from ultra_lite.algos.diayn import DIAYNConfig, pretrain_diayn

    # refused when the config is built (configs.check_config), before any pre-training
    with pytest.raises(ValueError, match="fomaml_fraction = 1.5"):
        pretrain_diayn(DIAYNConfig(updates=2, fomaml_fraction=1.5))
    with pytest.raises(ValueError, match="fomaml_fraction = 1.0"):
        DIAYNConfig(fomaml_fraction=1.0)
    with pytest.raises(ValueError, match="inner_steps = 0"):
        pretrain_diayn(DIAYNConfig(updates=2, inner_steps=0))


@pytest.mark.parametrize("method", ["diayn", "curiosity"])
def test_pretraining_depends_on_the_seed_alone(method):
    """Two runs of one seed give the same θ whatever torch's global RNG did in between: the
    discriminator, skill critic and ICM models draw their weights from the run's own stream."""
    import torch

    from ultra_lite.algos.diayn import pretrain_diayn
    from ultra_lite.algos.icm import pretrain_icm
    from ultra_lite.experiments.methods import job_configs

    fn = pretrain_diayn if method == "diayn" else pretrain_icm
    cfg = job_configs(method, "smoke").pretrain
    first = fn(cfg)[0]
    torch.manual_seed(12345)
    torch.rand(100)  # global state moves; a run must not notice
    second = fn(cfg)[0]
    assert first.keys() == second.keys()
    assert all(torch.equal(first[k], second[k]) for k in first)
