"""Meta-testing (Section 3.6): freeze θ, train a new master on object-goal navigation, evaluate.

* :func:`train_master` — θ (the sub-policies; with pixels also the conv encoder) frozen; a fresh master φ whose goal is the
  target's word vector, trained with A2C on the 20 training scenes; every ``eval_every``
  updates it is validated on the fixed validation episodes and the best checkpoint is kept.
* :func:`evaluate` — runs a policy on the fixed episodes of a split, once each, and returns
  per-episode records plus the paper's summary (Success and SPL in percent, all and L >= 5)
  and the same per room category.

The envs observe what the policy's perception reads (``policy.perception``: the frozen features,
or RGB for a pixels policy), and the env's true state only for a policy that reads it
(:func:`reads_true_state`: the hand-written skills of ``agents.skills``; every other policy's
envs are made without it). Policy checkpoints record the perception and the frozen encoder's
fingerprint, and :func:`load_policy` refuses one made on other features.

Evaluation samples actions from the policy (seeded by the run's seed), as training does and as
SAVN's evaluation does.

Per-episode record (``evaluate(...)["records"]``):

==============  ==========================================================================
``scene``       scene id; ``category`` its room category; ``target`` the class
``L``           shortest path in poses, start included (``envs.metrics``)
``steps``       actions taken, Done included
``success``     Done while the target was visible; ``spl`` S·L/max(steps, L)
``poses``       ``[[x, y, heading, horizon], ...]`` start included (steps + 1 entries)
``actions``     the primitive actions (``Action`` values)
``options``     the sub-policy in control at each step (-1 for a flat policy)
==============  ==========================================================================
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np
import torch
from tqdm.auto import tqdm

from ultra_lite.agents.policies import make_policy, policy_spec
from ultra_lite.algos.a2c import (
    NUM_ENVS,
    A2CConfig,
    Episodes,
    Runner,
    a2c_update,
    collect_rollout,
    make_adam,
)
from ultra_lite.algos.ultra import MASTER_LR, MetaTrainConfig
from ultra_lite.configs import (
    COUNT,
    ENVS_RANGE,
    IMAGE_RANGE,
    LEARNING_RATE,
    NONNEG,
    SEED_RANGE,
    at_least,
    check_config,
    default_of,
)
from ultra_lite.envs.batched import BatchedObjectGoalEnv
from ultra_lite.envs.metrics import spl_term, summarize, summarize_by
from ultra_lite.envs.scene_cache import word_vectors
from ultra_lite.envs.tasks import EVAL_MAX_STEPS, TRAIN_MAX_STEPS, ObjectGoalEpisode, load_episodes
from ultra_lite.perception.modes import PERCEPTIONS, observation_mode
from ultra_lite.provenance import setup_torch
from ultra_lite.runs import (
    STREAM_EVAL,
    STREAM_TRANSFER,
    CheckpointError,
    RunDir,
    config_hash,
    load_checkpoint,
    load_state,
    perception_record,
    save_checkpoint,
    seeded,
)

# --------------------------------------------------------------------------- config


@dataclass
class TransferConfig:
    """Meta-testing (Section 3.6): θ frozen, a new master with the word vector as goal."""

    CHOICES: ClassVar[dict] = {"perception": PERCEPTIONS, "select_metric": ("success_all", "spl_all")}
    """The values a field may take (checked by ``configs.override``)."""
    RANGES: ClassVar[dict] = {
        "seed": SEED_RANGE, "num_envs": ENVS_RANGE, "updates": COUNT, "master_lr": LEARNING_RATE,
        "shared_lr": LEARNING_RATE, "eval_every": COUNT, "val_episodes": at_least(0, what="0 = all"),
        "eval_envs": ENVS_RANGE, "image_size": IMAGE_RANGE, "curve_points": NONNEG, "curve_tasks": COUNT}
    """The range of each numeric field (``configs.Range``; checked by ``--set`` and when built)."""

    def __post_init__(self):
        check_config(self)

    seed: int = 0
    """Seeds the new master, the envs and the sampling."""
    scenes: str | list = "train"
    """Training split (20 scenes, object goal), or a list of scene ids."""
    num_envs: int = NUM_ENVS
    """B envs."""
    updates: int = 300
    """A2C updates of the master (each (T, B) frames)."""
    master_lr: float = MASTER_LR
    """Adam step of the new master, one trained over the whole run (``algos.ultra.MASTER_LR``; not
    Algorithm 1's step for a fresh master of 16 updates, ``MetaTrainConfig.master_lr``)."""
    shared_lr: float = default_of(MetaTrainConfig, "shared_lr")
    """Adam step of θ when it is not frozen (fine-tuned and from-scratch baselines):
    meta-training's θ̃ step (``MetaTrainConfig.shared_lr``)."""
    freeze_shared: bool = True
    """Freeze θ (the paper's meta-testing). False fine-tunes everything (the A3C-style baselines)."""
    eval_every: int = 50
    """Updates between validations (the best validation checkpoint is kept)."""
    val_episodes: int = 0
    """Validation episodes used per check (0 = all; a fixed, evenly spaced subset otherwise)."""
    select_metric: str = "spl_all"
    """Validation figure that picks the checkpoint ("success_all" or "spl_all")."""
    eval_envs: int = 32
    """Envs stepping the fixed evaluation episodes."""
    image_size: int = default_of(MetaTrainConfig, "image_size")
    """Camera resolution (the policy's encoder must match it)."""
    perception: str = "features"
    """"features" or "pixels" (``MetaTrainConfig.perception``); the policy trained must have it."""
    curve_points: int = 0
    """Figure 3: evaluations of the curve over meta-testing, plus one before the first update (0 = no curve)."""
    curve_tasks: int = 10
    """Figure 3: fixed evaluation tasks (the first validation episodes, evenly spaced) the curve averages over."""
    a2c: A2CConfig = field(default_factory=A2CConfig)
    """Actor-critic settings."""



# --------------------------------------------------------------------------- policies from specs


def build_policy(spec: dict, generator: torch.Generator | None = None):
    """A policy of the architecture ``spec`` describes (``agents.policies.make_policy``; weights to
    be loaded). Specs before commit 7d68bf0 without a perception were all conv encoders."""
    spec = {"perception": "pixels", **spec}
    try:
        return make_policy(spec, generator)
    except ValueError as e:
        raise CheckpointError(str(e)) from None


def save_policy(path, policy, meta: dict | None = None) -> Path:
    """A policy checkpoint: its whole state dict + ``policy_spec`` in the sidecar."""
    return save_checkpoint(path, {"policy": policy.state_dict()},
                           {"kind": "policy", "policy_spec": policy_spec(policy), **(meta or {}),
                            **perception_record(policy.perception)})


def load_committed_theta(policy, results_dir: Path) -> Path | None:
    """Load the committed ULTRA θ (seed 0) found under ``results_dir`` into ``policy.theta`` if
    there is one that fits this policy; returns its path, or None (saying why when one is there
    but does not fit, e.g. a θ with its own pixel encoder from before commit 7d68bf0)."""
    from ultra_lite.world.scene import DATA_DIR

    for path in sorted(Path(results_dir).glob("**/ultra__seed0/**/pretrain_final.pt")):
        state, _ = load_checkpoint(path, {"kind": "pretrain"})
        try:
            policy.theta.load_state_dict(state["theta"])
        except RuntimeError:  # another perception
            shown = path.relative_to(DATA_DIR) if path.is_relative_to(DATA_DIR) else path
            print(f"{shown} holds a θ of another perception than this policy's "
                  f"({policy.perception!r}): the committed results predate the frozen encoder")
            return None
        return path
    return None


def load_policy(path):
    """Rebuild and load a policy saved by :func:`save_policy` -> ``(policy, sidecar)``. A features
    policy made on another frozen encoder's features is refused (``CheckpointError``)."""
    _, side = load_checkpoint(path, {"kind": "policy"})
    spec = side.get("policy_spec")
    if not isinstance(spec, dict):
        raise CheckpointError(f"{path}: its sidecar's policy_spec is {spec!r}, not a policy's spec")
    perception = side.get("perception", spec.get("perception", "pixels"))
    if perception not in ("features", "pixels"):
        raise CheckpointError(f"{path}: its sidecar's perception is {perception!r}, expected 'features' or 'pixels'")
    state, meta = load_checkpoint(path, {"kind": "policy", **perception_record(perception)})
    try:
        policy = build_policy(meta["policy_spec"])
    except CheckpointError as e:
        raise CheckpointError(f"{path}: its sidecar's {e}") from None
    if not isinstance(state, dict) or "policy" not in state:
        raise CheckpointError(f"{path}: holds no 'policy' state")
    load_state(policy, state["policy"], "the policy", path)
    return policy, meta


# --------------------------------------------------------------------------- evaluation


def reads_true_state(policy) -> bool:
    """Whether ``policy`` reads the env's true state (``policy.privileged``: the hand-written
    skills' policy), so that its envs must be made with ``privileged=True``. False for every
    learner."""
    return bool(getattr(policy, "privileged", False))


def _public_pose(env, g: int) -> list:
    rt = env.table.runtimes[env.table.scene_of[g]]
    x, y, heading, horizon = rt.graph.pose_tuple(int(env.table.local_of[g]))
    return [float(x), float(y), int(heading), int(horizon)]


def fixed_subset(episodes: list, n: int) -> list:
    """``n`` evenly spaced episodes (all when ``n`` is 0 or too large): the same for every method."""
    if n <= 0 or n >= len(episodes):
        return list(episodes)
    idx = np.linspace(0, len(episodes) - 1, n).round().astype(int)
    return [episodes[i] for i in idx]


@torch.no_grad()
def evaluate(policy, split: str | list[ObjectGoalEpisode] = "val", *, num_envs: int = 32, seed: int = 0,
             limit: int = 0, max_steps: int = EVAL_MAX_STEPS, image_size: int = 64, trace: bool = True,
             progress: bool = False) -> dict:
    """Run every fixed episode of ``split`` once -> ``{"records", "summary", "by_category"}``.

    ``limit > 0`` keeps an evenly spaced subset of that many episodes (:func:`fixed_subset`).
    The policy must take word-vector goals (``policy.goal == "vector"``), or be the Random
    policy. ``trace=False`` leaves ``poses``, ``actions`` and ``options`` out of the records
    (the sweep's result files keep only the figures). Actions are sampled from a generator
    seeded by ``(seed, STREAM_EVAL)``: the same policy and seed give the same records.
    """
    episodes = load_episodes(split) if isinstance(split, str) else list(split)
    episodes = fixed_subset(episodes, limit)
    if not episodes:
        raise ValueError("evaluate: no episodes to run (split or limit is empty)")
    _, gen = seeded(seed, STREAM_EVAL)
    was_training = getattr(policy, "train_shared", False)
    policy.train_shared = False
    env = BatchedObjectGoalEnv(num_envs=min(num_envs, len(episodes)), seed=seed, max_steps=max_steps,
                               episodes=episodes, width=image_size, height=image_size,
                               observation=observation_mode(getattr(policy, "perception", "features")),
                               privileged=reads_true_state(policy))
    obs = env.reset()
    state = policy.initial_state(env.num_envs)
    first = torch.ones(env.num_envs, dtype=torch.bool)
    ret = np.zeros(env.num_envs)
    records: list[dict | None] = [None] * len(episodes)
    bar = tqdm(total=len(episodes), desc="evaluate", disable=not progress)
    while not env.exhausted:
        index = env.episode_index.copy()
        for k in np.flatnonzero(index >= 0):
            if records[index[k]] is None:
                ep = episodes[index[k]]
                records[index[k]] = {"scene": ep.scene, "category": ep.category, "target": ep.target, "L": ep.L}
                if trace:
                    records[index[k]].update(poses=[_public_pose(env, int(env.core.pose[k]))], actions=[], options=[])
        out, state = policy.act(obs, state, first, gen)
        obs, reward, terminated, truncated, info = env.step(out.action.numpy())
        ret += reward
        done = terminated | truncated
        option = getattr(out, "option", None)
        for k in np.flatnonzero(index >= 0):
            rec = records[index[k]]
            if trace:
                rec["actions"].append(int(out.action[k]))
                rec["options"].append(-1 if option is None else int(option[k]))
                rec["poses"].append(_public_pose(env, int(info["pose_index"][k])))
            if done[k]:
                rec["steps"] = int(info["episode_steps"][k])
                rec["success"] = bool(info["success"][k])
                rec["spl"] = spl_term(rec["success"], rec["L"], rec["steps"])
                rec["reward"] = float(ret[k])
                bar.update(1)
        ret[done] = 0.0
        first = torch.from_numpy(done.copy())
    bar.close()
    policy.train_shared = was_training
    return {"records": records, "summary": summarize(records), "by_category": summarize_by(records, "category")}


def mean_reward(records: list[dict]) -> float:
    """Figure 3's figure: the episodes' return (+5 success, -0.01 a step), averaged."""
    return float(np.mean([r["reward"] for r in records]))


# --------------------------------------------------------------------------- training the master


def prepare_transfer_policy(policy, config: TransferConfig, generator: torch.Generator):
    """Algorithm's meta-testing set-up: a new master with the word vector as goal; θ frozen
    unless ``config.freeze_shared`` is False (the fine-tuned and from-scratch baselines)."""
    vectors, _ = word_vectors()
    policy.reset_master(generator, goal="vector", goal_dim=int(vectors.shape[1]))
    policy.train_shared = not config.freeze_shared
    return policy


def transfer_optimizer(policy, config: TransferConfig) -> tuple[torch.optim.Optimizer, list]:
    """Adam over φ at ``master_lr`` and, when θ is not frozen, θ at ``shared_lr``."""
    groups = [{"params": policy.master_parameters(), "lr": config.master_lr}]
    if not config.freeze_shared:
        groups.append({"params": policy.shared_parameters(), "lr": config.shared_lr})
    return make_adam(groups), [p for g in groups for p in g["params"]]


def curve_reward(policy, config: TransferConfig, episodes: list[ObjectGoalEpisode] | None = None) -> float:
    """One point of Figure 3's curve: the mean reward on the first ``curve_tasks`` validation
    episodes (evenly spaced; ``episodes`` = that subset, when the caller already has it)."""
    if episodes is None:
        episodes = fixed_subset(load_episodes("val"), config.curve_tasks)
    res = evaluate(policy, episodes, num_envs=config.eval_envs, seed=config.seed, image_size=config.image_size,
                   trace=False)
    return mean_reward(res["records"])


def curve_updates(config: TransferConfig) -> list[int]:
    """Updates before which Figure 3's curve is evaluated: 0 (before meta-testing), ...,
    ``updates`` (the end); ``curve_points + 1`` evenly spaced values (none when 0)."""
    if config.curve_points <= 0:
        return []
    return sorted({int(x) for x in np.linspace(0, config.updates, config.curve_points + 1).round()})


def train_master(policy, config: TransferConfig, out: str | Path | None = None, *, progress: bool = True,
                 stop_after: int | None = None) -> dict:
    """Meta-testing: train a new master on ``config.scenes`` (object goal) and keep the
    checkpoint that does best on validation. ``policy`` carries the pre-trained θ; its master is
    replaced. θ is frozen (the paper's meta-testing) unless ``config.freeze_shared`` is False.

    Training runs in periods of ``eval_every`` updates, each ending in a validation on the
    fixed validation episodes and a checkpoint in ``out`` (only the newest is kept, plus
    ``transfer_best``); a rerun resumes from it and ends where an uninterrupted run would.
    With ``curve_points > 0`` it also records Figure 3's curve: the mean reward on the first
    ``curve_tasks`` validation episodes (evenly spaced) at :func:`curve_updates`.

    Returns ``{"best", "history", "curve", "policy"}`` with ``policy`` holding the best
    validation weights."""
    setup_torch()
    if policy.perception != config.perception:
        raise ValueError(f"train_master: the policy has perception={policy.perception!r} but the transfer config "
                         f"says perception={config.perception!r}; build the policy with the config's perception")
    _, gen = seeded(config.seed, STREAM_TRANSFER)
    prepare_transfer_policy(policy, config, gen)
    optimizer, params = transfer_optimizer(policy, config)
    size = config.image_size
    env = BatchedObjectGoalEnv(config.scenes, config.num_envs, seed=config.seed, max_steps=TRAIN_MAX_STEPS,
                               width=size, height=size, observation=observation_mode(config.perception),
                               privileged=reads_true_state(policy))
    num_periods = -(-config.updates // config.eval_every)
    val_all = load_episodes("val")
    val_eps, curve_eps = fixed_subset(val_all, config.val_episodes), fixed_subset(val_all, config.curve_tasks)
    curve_at = curve_updates(config)
    run = RunDir(out) if out is not None else None
    history, best, best_state, period0 = [], None, None, 0
    curve = {"iterations": [], "reward": [], "frames": []}
    expect = {"kind": "transfer", **perception_record(config.perception), "config_hash": config_hash(config)}
    if run is not None:
        run.init("transfer", config)
        latest = run.latest("transfer")
        if latest is not None:
            state, meta = load_checkpoint(latest, expect)
            load_state(policy, state["policy"], "the policy", latest)
            optimizer.load_state_dict(state["optimizer"])
            best_state, period0 = state["best_policy"], int(state["periods_done"])
            curve = state.get("curve", curve)
            history = run.read_log("transfer")[:period0]
            best = max(history, key=lambda h: h[f"val/{config.select_metric}"]) if history else None
        run.truncate_log("transfer", period0)

    def curve_point(u: int) -> None:
        if u in curve_at and u not in curve["iterations"]:
            curve["iterations"].append(u)
            curve["reward"].append(curve_reward(policy, config, curve_eps))
            curve["frames"].append(u * config.num_envs * config.a2c.rollout_steps)

    end = num_periods if stop_after is None else min(num_periods, stop_after)
    bar = tqdm(range(period0, end), desc="transfer", disable=not progress, initial=period0, total=num_periods)
    for p in bar:
        # Each period starts from envs re-seeded by (seed, p): a resumed run replays it exactly.
        rng, gen = seeded(config.seed, STREAM_TRANSFER, p + 1)
        runner = Runner.start(env, policy, env.reset(seed=int(rng.integers(2**31))))
        episodes, t0, frames, losses = Episodes(), time.perf_counter(), 0, []
        u0 = p * config.eval_every
        for u in range(u0, min(u0 + config.eval_every, config.updates)):
            curve_point(u)
            rollout = collect_rollout(runner, policy, config.a2c.rollout_steps, gen)
            stats = a2c_update(policy, optimizer, rollout, config.a2c, params)
            episodes.extend(rollout.episodes)
            frames += rollout.num_frames
            losses.append(stats)
        fps = frames / max(time.perf_counter() - t0, 1e-9)
        updates_done = min(u0 + config.eval_every, config.updates)
        curve_point(updates_done)
        val = evaluate(policy, val_eps, num_envs=config.eval_envs, seed=config.seed, image_size=size, trace=False)
        record = {
            "period": p, "updates": updates_done, "frames": frames,
            "train/success_rate": episodes.success_rate(), "train/episodes": episodes.count,
            "train/mean_return": float(np.mean(episodes.ret)) if episodes.ret else 0.0,
            "losses/policy": float(np.mean([s["losses/policy"] for s in losses])),
            "losses/value": float(np.mean([s["losses/value"] for s in losses])),
            "losses/entropy": float(np.mean([s["losses/entropy"] for s in losses])),
            **{f"val/{k}": v for k, v in val["summary"].items()},
            "charts/fps": fps,
        }
        history.append(record)
        if best is None or record[f"val/{config.select_metric}"] > best[f"val/{config.select_metric}"]:
            best = record
            best_state = {k: v.clone() for k, v in policy.state_dict().items()}
            if run is not None:
                save_policy(run.checkpoint("transfer_best"), policy, {"val": val["summary"], "period": p})
        bar.set_postfix({"train_r": f"{record['train/success_rate']:.2f}",
                         "val_succ": f"{record['val/success_all']:.1f}", "val_spl": f"{record['val/spl_all']:.1f}",
                         "fps": f"{fps:.0f}"})
        if run is not None:
            run.log("transfer", record)
            old = list(run.checkpoints.glob("transfer_[0-9]*.pt"))
            path = save_checkpoint(run.checkpoint(f"transfer_{p + 1:06d}"),
                                   {"policy": policy.state_dict(), "optimizer": optimizer.state_dict(),
                                    "best_policy": best_state, "periods_done": p + 1, "curve": curve},
                                   {**expect, "config": asdict(config), "periods_done": p + 1})
            for q in old:  # keep only the newest period checkpoint (the best is transfer_best)
                if q != path:
                    q.unlink(missing_ok=True)
                    q.with_suffix(".json").unlink(missing_ok=True)
    if best_state is not None:
        policy.load_state_dict(best_state)
    policy.train_shared = False
    return {"best": best, "history": history, "curve": curve, "policy": policy}
