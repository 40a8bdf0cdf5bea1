"""DIAYN ("Diversity is all you need", Eysenbach et al. 2019) combined with first-order MAML, as
the paper's DIAYN baseline (Section 4.1: "they then combine the unsupervised skill acquisition
(via DIAYN) with MAML", i.e. Gupta et al. 2018's unsupervised meta-RL), then fine-tuned at
meta-test (a new master, θ trained at A3C's learning rate; ``experiments.registry``).

The pre-training budget (``config.updates`` A2C updates of T × B frames) is split in two phases:

1. **Skills** (``updates − fomaml_tasks × (inner_steps + 1)`` updates). The K sub-policies
   θ_1..θ_K of the hierarchical policy are learned as K skills on the meta-training scenes.
   Per episode a skill z ~ p(z) = Uniform(K) is drawn and sub-policy θ_z acts for the whole
   episode (the five movement actions; skills never issue Done, so an episode is the 50-step
   training cap). A discriminator q_ψ(z | s) learns to tell the skill from the state it
   reaches, and the skill is rewarded by how well it can::

       r_t = log q_ψ(z | s_{t+1}) − log p(z)                      (DIAYN's pseudo-reward)

   (at an episode's last step, whose successor is gone with the autoreset, s_t stands in for
   s_{t+1}). The skills are trained by A2C with a skill-conditioned critic V(s, z) on the policy's
   encoder features (discarded after pre-training), q_ψ by cross-entropy on the rollout's states.
   DIAYN's maximum-entropy term is the A2C entropy bonus.
2. **First-order MAML over the skills' tasks** (``fomaml_tasks`` tasks, by default half the
   budget). Task z's reward is r_t above with q_ψ frozen; the whole hierarchical policy (master φ
   reading a constant zero goal, as ICM's, and θ) is the meta-learner, the goal of the task
   known only through its reward. Per task (:func:`fomaml_task`)::

       θ̃ ← θ;  repeat inner_steps:  θ̃ ← θ̃ − α ∇ L_z(θ̃)          (plain SGD, α = inner_lr)
       g ← ∇_θ̃ L_z(θ̃) on the next rollout                           (first order: no second
       θ ← Adam(θ, g)   (φ at master_lr, θ at shared_lr)              derivative through α)

   with L_z the A2C loss of one rollout (T × B frames) of the whole policy on task z; the task's
   episodes start afresh at its first rollout and run on through the next ones. Each task costs
   ``(inner_steps + 1)`` updates of the budget, so every frame of pre-training is counted as for
   any other method. The inner step is Finn et al.'s α = 0.1, untuned (one setting for all,
   ``experiments.methods.TUNING``). How far it moves θ̃ is logged (``fomaml/theta_shift``): in a
   job of 102,400 pre-training frames on 2026-12-16 (the committed encoder; q_ψ at 42% accuracy
   against a chance of 14%) one inner step moved θ̃ by about 1.4% of ‖θ‖, and the rollout after it
   earned a mean r_t of −0.15 against −0.58 before it (the two rollouts are consecutive, so part
   of that gap is the episodes' age); with a random-weight encoder (q_ψ near chance, rewards near
   0) the step was only 2e-5 of ‖θ‖.

q_ψ reads the state as the policy does (``config.perception``): with "features" the frozen
pretrained features through a projection of its own (Linear + ReLU, then K logits); with "pixels"
the image through a conv encoder of its own (so the skills' encoder is shaped by RL alone). Log
fields: ``diayn/reward`` (mean r_t), ``diayn/disc_accuracy`` (how often argmax q_ψ(·|s) = z;
chance is 1/K); in phase 2 ``fomaml/inner_reward`` and ``fomaml/outer_reward`` (mean r_t before
and after the inner steps), ``fomaml/theta_shift`` (‖θ̃ − θ‖ / ‖θ‖ after the inner steps).

======================  ==================  ==========================================
tensor                  shape               meaning
======================  ==================  ==========================================
``skill``               (T, B) int64        z of the episode each step belongs to
``disc_logits``         (T, B, K)           q_ψ(· | s_{t+1}) before the softmax
``reward``              (T, B)              r_t above
======================  ==================  ==========================================
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import ClassVar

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
from ultra_lite.algos.a2c import Runner, a2c_loss, apply_gradients, collect_rollout, gae, make_adam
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
from ultra_lite.algos.icm import GoalFreeRecorder
from ultra_lite.configs import LEARNING_RATE, Range, at_least
from ultra_lite.perception.modes import observation_mode
from ultra_lite.runs import seeded


@dataclass
class DIAYNConfig(PretrainConfig):
    RANGES: ClassVar[dict] = {"disc_lr": LEARNING_RATE, "disc_feature_dim": at_least(1, 4096), "fomaml_fraction": Range(0, 1, open_high=True, what="a share of the updates"),
                              "inner_steps": at_least(1, 100), "inner_lr": LEARNING_RATE}
    """The range of each numeric field beyond ``PretrainConfig``'s (``configs.Range``)."""

    disc_lr: float = 3e-4
    """Adam step of the discriminator q_ψ."""
    disc_feature_dim: int = 128
    """Width of q_ψ's own encoder (its projection of the frozen features, or its conv encoder)."""
    fomaml_fraction: float = 0.5
    """Share of the pre-training updates spent on first-order MAML over the skills' tasks
    (module docstring, phase 2); 0 = DIAYN's skills alone."""
    inner_steps: int = 1
    """SGD steps of the inner loop per task (Finn et al. 2017's RL experiments: one)."""
    inner_lr: float = 0.1
    """α, the inner loop's plain SGD step (Finn et al. 2017's 0.1 for policy-gradient RL)."""

    @property
    def fomaml_tasks(self) -> int:
        """Phase 2's tasks: ``fomaml_fraction`` of the updates, in whole tasks of ``inner_steps + 1``."""
        return int(self.updates * self.fomaml_fraction) // (self.inner_steps + 1)

    @property
    def skill_updates(self) -> int:
        """Phase 1's updates: the rest of the budget (so that both phases use exactly ``updates``)."""
        return self.updates - self.fomaml_tasks * (self.inner_steps + 1)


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
        return observation_mode(self.perception)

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


def next_views(views: np.ndarray, dones: np.ndarray) -> np.ndarray:
    """s_{t+1} of every step where it belongs to the same episode, else s_t (module docstring):
    ``views (T+1, B, ...)`` (features ``(D,)`` or images ``(H, W, 3)``), ``dones (T, B)`` -> ``(T, B, ...)``."""
    T, B = dones.shape
    cut = np.asarray(dones).reshape(T, B, *([1] * (views.ndim - 2)))
    return np.where(cut, views[:-1], views[1:])


def skill_reward(disc: Discriminator, views: np.ndarray, dones: np.ndarray, skill: torch.Tensor,
                 num_skills: int) -> tuple[torch.Tensor, torch.Tensor]:
    """``(r_t (T, B) without graph, q_ψ's logits (T, B, K) with graph)`` of a rollout's states."""
    T, B = dones.shape
    nxt = next_views(views, dones)
    logits = disc(disc.encode_obs(nxt.reshape(-1, *nxt.shape[2:]))).view(T, B, num_skills)
    return diayn_reward(logits.detach(), skill, num_skills), logits


def _clipped(grads, params, max_norm: float) -> list:
    """``grads`` (None where a parameter got none: zeros), scaled down to total norm ``max_norm``."""
    grads = [torch.zeros_like(p) if g is None else g for g, p in zip(grads, params)]
    norm = torch.linalg.vector_norm(torch.stack([torch.linalg.vector_norm(g) for g in grads]))
    scale = min(1.0, max_norm / (float(norm) + 1e-6))
    return [g * scale for g in grads]


def _task_loss(policy, runner, env: GoalFreeRecorder, disc: Discriminator, skill: int, config: DIAYNConfig,
               generator: torch.Generator) -> tuple[torch.Tensor, float]:
    """The A2C loss of one rollout of the whole policy on skill ``skill``'s task (reward r_t of
    the frozen q_ψ) and the rollout's mean reward."""
    K = config.num_options
    rollout = collect_rollout(runner, policy, config.a2c.rollout_steps, generator)
    views, _, dones = env.take()
    with torch.no_grad():
        reward, _ = skill_reward(disc, views, dones, torch.full(dones.shape, skill, dtype=torch.long), K)
    rollout = dataclasses.replace(rollout, reward=reward)
    loss, _ = a2c_loss(rollout, config.a2c, K)
    return loss, float(reward.mean())


def fomaml_task(policy, env: GoalFreeRecorder, disc: Discriminator, skill: int, meta_opt: torch.optim.Optimizer,
                config: DIAYNConfig, generator: torch.Generator) -> dict:
    """One first-order MAML step on skill ``skill``'s task (module docstring, phase 2): θ̃ ← θ,
    ``inner_steps`` plain SGD steps of step ``inner_lr``, then the gradient at θ̃ on the next
    rollout is applied to θ by ``meta_opt``. ``policy``'s weights are θ again on return
    (updated); returns the logged figures."""
    params = [p for p in policy.parameters() if p.requires_grad]
    theta_ids = {id(p) for p in policy.shared_parameters()}
    saved = [p.detach().clone() for p in params]
    runner = Runner.start(env, policy)  # the task's episodes start afresh
    inner_rewards = []
    for _ in range(config.inner_steps):
        loss, r = _task_loss(policy, runner, env, disc, skill, config, generator)
        grads = _clipped(torch.autograd.grad(loss, params, allow_unused=True), params, config.a2c.max_grad_norm)
        with torch.no_grad():
            for p, g in zip(params, grads):
                p.sub_(config.inner_lr * g)  # θ̃ ← θ̃ − α ∇L_z(θ̃)
        inner_rewards.append(r)
    with torch.no_grad():
        moved = sum(float((p - s0).pow(2).sum()) for p, s0 in zip(params, saved) if id(p) in theta_ids)
        size = sum(float(s0.pow(2).sum()) for p, s0 in zip(params, saved) if id(p) in theta_ids)
    loss, outer_reward = _task_loss(policy, runner, env, disc, skill, config, generator)
    grads = torch.autograd.grad(loss, params, allow_unused=True)  # ∇_θ̃ L_z(θ̃): FOMAML's meta-gradient
    with torch.no_grad():
        for p, s0 in zip(params, saved):
            p.copy_(s0)  # back to θ
    meta_opt.zero_grad(set_to_none=True)
    for p, g in zip(params, grads):
        p.grad = g
    torch.nn.utils.clip_grad_norm_(params, config.a2c.max_grad_norm)
    meta_opt.step()  # θ ← θ − Adam(g)
    return {"fomaml/skill": int(skill), "fomaml/inner_reward": float(np.mean(inner_rewards)) if inner_rewards else None,
            "fomaml/outer_reward": outer_reward, "fomaml/theta_shift": math.sqrt(moved / max(size, 1e-12)),
            "losses/fomaml_outer": float(loss.detach())}


def pretrain_diayn(config: DIAYNConfig, run_dir=None, log=None) -> tuple[dict, dict]:
    """DIAYN's skills, then first-order MAML over the skills' tasks (module docstring). Returns
    ``(θ state dict, summary)``."""
    if not 0.0 <= config.fomaml_fraction < 1.0:
        raise ValueError(f"DIAYNConfig.fomaml_fraction={config.fomaml_fraction!r}: expected a share in [0, 1)")
    if config.inner_steps < 1:
        raise ValueError(f"DIAYNConfig.inner_steps={config.inner_steps!r}: expected at least 1")
    _, gen = seeded(config.seed, STREAM_PRETRAIN)
    K, B, T = config.num_options, config.num_envs, config.a2c.rollout_steps
    n_skill, n_tasks = config.skill_updates, config.fomaml_tasks
    policy = make_hierarchical(config, "vector", 1, gen)  # phase 2's master reads a constant zero goal
    env = GoalFreeEnv(config.scenes, **env_kwargs(config))  # random starts; no goal
    encoder, subs = policy.theta["encoder"], policy.theta["subpolicies"]
    critic = SkillCritic(encoder.feature_dim, K)
    disc = Discriminator(K, config.image_size, config.disc_feature_dim, perception=config.perception)
    init_aux_((critic, disc), config.seed)  # seeded weights: no global RNG (baselines.STREAM_AUX_INIT)
    key = encoder.obs_key  # "features" or "rgb": what the policy and q_ψ read
    opt = make_adam([{"params": policy.shared_parameters(), "lr": config.shared_lr},
                     {"params": critic.parameters(), "lr": config.master_lr}])
    disc_opt = make_adam(disc.parameters(), lr=config.disc_lr)
    meta_opt = whole_policy_optimizer(policy, config)
    ckpt = LoopCheckpoints(run_dir, "diayn", config)
    objects = {"policy": policy, "critic": critic, "disc": disc, "optimizer": opt, "disc_optimizer": disc_opt,
               "meta_optimizer": meta_opt}
    done, _ = ckpt.restore(objects)  # progress: skill updates, then FOMAML tasks
    total = n_skill + n_tasks

    def checkpoint(progress: int) -> None:
        if progress % config.checkpoint_every_updates == 0 or progress == total:
            ckpt.save(objects, progress)

    # ---- phase 1: skills
    obs = env.reset()
    skill = torch.randint(0, K, (B,), generator=gen)
    rewards, accs, frames, t0 = [], [], 0, time.perf_counter()
    for u in range(min(done, n_skill), n_skill):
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
        # r_t = log q(z|s_{t+1}) − log p(z), s_{t+1} within the episode (module docstring)
        reward, disc_logits = skill_reward(disc, np.stack(views), done_tb.numpy(), skill_tb, K)
        with torch.no_grad():
            bootstrap = critic(encoder.encode(obs[key]), skill)
        value = torch.stack(values)
        adv = gae(reward, value, done_tb, bootstrap, config.a2c.gamma, config.a2c.gae_lambda)
        returns = adv + value.detach()
        loss = (-(torch.stack(logps) * adv).mean() - config.a2c.entropy_coef * torch.stack(ents).mean()
                + config.a2c.value_coef * 0.5 * ((returns - value) ** 2).mean())
        apply_gradients(loss, opt, policy.shared_parameters() + list(critic.parameters()), config.a2c.max_grad_norm)
        # q_ψ: cross-entropy of the skill from the state
        disc_loss = F.cross_entropy(disc_logits.reshape(-1, K), skill_tb.reshape(-1))
        apply_gradients(disc_loss, disc_opt)
        rewards.append(float(reward.mean()))
        accs.append(float((disc_logits.argmax(-1) == skill_tb).float().mean()))
        frames += T * B
        if log is not None:
            log({"update": u, "diayn/reward": rewards[-1], "diayn/disc_accuracy": accs[-1],
                 "losses/discriminator": float(disc_loss.detach())})
        checkpoint(u + 1)

    # ---- phase 2: first-order MAML over the skills' tasks (q_ψ frozen)
    recorder = GoalFreeRecorder(env, key)
    tasks = []
    for i in range(max(0, done - n_skill), n_tasks):
        trng, g = seeded(config.seed, STREAM_PRETRAIN, n_skill + i)
        z = int(trng.integers(K))  # the task: skill z ~ p(z)
        rec = fomaml_task(policy, recorder, disc, z, meta_opt, config, g)
        tasks.append(rec)
        frames += (config.inner_steps + 1) * T * B
        if log is not None:
            log({"task": i, **rec})
        checkpoint(n_skill + i + 1)

    tail = max(1, len(accs) // 5)
    ttail = tasks[-max(1, len(tasks) // 5):]

    def mean(xs):
        xs = [x for x in xs if x is not None]
        return float(np.mean(xs)) if xs else None

    summary = {"frames": frames, "updates": config.updates, "wall_s": round(time.perf_counter() - t0, 2),
               "skill_updates": n_skill, "fomaml_tasks": n_tasks,
               "diayn/reward_final": float(np.mean(rewards[-tail:])) if rewards else None,
               "diayn/disc_accuracy_final": float(np.mean(accs[-tail:])) if accs else None,
               "diayn/chance_accuracy": 1.0 / K,
               "fomaml/inner_reward_final": mean([t["fomaml/inner_reward"] for t in ttail]),
               "fomaml/outer_reward_final": mean([t["fomaml/outer_reward"] for t in ttail]),
               "fomaml/theta_shift_mean": mean([t["fomaml/theta_shift"] for t in tasks])}
    return policy.theta.state_dict(), summary
