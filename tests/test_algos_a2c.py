"""The actor-critic: advantages, the master's option rewards, routing, and a real learning test."""

import numpy as np
import torch

from ultra_lite.agents import HierarchicalPolicy
from ultra_lite.algos.a2c import (
    A2CConfig,
    Episodes,
    Runner,
    a2c_loss,
    apply_gradients,
    collect_rollout,
    gae,
    option_advantages,
    option_rewards,
    route_to_subpolicies,
)
from ultra_lite.envs.toy import ToyCorridorEnv, ToyTask
from ultra_lite.provenance import setup_torch

setup_torch()  # one thread, flushed denormals: the speeds the tests' budgets assume

T_ = torch.tensor


def test_gae_by_hand():
    r = T_([[1.0], [0.0], [2.0]])
    v = T_([[0.5], [0.2], [0.1]])
    d = T_([[False], [True], [False]])
    adv = gae(r, v, d, T_([3.0]), gamma=0.5, lam=1.0)
    # t=2: 2 + 0.5*3 - 0.1 = 3.4; t=1 (episode ends): 0 - 0.2 = -0.2; t=0: 1 + 0.5*0.2 - 0.5 + 0.5*(-0.2)
    assert torch.allclose(adv[:, 0], T_([0.5, -0.2, 3.4]))


def test_option_rewards_sum_over_the_option():
    r = T_([[1.0], [2.0], [3.0], [4.0], [5.0]])
    dec = T_([[True], [False], [True], [False], [False]])
    done = T_([[False], [False], [False], [True], [False]])
    R, disc = option_rewards(r, dec, done, gamma=1.0)
    # option 1 = steps 0-1 (sum 3), option 2 = steps 2-3 (sum 7, ended its episode), step 4 has no decision
    assert R[:, 0].tolist() == [3.0, 0.0, 7.0, 0.0, 0.0]
    assert disc[:, 0].tolist() == [1.0, 0.0, 0.0, 0.0, 0.0]
    R, disc = option_rewards(r, dec, done, gamma=0.5)
    assert torch.allclose(R[:, 0], T_([1 + 0.5 * 2, 0, 3 + 0.5 * 4, 0, 0]))
    assert torch.allclose(disc[:, 0], T_([0.25, 0, 0, 0, 0]))


def test_option_advantages_equal_step_gae_at_decisions_when_lambda_is_one():
    g = torch.Generator().manual_seed(0)
    T, B = 12, 5
    r = torch.randn(T, B, generator=g)
    v = torch.randn(T, B, generator=g)
    done = torch.rand(T, B, generator=g) < 0.15
    dec = torch.rand(T, B, generator=g) < 0.4
    dec[0] = True
    dec[1:] |= done[:-1]  # a new episode always starts with a decision
    boot = torch.randn(B, generator=g)
    a_step = gae(r, v, done, boot, 0.9, 1.0)
    a_opt = option_advantages(r, v, done, dec, boot, 0.9, 1.0)
    assert torch.allclose(a_opt[dec], a_step[dec], atol=1e-5)
    assert (a_opt[~dec] == 0).all()


def test_route_to_subpolicies():
    option = T_([[0, 2], [1, 2], [1, -1]])
    acted = T_([[True, True], [False, True], [True, False]])
    route = route_to_subpolicies(option, acted, 3)
    assert route.shape == (3, 2, 3)
    assert route.sum(-1).tolist() == [[1, 1], [0, 1], [1, 0]]
    assert route[0, 0, 0] and route[0, 1, 2] and route[1, 1, 2] and route[2, 0, 1]


def test_loss_routes_steps_to_the_subpolicy_that_acted():
    env = ToyCorridorEnv(num_envs=4, length=6)
    pol = HierarchicalPolicy(num_options=3, goal="image", generator=torch.Generator().manual_seed(0))
    r = collect_rollout(Runner.start(env, pol), pol, 12, torch.Generator().manual_seed(0))
    _, stats = a2c_loss(r, A2CConfig(), num_options=3)
    assert sum(stats["charts/subpolicy_steps"]) == int(r.sub_acted.sum())


def test_actor_critic_learns_the_toy_corridor():
    """A real learning test: from 0 to cell 3 and Done; a random policy succeeds < 10%."""
    torch.manual_seed(0)  # unused by the code (it draws from explicit generators); pins nothing else
    g = torch.Generator().manual_seed(0)
    env = ToyCorridorEnv(num_envs=8, length=6, seed=0, task=ToyTask(0, 3))
    pol = HierarchicalPolicy(goal="image", generator=g)
    cfg = A2CConfig()
    opt = torch.optim.Adam(pol.parameters(), lr=1e-3)
    runner, eps = Runner.start(env, pol), Episodes()
    for _ in range(75):
        r = collect_rollout(runner, pol, cfg.rollout_steps, g)
        loss, _ = a2c_loss(r, cfg, pol.num_options)
        apply_gradients(loss, opt, list(pol.parameters()), cfg.max_grad_norm)
        eps.extend(r.episodes)
    assert np.mean(eps.success[:100]) < 0.4
    assert np.mean(eps.success[-100:]) >= 0.6


def test_a_collision_penalty_is_taken_exactly_at_the_refused_moves():
    """``collect_rollout(..., collision_penalty)``: the same actions (the same seeded draws), the
    reward lower by the penalty exactly at the steps whose move the walls refused, and nowhere
    else; 0 leaves the env's reward as it is."""

    class Recording(ToyCorridorEnv):
        def step(self, actions):
            out = super().step(actions)
            self.collided_log.append(out[-1]["collided"].copy())
            return out

    def rollout(penalty):
        g = torch.Generator().manual_seed(3)
        env = Recording(num_envs=8, length=4, seed=0, task=ToyTask(0, 3))
        env.collided_log = []
        pol = HierarchicalPolicy(goal="image", generator=torch.Generator().manual_seed(0))
        r = collect_rollout(Runner.start(env, pol), pol, 40, g, collision_penalty=penalty)
        return r, np.stack(env.collided_log)

    plain, collided = rollout(0.0)
    penalised, again = rollout(0.25)
    assert (collided == again).all() and collided.any() and not collided.all()
    assert torch.equal(plain.option, penalised.option)  # the same draws
    diff = (penalised.reward - plain.reward).numpy()
    np.testing.assert_allclose(diff, np.where(collided, -0.25, 0.0), atol=1e-6)
