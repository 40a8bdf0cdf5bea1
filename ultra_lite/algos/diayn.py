"""DIAYN ("Diversity is all you need", Eysenbach et al. 2019) as the paper's DIAYN baseline: the
K sub-policies θ_1..θ_K of the hierarchical policy are learned as K skills on the meta-training
scenes, then frozen under a new master in meta-testing (as ULTRA's transfer).

Per episode a skill z ~ p(z) = Uniform(K) is drawn and sub-policy θ_z acts for the whole
episode (the five movement actions; skills never issue Done, so an episode is the 50-step
training cap). A discriminator q_ψ(z | s) learns to tell the skill from the state it reaches, and
the skill is rewarded by how well it can::

    r_t = log q_ψ(z | s_{t+1}) − log p(z)                         (DIAYN's pseudo-reward)

(at an episode's last step, whose successor is gone with the autoreset, s_t stands in for
s_{t+1}). q_ψ reads the state as the policy does (``config.perception``): with "features" the
frozen pretrained features through a projection of its own (Linear + ReLU, then K logits); with
"pixels" the image through a conv encoder of its own (so the skills' encoder is shaped by RL alone). The skills are trained by A2C with a skill-conditioned critic V(s, z) on the policy's
encoder features (discarded after pre-training), q_ψ by cross-entropy on the rollout's states.
DIAYN's maximum-entropy term is the A2C entropy bonus. Log fields: ``diayn/reward`` (mean r_t),
``diayn/disc_accuracy`` (how often argmax q_ψ(·|s) = z; chance is 1/K).

======================  ==================  ==========================================
tensor                  shape               meaning
======================  ==================  ==========================================
``skill``               (T, B) int64        z of the episode each step belongs to
``disc_logits``         (T, B, K)           q_ψ(· | s_{t+1}) before the softmax
``reward``              (T, B)              r_t above
======================  ==================  ==========================================
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from ultra_lite.agents.core import (
    FEATURE_DIM,
    ConvEncoder,
    categorical_logp_entropy,
    categorical_sample,
    check_perception,
    images_to_tensor,
    obs_array,
)
from ultra_lite.algos.a2c import gae, make_adam
from ultra_lite.algos.baselines import (
    STREAM_PRETRAIN,
    LoopCheckpoints,
    PretrainConfig,
    env_kwargs,
    make_hierarchical,
)
from ultra_lite.envs.batched import BatchedImageGoalEnv
from ultra_lite.runs import seeded


@dataclass
class DIAYNConfig(PretrainConfig):
    disc_lr: float = 3e-4
    """Adam step of the discriminator q_ψ."""
    disc_feature_dim: int = 128
    """Width of q_ψ's own encoder (its projection of the frozen features, or its conv encoder)."""


def diayn_reward(disc_logits: torch.Tensor, skill: torch.Tensor, num_skills: int) -> torch.Tensor:
    """``log q(z | s) − log p(z)`` with p(z) uniform over ``num_skills``:
    ``disc_logits (..., K)``, ``skill (...)`` int64 -> ``(...)``."""
    logq = F.log_softmax(disc_logits, dim=-1).gather(-1, skill.unsqueeze(-1)).squeeze(-1)
    return logq + math.log(num_skills)  # − log p(z) = + log K


class Discriminator(nn.Module):
    """q_ψ(z | s): an encoder of its own, then K logits. ``perception="features"``: a projection
    Linear(FEATURE_DIM, feature_dim) + ReLU of the frozen features ``(N, FEATURE_DIM)``;
    ``"pixels"``: a conv encoder of ``(N, 3, H, W)`` images (so the skills' encoder is shaped by
    RL alone). :meth:`encode_obs` turns an observation array into what ``forward`` reads."""

    def __init__(self, num_skills: int, image_size: int = 64, feature_dim: int = 128, perception: str = "features"):
        super().__init__()
        self.perception = check_perception(perception)
        if perception == "features":
            self.encoder = nn.Sequential(nn.Linear(FEATURE_DIM, feature_dim), nn.ReLU())
        else:
            self.encoder = ConvEncoder(image_size, image_size, feature_dim)
        self.head = nn.Linear(feature_dim, num_skills)

    @property
    def obs_key(self) -> str:
        return "features" if self.perception == "features" else "rgb"

    def encode_obs(self, views) -> torch.Tensor:
        """``(N, FEATURE_DIM)`` float32 features, or ``(N, H, W, 3)`` uint8 images -> ``forward``'s input."""
        if self.perception == "features":
            return torch.as_tensor(views, dtype=torch.float32)
        return images_to_tensor(views)

    def forward(self, views: torch.Tensor) -> torch.Tensor:
        return self.head(self.encoder(views))


class SkillCritic(nn.Module):
    """V(s, z) on the policy's encoder features and a one-hot skill."""

    def __init__(self, feature_dim: int, num_skills: int, hidden: int = 64):
        super().__init__()
        self.num_skills = num_skills
        self.net = nn.Sequential(nn.Linear(feature_dim + num_skills, hidden), nn.ReLU(), nn.Linear(hidden, 1))

    def forward(self, x: torch.Tensor, skill: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat([x, F.one_hot(skill, self.num_skills).float()], dim=-1)).squeeze(-1)


def pretrain_diayn(config: DIAYNConfig, run_dir=None, log=None) -> tuple[dict, dict]:
    """Learn the K sub-policies as DIAYN skills (module docstring). Returns ``(θ state dict, summary)``."""
    _, gen = seeded(config.seed, STREAM_PRETRAIN)
    K, B, T = config.num_options, config.num_envs, config.a2c.rollout_steps
    policy = make_hierarchical(config, "image", None, gen)
    env = BatchedImageGoalEnv(config.scenes, **env_kwargs(config))
    env.set_task(None)  # random poses; the goal image is ignored
    encoder, subs = policy.theta["encoder"], policy.theta["subpolicies"]
    critic = SkillCritic(encoder.feature_dim, K)
    disc = Discriminator(K, config.image_size, config.disc_feature_dim, perception=config.perception)
    key = encoder.obs_key  # "features" or "rgb": what the policy and q_ψ read
    opt = make_adam([{"params": policy.shared_parameters(), "lr": config.shared_lr},
                            {"params": critic.parameters(), "lr": config.master_lr}])
    disc_opt = make_adam(disc.parameters(), lr=config.disc_lr)
    ckpt = LoopCheckpoints(run_dir, "diayn", config)
    objects = {"theta": policy.theta, "critic": critic, "disc": disc, "optimizer": opt, "disc_optimizer": disc_opt}
    done, _ = ckpt.restore(objects)

    obs = env.reset()
    skill = torch.randint(0, K, (B,), generator=gen)
    rewards, accs, frames, t0 = [], [], 0, time.perf_counter()
    for u in range(done, config.updates):
        _, g = seeded(config.seed, STREAM_PRETRAIN, u)
        views, skills, logps, ents, values, dones = [], [], [], [], [], []
        # ALGO LOGIC: roll out skill z_b in env b for T steps
        for _ in range(T):
            x = encoder.encode(obs_array(obs, key))
            logits = subs.selected(x, skill)  # (B, 5): θ_z's moves
            move = categorical_sample(logits, g)
            lp, ent = categorical_logp_entropy(logits, move)
            views.append(obs[key])
            skills.append(skill)
            logps.append(lp)
            ents.append(ent)
            values.append(critic(x, skill))
            obs, _, terminated, truncated, _ = env.step(move.numpy())
            done_t = torch.from_numpy(terminated | truncated)
            dones.append(done_t)
            skill = torch.where(done_t, torch.randint(0, K, (B,), generator=g), skill)  # z ~ p(z) per episode
        views.append(obs[key])
        done_tb = torch.stack(dones)  # (T, B)
        skill_tb = torch.stack(skills)
        # s_{t+1} where it belongs to the same episode, else s_t
        seen = np.stack(views)  # (T+1, B, ...): features (D,) or images (H, W, 3)
        cut = done_tb.numpy().reshape(T, B, *([1] * (seen.ndim - 2)))
        nxt = np.where(cut, seen[:-1], seen[1:])
        disc_logits = disc(disc.encode_obs(nxt.reshape(-1, *nxt.shape[2:]))).view(T, B, K)
        reward = diayn_reward(disc_logits.detach(), skill_tb, K)  # r_t = log q(z|s_{t+1}) − log p(z)
        with torch.no_grad():
            bootstrap = critic(encoder.encode(obs[key]), skill)
        value = torch.stack(values)
        adv = gae(reward, value, done_tb, bootstrap, config.a2c.gamma, config.a2c.gae_lambda)
        returns = adv + value.detach()
        loss = (-(torch.stack(logps) * adv).mean() - config.a2c.entropy_coef * torch.stack(ents).mean()
                + config.a2c.value_coef * 0.5 * ((returns - value) ** 2).mean())
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(policy.shared_parameters() + list(critic.parameters()),
                                       config.a2c.max_grad_norm)
        opt.step()
        # q_ψ: cross-entropy of the skill from the state
        disc_loss = F.cross_entropy(disc_logits.reshape(-1, K), skill_tb.reshape(-1))
        disc_opt.zero_grad(set_to_none=True)
        disc_loss.backward()
        disc_opt.step()
        rewards.append(float(reward.mean()))
        accs.append(float((disc_logits.argmax(-1) == skill_tb).float().mean()))
        frames += T * B
        if log is not None:
            log({"update": u, "diayn/reward": rewards[-1], "diayn/disc_accuracy": accs[-1],
                 "losses/discriminator": float(disc_loss.detach())})
        if (u + 1) % config.checkpoint_every == 0 or u + 1 == config.updates:
            ckpt.save(objects, u + 1)
    tail = max(1, len(accs) // 5)
    summary = {"frames": frames, "updates": config.updates, "wall_s": round(time.perf_counter() - t0, 2),
               "diayn/reward_final": float(np.mean(rewards[-tail:])) if rewards else None,
               "diayn/disc_accuracy_final": float(np.mean(accs[-tail:])) if accs else None,
               "diayn/chance_accuracy": 1.0 / K}
    return policy.theta.state_dict(), summary
