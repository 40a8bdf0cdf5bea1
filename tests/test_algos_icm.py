"""ICM: the intrinsic reward is the forward model's error (zero when it is exact), and the
goal-free recorder hands the ICM the views and actions of a rollout."""

import numpy as np
import pytest
import torch

from ultra_lite.agents.core import FEATURE_DIM
from ultra_lite.algos.icm import ICM, GoalFreeRecorder, intrinsic_reward
from ultra_lite.envs.batched import BatchedImageGoalEnv
from ultra_lite.world.splits import split_scenes


def test_intrinsic_reward_is_scaled_forward_error():
    pred = torch.tensor([[1.0, 2.0], [0.0, 0.0]])
    actual = torch.tensor([[1.0, 0.0], [3.0, 4.0]])
    r = intrinsic_reward(pred, actual, eta=0.1)
    assert torch.allclose(r, torch.tensor([0.1 * 0.5 * 4.0, 0.1 * 0.5 * 25.0]))


def test_intrinsic_reward_zero_when_forward_model_exact():
    torch.manual_seed(0)
    icm = ICM(image_size=64, feature_dim=16, hidden=32)
    feats = torch.rand(6, 16)
    action = torch.randint(0, icm.num_actions, (6,))
    exact_next = icm.predict_next(feats, action).detach()  # the world does what f predicts
    reward, loss, inverse_loss, forward_loss = icm(feats, exact_next, action, eta=1.0, beta=0.2)
    assert torch.allclose(reward, torch.zeros(6), atol=1e-10)
    assert float(forward_loss.detach()) < 1e-10
    off = icm(feats, exact_next + 1.0, action, eta=1.0, beta=0.2)[0]
    assert torch.allclose(off, torch.full((6,), 0.5 * 16))  # ½‖1‖² over 16 features


def test_forward_loss_does_not_move_the_target_features():
    icm = ICM(image_size=64, feature_dim=8, hidden=16)
    f0 = torch.rand(2, 8, requires_grad=True)
    f1 = torch.rand(2, 8, requires_grad=True)
    icm(f0, f1, torch.tensor([0, 1]), eta=1.0, beta=1.0)[3].backward()  # β = 1: the forward loss alone
    assert f0.grad is not None and f0.grad.abs().sum() > 0
    assert f1.grad is None  # sg[φ(s_{t+1})]


@pytest.mark.parametrize("key", ["features", "rgb"])
def test_goal_free_recorder_shapes(key):
    base = BatchedImageGoalEnv(split_scenes("meta_train")[:1], num_envs=3, seed=0,
                               observation="features" if key == "features" else "rgb")
    env = GoalFreeRecorder(base, key)
    obs = env.reset()
    assert sorted(obs) == sorted([key, "goal_vector"])
    assert obs["goal_vector"].shape == (3, 1) and not obs["goal_vector"].any()
    for _ in range(4):
        obs = env.step(np.zeros(3, dtype=np.int64))[0]
    views, actions, dones = env.take()
    assert views.shape[:2] == (5, 3) and actions.shape == (4, 3) and dones.shape == (4, 3)
    assert np.array_equal(views[-1], obs[key])
    assert len(env.views) == 1 and not env.actions  # the next rollout starts from the last view


def test_icm_features_reads_the_frozen_features_through_its_own_projection():
    icm = ICM(feature_dim=16, hidden=32)
    assert icm.perception == "features"
    views = np.random.default_rng(0).random((6, FEATURE_DIM), dtype=np.float32)
    f = icm.encode_obs(views)
    assert f.shape == (6, 16) and (f >= 0).all()
    loss = icm(f[:3], f[3:], torch.tensor([0, 1, 2]), eta=1.0, beta=0.2)[1]
    loss.backward()  # the inverse model trains φ's projection
    assert icm.encoder[0].weight.grad is not None and icm.encoder[0].weight.grad.abs().sum() > 0
    pixels = ICM(feature_dim=16, hidden=32, perception="pixels")
    assert pixels.encode_obs(np.zeros((2, 64, 64, 3), np.uint8)).shape == (2, 16)
    with pytest.raises(ValueError, match="perception='conv'"):
        ICM(perception="conv")


def test_goal_free_env_starts_anywhere_without_searching_paths():
    """The goal-free loops' env (DIAYN, Curiosity): random starts at horizon 0 across the scenes,
    the goal view the start's own, and no shortest-path search at a reset (the image-goal env's
    cost that these loops never read)."""
    from ultra_lite.algos.baselines import GoalFreeEnv
    from ultra_lite.envs.core import START_HORIZON
    from ultra_lite.world.splits import split_scenes

    env = GoalFreeEnv(split_scenes("meta_train")[:3], num_envs=8, seed=0)
    obs = env.reset()
    scenes, starts = set(), set()
    for _ in range(6):
        for st in env.core.starts:
            rt = env.table.runtimes[st.scene_idx]
            assert rt.graph.poses[env.table.local_of[st.start], 3] == START_HORIZON
            assert st.target_pose == st.start and st.L == 1
            scenes.add(st.scene_idx)
            starts.add(st.start)
        assert np.array_equal(obs["goal_features"], obs["features"])  # at a start the goal is the view
        obs, *_ = env.step(np.full(8, 5))  # Done: every env starts anew
    assert len(scenes) == 3 and len(starts) > 20
    assert not env.goals._dist_cache  # no path was searched
