"""Curiosity (ICM, Pathak et al. 2017) as the paper's Curiosity baseline: the hierarchical policy
is trained on the meta-training scenes with curiosity as its only reward, then fine-tuned in
meta-testing (Section 4.1: "fine-tuned on training scenes"): a new master, and θ trained at the
same learning rate as A3C's θ (``experiments.registry``, ``transfer="finetune"``).

The intrinsic curiosity module has its own feature space φ(s), learned by an inverse model that
predicts a_t from (φ(s_t), φ(s_{t+1})); a forward model predicts φ(s_{t+1}) from (φ(s_t), a_t),
and its error is the reward. φ reads the state as the policy does (``config.perception``): with
"features" it is a projection Linear(FEATURE_DIM, feature_dim) + ReLU of the frozen pretrained
features (still learned by the inverse model, so curiosity keeps its own action-relevant space);
with "pixels" a conv encoder of the image::

    r^i_t = η · ½ ‖ f(φ(s_t), a_t) − φ(s_{t+1}) ‖²             (ICM's intrinsic reward)
    L_ICM = (1 − β) · CE(g(φ(s_t), φ(s_{t+1})), a_t) + β · ½ ‖ f(φ(s_t), a_t) − sg[φ(s_{t+1})] ‖²

The forward loss does not move φ (stop-gradient ``sg``: the features are the inverse model's, as
in Burda et al.'s "IDF" study, so they cannot collapse to make prediction trivial). Steps that end
an episode have no successor (same-step autoreset) and get r^i = 0 and no ICM loss.

The policy sees no goal: its master reads a constant zero "goal vector" (``goal_dim = 1``), so the
whole hierarchical policy (master, sub-policies, encoder) learns to explore; no extrinsic reward
is used. The rollout of D's ``collect_rollout`` is kept as is; only its ``reward`` is replaced by
r^i before ``a2c_loss``.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from ultra_lite.agents.core import FEATURE_DIM, ConvEncoder, images_to_tensor
from ultra_lite.algos.a2c import Runner, a2c_update, apply_gradients, collect_rollout, make_adam
from ultra_lite.algos.baselines import (
    STREAM_PRETRAIN,
    GoalFreeEnv,
    LoopCheckpoints,
    PretrainConfig,
    env_kwargs,
    init_aux_,
    make_hierarchical,
    whole_policy_optimizer,
)
from ultra_lite.configs import LEARNING_RATE, NONNEG, UNIT, at_least
from ultra_lite.perception.modes import check_perception
from ultra_lite.runs import seeded
from ultra_lite.world.lattice import NUM_ACTIONS


@dataclass
class ICMConfig(PretrainConfig):
    RANGES: ClassVar[dict] = {"eta": NONNEG, "beta": UNIT, "icm_lr": LEARNING_RATE, "feature_dim": at_least(1, 4096)}
    """The range of each numeric field beyond ``PretrainConfig``'s (``configs.Range``)."""

    eta: float = 0.01
    """η, the intrinsic reward's scale (Pathak et al.'s 0.01 on a summed squared error)."""
    beta: float = 0.2
    """β, the forward loss's weight against the inverse loss (Pathak et al.'s 0.2)."""
    icm_lr: float = 1e-3
    """Adam step of the ICM."""
    feature_dim: int = 128
    """Width of φ(s)."""


def intrinsic_reward(predicted_next: torch.Tensor, next_features: torch.Tensor, eta: float) -> torch.Tensor:
    """``η · ½ ‖ predicted − actual ‖²`` over the last dimension: ``(..., F), (..., F) -> (...)``."""
    return eta * 0.5 * (predicted_next - next_features).pow(2).sum(-1)


class ICM(nn.Module):
    """φ (a projection of the frozen features, or a conv encoder with pixels), the inverse model g
    and the forward model f. :meth:`encode_obs` turns a batch of views (``(N, FEATURE_DIM)``
    features or ``(N, H, W, 3)`` images) into φ(s)."""

    def __init__(self, image_size: int = 64, feature_dim: int = 128, hidden: int = 256,
                 num_actions: int = NUM_ACTIONS, perception: str = "features"):
        super().__init__()
        self.num_actions = num_actions
        self.perception = check_perception(perception)
        if perception == "features":
            self.encoder = nn.Sequential(nn.Linear(FEATURE_DIM, feature_dim), nn.ReLU())
        else:
            self.encoder = ConvEncoder(image_size, image_size, feature_dim)
        self.inverse = nn.Sequential(nn.Linear(2 * feature_dim, hidden), nn.ReLU(), nn.Linear(hidden, num_actions))
        self.forward_model = nn.Sequential(nn.Linear(feature_dim + num_actions, hidden), nn.ReLU(),
                                           nn.Linear(hidden, feature_dim))

    def encode_obs(self, views) -> torch.Tensor:
        """φ(s) of ``views``: ``(N, FEATURE_DIM)`` float32 features or ``(N, H, W, 3)`` uint8 images -> ``(N, F)``."""
        if self.perception == "features":
            return self.encoder(torch.as_tensor(views, dtype=torch.float32))
        return self.encoder(images_to_tensor(views))

    def predict_next(self, features: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """f(φ(s_t), a_t): ``(N, F), (N,) -> (N, F)``."""
        return self.forward_model(torch.cat([features, F.one_hot(action, self.num_actions).float()], dim=-1))

    def forward(self, feats: torch.Tensor, next_feats: torch.Tensor, action: torch.Tensor, eta: float, beta: float):
        """Intrinsic reward (no graph) and ICM loss of N transitions given their features."""
        pred = self.predict_next(feats, action)
        reward = intrinsic_reward(pred.detach(), next_feats.detach(), eta)
        inverse_loss = F.cross_entropy(self.inverse(torch.cat([feats, next_feats], dim=-1)), action)
        forward_loss = 0.5 * (pred - next_feats.detach()).pow(2).sum(-1).mean()
        return reward, (1 - beta) * inverse_loss + beta * forward_loss, inverse_loss, forward_loss


class GoalFreeRecorder:
    """Wraps an image-goal env for goal-free exploration: the goal is replaced by a constant zero
    vector, and every step's view (``key``: "features" or "rgb") and action are recorded for the ICM."""

    def __init__(self, env, key: str = "features"):
        self.env, self.num_envs, self.key = env, env.num_envs, key
        self.views: list[np.ndarray] = []
        self.actions: list[np.ndarray] = []
        self.dones: list[np.ndarray] = []
        self._zero_goal = np.zeros((self.num_envs, 1), dtype=np.float32)

    def _obs(self, obs: dict) -> dict:
        return {self.key: obs[self.key], "goal_vector": self._zero_goal}

    def reset(self, seed=None) -> dict:
        obs = self.env.reset(seed)
        self.views = [obs[self.key]]
        return self._obs(obs)

    def step(self, actions):
        obs, reward, terminated, truncated, info = self.env.step(actions)
        self.actions.append(np.asarray(actions))
        self.dones.append(terminated | truncated)
        self.views.append(obs[self.key])
        return self._obs(obs), reward, terminated, truncated, info

    def take(self):
        """The last rollout's ``views (T+1, B, ...)`` (features ``(D,)`` or images ``(H, W, 3)``),
        ``actions, dones (T, B)``; keeps the last view."""
        out = np.stack(self.views), np.stack(self.actions), np.stack(self.dones)
        self.views, self.actions, self.dones = [self.views[-1]], [], []
        return out


def pretrain_icm(config: ICMConfig, run_dir=None, log=None) -> tuple[dict, dict]:
    """Train the hierarchical policy on curiosity alone (module docstring). Returns ``(θ state dict, summary)``."""
    _, gen = seeded(config.seed, STREAM_PRETRAIN)
    policy = make_hierarchical(config, "vector", 1, gen)
    base = GoalFreeEnv(config.scenes, **env_kwargs(config))  # random starts, no target
    env = GoalFreeRecorder(base, policy.theta["encoder"].obs_key)
    opt = whole_policy_optimizer(policy, config)
    icm = ICM(config.image_size, config.feature_dim, perception=config.perception)
    init_aux_((icm,), config.seed)  # seeded weights: no global RNG (baselines.STREAM_AUX_INIT)
    icm_opt = make_adam(icm.parameters(), lr=config.icm_lr)
    ckpt = LoopCheckpoints(run_dir, "icm", config)
    objects = {"policy": policy, "optimizer": opt, "icm": icm, "icm_optimizer": icm_opt}
    done, _ = ckpt.restore(objects)
    runner = Runner.start(env, policy)
    K = config.num_options
    rewards, inv_losses, fwd_losses, frames, t0 = [], [], [], 0, time.perf_counter()
    for u in range(done, config.updates):
        _, g = seeded(config.seed, STREAM_PRETRAIN, u)
        rollout = collect_rollout(runner, policy, config.a2c.rollout_steps, g)
        views, actions, dones = env.take()
        T, B = actions.shape
        feats = icm.encode_obs(views.reshape(-1, *views.shape[2:])).view(T + 1, B, -1)
        live = torch.from_numpy(~dones).reshape(-1)  # transitions within one episode
        a = torch.from_numpy(actions.astype(np.int64)).reshape(-1)
        f0, f1 = feats[:-1].reshape(T * B, -1), feats[1:].reshape(T * B, -1)
        r_int, icm_loss, inv, fwd = icm(f0[live], f1[live], a[live], config.eta, config.beta)
        reward = torch.zeros(T * B)
        reward[live] = r_int
        # ALGO LOGIC: curiosity is the only reward (no extrinsic term)
        rollout = dataclasses.replace(rollout, reward=reward.view(T, B))
        a2c_update(policy, opt, rollout, config.a2c, list(policy.parameters()), num_options=K)
        apply_gradients(icm_loss, icm_opt)  # ICM's own losses, unclipped
        rewards.append(float(reward.mean()))
        inv_losses.append(float(inv.detach()))
        fwd_losses.append(float(fwd.detach()))
        frames += T * B
        if log is not None:
            log({"update": u, "icm/reward": rewards[-1], "losses/icm_inverse": inv_losses[-1],
                 "losses/icm_forward": fwd_losses[-1]})
        if (u + 1) % config.checkpoint_every_updates == 0 or u + 1 == config.updates:
            ckpt.save(objects, u + 1)
    tail = max(1, len(rewards) // 5)

    def last(xs):
        return float(np.mean(xs[-tail:])) if xs else None

    summary = {"frames": frames, "updates": config.updates, "wall_s": round(time.perf_counter() - t0, 2),
               "icm/reward_first": float(np.mean(rewards[:tail])) if rewards else None,
               "icm/reward_final": last(rewards), "losses/icm_inverse_final": last(inv_losses),
               "losses/icm_forward_final": last(fwd_losses)}
    return policy.theta.state_dict(), summary
