"""The baselines' pre-training loops (Tables 1 and 2), the random policy, and the loop plumbing
(settings, checkpoints) that ``algos.diayn`` and ``algos.icm`` share.

Every loop here reuses the learner's public steps (``collect_rollout``, ``algos.a2c.a2c_update``, the
generator's ``generator_rollout`` / ``generator_update``) and differs from ULTRA only where the
paper says the baseline differs:

=========================  ===================================================================
:func:`pretrain_image_goal`  "A3C + random generator" (``curriculum=False``): image-goal A2C on
                             uniformly random (start, target) pairs, every target an episode of
                             one task, one persistent hierarchical policy trained whole.
                             "A3C + hand-crafted generator" (``curriculum=True``): the same, but
                             the start is drawn at most ``max_distance`` actions from the target,
                             growing linearly from ``start_distance`` to ``final_distance`` over
                             training (Kulhánek et al. 2019's curriculum).
:func:`pretrain_no_meta`     "ULTRA − meta-RL update": ULTRA's adversarial generator and Eq. 3,
                             but its targets are episodes of one task: one persistent policy,
                             φ never re-initialised, φ and θ trained directly (no θ̃, no Reptile).
                             The same W + J updates per task as Algorithm 1.
:class:`RandomPolicy`        "Random": a uniformly random action (Done included) at each step.
=========================  ===================================================================

Perception: ``config.perception`` ("features", the default, or "pixels") picks what every network
of a loop reads and the envs' ``observation`` (as ``MetaTrainConfig.perception``); checkpoints
record it and the frozen encoder's fingerprint, and a resumed loop refuses another's.

Resuming: each loop checkpoints every ``checkpoint_every_updates`` updates (whole tasks for
:func:`pretrain_no_meta`) into ``run_dir/checkpoints/<prefix>_NNNNNN.pt`` and continues from the
last one. Networks, optimizers and the update count are restored; every update's random draws
come from ``seeded(seed, stream, update)``, and the envs restart their episodes on resume.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import ClassVar

import numpy as np
import torch

from ultra_lite.agents.core import default_init_
from ultra_lite.agents.hierarchical import NUM_OPTIONS, OPTION_LEN
from ultra_lite.agents.policies import make_policy, policy_spec_for
from ultra_lite.algos.a2c import (
    NUM_ENVS,
    A2CConfig,
    Episodes,
    Runner,
    a2c_update,
    collect_rollout,
    make_adam,
)
from ultra_lite.algos.task_generator import (
    PolicyHistory,
    diversity_kl,
    generator_rollout,
    generator_update,
    scene_views,
)
from ultra_lite.algos.ultra import MASTER_LR, MetaTrainConfig, make_generator
from ultra_lite.configs import (
    COUNT,
    ENVS_RANGE,
    IMAGE_RANGE,
    LEARNING_RATE,
    NONNEG,
    OPTION_LEN_RANGE,
    OPTIONS_RANGE,
    SEED_RANGE,
    STEPS_RANGE,
    at_least,
    check_config,
    default_of,
)
from ultra_lite.envs.batched import BatchedImageGoalEnv
from ultra_lite.envs.core import START_HORIZON, EpisodeStart
from ultra_lite.envs.metrics import path_length_from_actions
from ultra_lite.envs.tasks import TRAIN_MAX_STEPS
from ultra_lite.perception.modes import observation_mode
from ultra_lite.runs import (
    RunDir,
    config_hash,
    load_checkpoint,
    perception_record,
    save_checkpoint,
    seeded,
)
from ultra_lite.world.lattice import NUM_ACTIONS

STREAM_PRETRAIN = 10
"""Seed stream of the baselines' pre-training updates (``runs.seeded``; Algorithm 1 uses 0-3)."""
STREAM_AUX_INIT = 11
"""Seed stream of the initial weights of a pre-training's own networks beside the policy (DIAYN's
discriminator and skill critic, ICM's models): before commit 557297f they took torch's default init
from the global RNG, so two runs of one seed differed."""


def init_aux_(modules, seed: int) -> None:
    """Draw the weights of ``modules`` (networks beside the policy) from the run's own stream
    :data:`STREAM_AUX_INIT` (``agents.core.default_init_``), never from torch's global RNG."""
    _, gen = seeded(seed, STREAM_AUX_INIT)
    for m in modules:
        default_init_(m, gen)

@dataclass
class PretrainConfig:
    """Settings every pre-training loop shares (the same values as Algorithm 1's, where they apply)."""

    RANGES: ClassVar[dict] = {
        "seed": SEED_RANGE, "updates": COUNT, "num_envs": ENVS_RANGE, "image_size": IMAGE_RANGE,
        "max_episode_steps": STEPS_RANGE, "num_options": OPTIONS_RANGE, "option_len": OPTION_LEN_RANGE,
        "master_lr": LEARNING_RATE, "shared_lr": LEARNING_RATE, "checkpoint_every_updates": COUNT,
        # the subclasses' fields
        "start_distance": COUNT, "final_distance": COUNT, "updates_per_task": COUNT,
        "generator_max_steps": at_least(1, 1000), "generator_lr": LEARNING_RATE, "k": NONNEG, "lam": NONNEG,
        "eta": NONNEG, "history": at_least(1, 64),
        "generator_stop_prior": MetaTrainConfig.RANGES["generator_stop_prior"]}
    """The range of each numeric field, this class's and its subclasses' (``configs.Range``; checked
    by ``--set`` and when built)."""

    def __post_init__(self):
        check_config(self)

    seed: int = 0
    updates: int = 480
    """A2C updates of T × B frames (the pre-training budget)."""
    scenes: str = "meta_train"
    """The 60 meta-training scenes; no object labels are used."""
    num_envs: int = NUM_ENVS
    image_size: int = default_of(MetaTrainConfig, "image_size")
    perception: str = default_of(MetaTrainConfig, "perception")
    """"features" (frozen pretrained features) or "pixels" (conv encoders learned from RGB)."""
    max_episode_steps: int = TRAIN_MAX_STEPS
    num_options: int = NUM_OPTIONS
    """K sub-policies."""
    option_len: int = OPTION_LEN
    """N primitive steps per option."""
    done_init: str = default_of(MetaTrainConfig, "done_init")
    """How the image-goal master's Done head starts (Algorithm 1's: ``MetaTrainConfig.done_init``).
    With the prior's P(Done) = 1/6 at every step the image-goal loops collapsed to an immediate
    Done: +5 was never seen, the critic learnt V ≈ −0.01 × the remaining steps, below a failed
    Done's −0.01, and every Done had a positive advantage. A goal-match Done is saturated near 0
    away from the goal, so that arithmetic has no gradient to push it up with."""
    master_lr: float = MASTER_LR
    """Adam step of the master φ (and of other small heads), one trained over the whole run
    (``algos.ultra.MASTER_LR``)."""
    shared_lr: float = default_of(MetaTrainConfig, "shared_lr")
    """Adam step of θ (the sub-policies, and with pixels the encoder)."""
    checkpoint_every_updates: int = 50
    """A2C updates between checkpoints (a resumed loop restarts at the last one; :func:`pretrain_no_meta`
    checkpoints at the last whole task within each such span)."""
    a2c: A2CConfig = field(default_factory=A2CConfig)


IMAGE_GOAL_DONE_KL = 0.1
"""Weight of the Done prior (``A2CConfig.done_kl_coef``) in the generator rows' image-goal
pre-training. Even with a goal-match Done the random generator's loop collapsed to an immediate
Done between 800 and 1,600 of its 6,400 updates (1.3 frames an episode, success below 0.01 %):
its targets are random locations, almost never reached, so stopping at once is the best return
the step cost allows. The KL to Bernoulli(1/6) holds that off (35.9 frames an episode, success
0.52 % over the 6,400 updates; docs/tuning.md). A decision where the paper is silent; it applies
to these two rows' pre-training only: meta-testing, which every method shares, and Algorithm 1's
loops (ULTRA and "ULTRA − meta-RL update", which do not collapse) keep ``done_kl_coef = 0``."""


def _image_goal_a2c() -> A2CConfig:
    return A2CConfig(done_kl_coef=IMAGE_GOAL_DONE_KL)


@dataclass
class ImageGoalConfig(PretrainConfig):
    """"A3C + random generator" (``pretrain_image_goal``): a new random target every episode."""

    a2c: A2CConfig = field(default_factory=_image_goal_a2c)
    """A2C with the Done prior at :data:`IMAGE_GOAL_DONE_KL`."""


@dataclass
class CurriculumConfig(ImageGoalConfig):
    """The hand-crafted generator's schedule (``pretrain_image_goal(curriculum=True)``)."""

    start_distance: int = 1
    """Largest start-to-target distance (actions) at the first update."""
    final_distance: int = 20
    """... at the last update: about what the adversarial generator's 30-step walks reach."""


@dataclass
class NoMetaConfig(PretrainConfig):
    """``pretrain_no_meta``: Algorithm 1's generator settings, W + J updates per task."""

    updates_per_task: int = default_of(MetaTrainConfig, "warmup_updates") + default_of(MetaTrainConfig,
                                                                                       "joint_updates")
    generator_max_steps: int = default_of(MetaTrainConfig, "generator_max_steps")
    generator_looks: bool = default_of(MetaTrainConfig, "generator_looks")
    generator_stop_at_start: bool = default_of(MetaTrainConfig, "generator_stop_at_start")
    generator_stop_prior: float = default_of(MetaTrainConfig, "generator_stop_prior")
    generator_lr: float = default_of(MetaTrainConfig, "generator_lr")
    k: float = default_of(MetaTrainConfig, "k")
    lam: float = default_of(MetaTrainConfig, "lam")
    eta: float = default_of(MetaTrainConfig, "eta")
    history: int = default_of(MetaTrainConfig, "history")


# --------------------------------------------------------------------------- plumbing


class LoopCheckpoints:
    """Numbered checkpoints of one loop in ``run_dir`` (only the latest is kept); no-ops without
    a ``run_dir``."""

    def __init__(self, run_dir, prefix: str, config):
        self.run = RunDir(run_dir) if run_dir is not None else None
        self.prefix, self.hash = prefix, config_hash(config)
        self.perception = getattr(config, "perception", "features")

    def restore(self, objects: dict) -> tuple[int, dict]:
        """Load the latest checkpoint into ``objects`` (modules, optimizers); returns
        ``(updates_done, extra)`` or ``(0, {})`` when there is none."""
        latest = self.run.latest(self.prefix) if self.run is not None else None
        if latest is None:
            return 0, {}
        state, _ = load_checkpoint(latest, {"kind": self.prefix, **perception_record(self.perception),
                                            "config_hash": self.hash})
        for k, obj in objects.items():
            obj.load_state_dict(state[k])
        return int(state["updates_done"]), state.get("extra", {})

    def save(self, objects: dict, updates_done: int, extra: dict | None = None) -> None:
        if self.run is None:
            return
        old = sorted(self.run.checkpoints.glob(f"{self.prefix}_*.pt")) if self.run.checkpoints.exists() else []
        state = {k: obj.state_dict() for k, obj in objects.items()}
        state.update(updates_done=updates_done, extra=extra or {})
        path = save_checkpoint(self.run.checkpoint(f"{self.prefix}_{updates_done:06d}"), state,
                               {"kind": self.prefix, "config_hash": self.hash, "updates_done": updates_done,
                                **perception_record(self.perception)})
        for p in old:
            if p != path:
                p.unlink(missing_ok=True)
                p.with_suffix(".json").unlink(missing_ok=True)


def make_hierarchical(config: PretrainConfig, goal: str, goal_dim: int | None, generator: torch.Generator):
    """The loop's hierarchical policy (``agents.policies.make_policy``): the config's K, N, image
    size and perception, Algorithm 1's Done prior and sub-policy gain."""
    s = config.image_size
    return make_policy(policy_spec_for("hierarchical", num_options=config.num_options, option_len=config.option_len,
                                       goal=goal, goal_dim=goal_dim, height=s, width=s,
                                       done_prior=default_of(MetaTrainConfig, "done_prior"),
                                       sub_init_gain=default_of(MetaTrainConfig, "sub_init_gain"),
                                       perception=config.perception, done_init=config.done_init), generator)


def env_kwargs(config: PretrainConfig) -> dict:
    """The batched envs' settings of a loop: its B, seed, cap, image size and observation mode."""
    return dict(num_envs=config.num_envs, seed=config.seed, max_steps=config.max_episode_steps,
                width=config.image_size, height=config.image_size, observation=observation_mode(config.perception))


def whole_policy_optimizer(policy, config: PretrainConfig) -> torch.optim.Optimizer:
    """Adam over φ (``master_lr``) and θ (``shared_lr``): a policy trained whole."""
    return make_adam([{"params": policy.master_parameters(), "lr": config.master_lr},
                             {"params": policy.shared_parameters(), "lr": config.shared_lr}])


def summary_of(episodes: Episodes, frames: int, t0: float, **extra) -> dict:
    return {"frames": frames, "episodes": episodes.count, "success_rate": episodes.success_rate(),
            "mean_return": float(np.mean(episodes.ret)) if episodes.ret else 0.0,
            "wall_s": round(time.perf_counter() - t0, 2), **extra}


# --------------------------------------------------------------------------- Random


class RandomPolicy:
    """The "Random" row: a uniformly random action of the six (Done included) at every step.
    Implements the ``act`` interface the evaluation loop uses (``out.action``)."""

    train_shared = False

    def initial_state(self, batch_size: int):
        return batch_size

    def act(self, obs: dict, state, first: torch.Tensor, generator: torch.Generator):
        action = torch.randint(0, NUM_ACTIONS, (len(first),), generator=generator)
        return SimpleNamespace(action=action), state


# --------------------------------------------------------------------------- A3C + generators


class CurriculumImageGoalEnv(BatchedImageGoalEnv):
    """Image-goal episodes whose start is at most ``max_distance`` actions from the target (the
    hand-crafted generator): a uniformly random target, then a start drawn uniformly among the
    poses (horizon 0) 1..``max_distance`` actions away."""

    def __init__(self, *args, max_distance: int = 1, **kwargs):
        super().__init__(*args, **kwargs)
        self.max_distance = max_distance

    def _next_start(self, k: int) -> EpisodeStart:
        s = int(self.rng.integers(len(self.table.scene_ids)))
        rt = self.table.runtimes[s]
        level = rt.graph.poses_at_horizon(START_HORIZON)
        target = int(level[self.rng.integers(len(level))])
        g_target = int(self.table.to_global(s, target))
        # Only the poses within max_distance matter: a search stopped there (the full one per
        # target, cached, was most of this loop's time) gives the same choice
        mask = self.goals.goal_mask(g_target)
        dist = rt.graph.distance_to(mask, max_steps=self.max_distance)
        d = dist[level]
        ok = level[(d >= 1) & (d <= self.max_distance)]
        if not ok.size:  # nothing so close: any start that reaches the target
            dist = rt.graph.distance_to(mask)
            d = dist[level]
            ok = level[d >= 1]
        start = int(ok[self.rng.integers(len(ok))])
        ep = EpisodeStart(s, int(self.table.to_global(s, start)), path_length_from_actions(int(dist[start])),
                          rt.graph.pose_tuple(target), target_pose=g_target)
        for key, view in self.table.observe(g_target, "goal_").items():
            self._goal[key][k] = view
        return ep


class GoalFreeEnv(BatchedImageGoalEnv):
    """Episodes for the goal-free pre-training loops (DIAYN, Curiosity): a uniformly random scene
    and start pose (horizon 0), and no target. The image-goal env's random task (``set_task(None)``)
    searches the shortest paths to a random target at every reset to know the episode's L, which
    these loops never read: on features, with episodes of a few steps, that search was about 70% of
    an ICM update (cProfile of ``pretrain_icm``, 2026-12-16). Here the goal view is the start's own
    and L is 1; the env's reward (a Done "succeeds" at once) is replaced by each loop's own."""

    def _next_start(self, k: int) -> EpisodeStart:
        s = int(self.rng.integers(len(self.table.scene_ids)))
        rt = self.table.runtimes[s]
        level = rt.graph.poses_at_horizon(START_HORIZON)
        local = int(level[self.rng.integers(len(level))])
        g = int(self.table.to_global(s, local))
        for key, view in self.table.observe(g, "goal_").items():
            self._goal[key][k] = view
        return EpisodeStart(s, g, 1, rt.graph.pose_tuple(local), target_pose=g)


def curriculum_distance(update: int, config: CurriculumConfig) -> int:
    """The hand-crafted schedule: linear from ``start_distance`` to ``final_distance``."""
    frac = update / max(1, config.updates - 1)
    return int(round(config.start_distance + frac * (config.final_distance - config.start_distance)))


def pretrain_image_goal(config: ImageGoalConfig, curriculum: bool = False, run_dir=None) -> tuple[dict, dict]:
    """"A3C + random generator" / "A3C + hand-crafted generator" pre-training (module docstring).
    Returns ``(θ state dict, summary)``."""
    _, gen = seeded(config.seed, STREAM_PRETRAIN)
    kw = env_kwargs(config)
    env = CurriculumImageGoalEnv(config.scenes, **kw) if curriculum else BatchedImageGoalEnv(config.scenes, **kw)
    env.set_task(None)  # a new random target every episode: all targets are episodes of one task
    env.path_lengths = False  # nothing here reads an episode's L (summary_of: success and return only)
    policy = make_hierarchical(config, "image", None, gen)
    opt = whole_policy_optimizer(policy, config)
    ckpt = LoopCheckpoints(run_dir, "curriculum" if curriculum else "random_gen", config)
    objects = {"policy": policy, "optimizer": opt}
    done, _ = ckpt.restore(objects)
    runner = Runner.start(env, policy)
    episodes, frames, t0 = Episodes(), 0, time.perf_counter()
    for u in range(done, config.updates):
        if curriculum:
            env.max_distance = curriculum_distance(u, config)
        _, g = seeded(config.seed, STREAM_PRETRAIN, u)
        rollout = collect_rollout(runner, policy, config.a2c.rollout_steps, g)
        a2c_update(policy, opt, rollout, config.a2c)
        episodes.extend(rollout.episodes)
        frames += rollout.num_frames
        if (u + 1) % config.checkpoint_every_updates == 0 or u + 1 == config.updates:
            ckpt.save(objects, u + 1)
    return policy.theta.state_dict(), summary_of(episodes, frames, t0, updates=config.updates,
                                                  final_distance=getattr(env, "max_distance", None))


def pretrain_random_gen(config: ImageGoalConfig, run_dir=None, log=None) -> tuple[dict, dict]:
    """"A3C + random generator" (``experiments.registry.Pretraining``'s signature; ``log`` unused)."""
    return pretrain_image_goal(config, curriculum=False, run_dir=run_dir)


def pretrain_handcrafted(config: CurriculumConfig, run_dir=None, log=None) -> tuple[dict, dict]:
    """"A3C + hand-crafted generator" (``experiments.registry.Pretraining``'s signature; ``log`` unused)."""
    return pretrain_image_goal(config, curriculum=True, run_dir=run_dir)


# --------------------------------------------------------------------------- ULTRA − meta-RL update


def pretrain_no_meta(config: NoMetaConfig, run_dir=None, log=None) -> tuple[dict, dict]:
    """"ULTRA − meta-RL update" pre-training (module docstring). ``config.updates`` is rounded
    down to whole tasks of ``updates_per_task``. Returns ``(θ state dict, summary)``."""
    rng, gen = seeded(config.seed, STREAM_PRETRAIN)
    env = BatchedImageGoalEnv(config.scenes, **env_kwargs(config))
    policy = make_hierarchical(config, "image", None, gen)
    opt = whole_policy_optimizer(policy, config)
    mu = make_generator(config, gen)
    mu_opt = make_adam(mu.parameters(), lr=config.generator_lr)
    history = PolicyHistory(config.history)
    # One fixed start per scene, as Algorithm 1's default (e_i.start_state).
    starts = []
    for rt in env.table.runtimes:
        level = rt.graph.poses_at_horizon(START_HORIZON)
        starts.append(int(level[rng.integers(len(level))]))
    ckpt = LoopCheckpoints(run_dir, "no_meta", config)
    objects = {"policy": policy, "optimizer": opt, "mu": mu, "mu_optimizer": mu_opt}
    num_tasks = max(1, config.updates // config.updates_per_task)
    every_tasks = max(1, config.checkpoint_every_updates // config.updates_per_task)
    done, extra = ckpt.restore(objects)
    if extra.get("history"):
        history.load_state_dicts(mu, extra["history"])
    episodes, frames, t0, steps = Episodes(), 0, time.perf_counter(), []
    for i in range(done, num_tasks):
        trng, g = seeded(config.seed, STREAM_PRETRAIN, i)
        s = int(trng.integers(len(env.table.scene_ids)))
        walk = generator_rollout(mu, env.table.runtimes[s], starts[s], g,
                                 views=scene_views(env.table, s, config.perception), looks=config.generator_looks,
                                 stop_at_start=config.generator_stop_at_start)
        env.set_task(walk.task)
        runner = Runner.start(env, policy)  # every env starts the new task; φ is *not* re-initialised
        task_eps = Episodes()
        for _ in range(config.updates_per_task):
            rollout = collect_rollout(runner, policy, config.a2c.rollout_steps, g)
            a2c_update(policy, opt, rollout, config.a2c)  # φ and θ directly, no θ̃, no Reptile
            task_eps.extend(rollout.episodes)
            frames += rollout.num_frames
        r = task_eps.success_rate()
        kl = diversity_kl(mu, history, walk.images, walk.step_frac, walk.allowed)
        generator_update(mu, mu_opt, walk, kl, r, config.k, config.lam, config.eta)  # Eq. 3
        history.append(mu)
        episodes.extend(task_eps)
        steps.append(walk.num_steps)
        if (i + 1) % every_tasks == 0 or i + 1 == num_tasks:
            ckpt.save(objects, i + 1, {"history": history.state_dicts()})
    return policy.theta.state_dict(), summary_of(episodes, frames, t0, tasks=num_tasks,
                                                  mean_generator_steps=float(np.mean(steps)) if steps else None)
