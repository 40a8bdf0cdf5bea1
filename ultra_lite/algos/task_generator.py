"""The task generator (Section 3.3): its walk, its reward (Eq. 3) and its update.

Per task: :func:`generator_rollout` walks π_μ^G from s_0 and returns the task (s_0, s*, o*);
after the meta-learner has trained on it, :func:`generator_reward` evaluates Eq. 3

    R_G = k (1 − r) − λ n + η Σ_{s_t ∈ τ} Σ_{π' ∈ Π} KL(π'(·|s_t) ‖ π(·|s_t))

and :func:`generator_update` applies REINFORCE with a learned baseline (Algorithm 1, line 20).
The KL sum is computed by :func:`diversity_kl` with Π = the last four policies
(:class:`PolicyHistory`, parameter snapshots evaluated on the *current* trajectory's states).

The walk sees what the generator's perception reads (``GeneratorPolicy.perception``): the frozen
features of each pose ("features") or its image ("pixels"); :func:`scene_views` serves either from
an env's ``SceneTable``.

Π holds the *previous* policies (Algorithm 1, lines 21-24; Section 3.3: "the previous policy
corresponding to the last four episodes"): ``algos.ultra`` appends the μ that walked a task
before updating it, so the policy walking the next task is never in Π. (Read literally, the
pseudocode appends μ after its update; the newest snapshot would then be the current policy,
whose KL to itself is 0, and one of the four terms would always vanish.)

Sizes (measured 2026-12-16, ``scripts/tuning/theta_trend.py``, frozen features, B = 32): a walk's
KL sum is ~0.01 nats per state, so η = 1 (``runs.MetaTrainConfig.eta``) makes η Σ KL about half
of λ n with λ = 0.02: both terms grow with the walk's length, and the diversity term must stay
below the step term or it pays the generator for walking longer.

How R_G is spread over the walk for REINFORCE (it sums to R_G): −λ for each action executed,
η Σ_{π'} KL at each state, and k(1 − r) at the last state.

Tasks that ask the learner to move (the paper is silent; :func:`allowed_actions`). Image-goal
success ignores the horizon, so a walk's LookUp / LookDown change nothing a learner must do; and a
walk that stops where it started (only the heading changed) asks for a turn in place. With every
action allowed, 16-57 % of the targets sat at the start position and gave 87-99 % of all
meta-training successes: θ was paid for turning and looking, and learnt not to move. So by default
(``looks=False``, ``stop_at_start=False``) the walk's actions are MoveAhead, RotateLeft,
RotateRight and Stop, and Stop is not allowed while the walker stands at s_0's position: every
target is at another position unless the cap ends the walk there. The disallowed actions' logits
are masked (:data:`MASKED_LOGIT`) when μ samples, and in the KL terms of Eq. 3, which compare
policies on the same support; n still counts every action executed.
"""

from __future__ import annotations

import copy
import functools
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch

from ultra_lite.agents.core import (
    categorical_kl,
    categorical_logp_entropy,
    categorical_sample,
    check_perception,
    images_to_tensor,
)
from ultra_lite.agents.task_generator import STOP, GeneratorPolicy
from ultra_lite.algos.a2c import apply_gradients
from ultra_lite.envs.tasks import ImageGoalTask
from ultra_lite.world.lattice import HEADING_STEP_DEG, NUM_HEADINGS, Action

MASKED_LOGIT = -1e9
"""The logit of an action the walker may not take (:func:`allowed_actions`): probability 0, and
finite, so that the KL terms of Eq. 3 stay finite (0 · finite)."""


@dataclass
class GeneratorRollout:
    """One walk of π_μ^G: states s_0..s_n (n actions executed, n <= max_steps)."""

    task: ImageGoalTask
    """(s_0, s*, o*): scene, start pose, target pose (o* is the env's image at s*)."""
    pose_indices: np.ndarray
    """(n+1,) scene-local pose indices s_0..s_n."""
    actions: np.ndarray
    """(m,) actions chosen (0..4 moves, 5 = Stop); m = n, or n + 1 when it chose Stop."""
    images: torch.Tensor
    """The generator's views at s_0..s_n: ``(n+1, FEATURE_DIM)`` frozen features, or
    ``(n+1, 3, H, W)`` images with pixels (the name is from when they were always images)."""
    step_frac: torch.Tensor
    """(n+1,) steps taken / cap at each state."""
    logp: torch.Tensor
    """(m,) log π_μ(a_t | s_t), with graph."""
    entropy: torch.Tensor
    """(m,)"""
    value: torch.Tensor
    """(n+1,) baseline, with graph."""
    distance: int
    """Fewest actions from s_0 to s* (position and heading: the image-goal success test)."""
    allowed: torch.Tensor | None = None
    """(n+1, 6) bool: the actions the walker could take at each state (:func:`allowed_actions`;
    None: all six)."""

    @property
    def num_steps(self) -> int:
        return len(self.pose_indices) - 1


def scene_views(table, scene_idx: int, perception: str) -> Callable[[list], torch.Tensor]:
    """What a generator of ``perception`` sees at scene-local pose indices of scene ``scene_idx``
    of ``table`` (an ``envs.scene_cache.SceneTable`` with that observation): ``idx -> (N, FEATURE_DIM)``
    frozen features, or ``(N, 3, H, W)`` images in [0, 1] with pixels."""
    if check_perception(perception) == "features":
        return lambda idx: torch.from_numpy(table.features(table.to_global(scene_idx, idx)))
    return lambda idx: images_to_tensor(table.images(table.to_global(scene_idx, idx)))


@functools.lru_cache(maxsize=8)
def _feature_table(scene_id: str, width: int, height: int):
    from ultra_lite.envs.scene_cache import SceneTable

    return SceneTable([scene_id], width, height, observation="features")


def _default_views(policy: GeneratorPolicy, runtime) -> Callable[[list], torch.Tensor]:
    if policy.perception == "pixels":
        return lambda idx: images_to_tensor(runtime.images(idx))
    cam = runtime.camera
    return scene_views(_feature_table(runtime.scene.id, cam.width, cam.height), 0, "features")


def heading_change(graph, pose: int, start: int) -> int:
    """The turn, in degrees (0-180, either way), between the headings of scene-local poses
    ``start`` and ``pose``."""
    dh = int(graph.poses[pose, 2] - graph.poses[start, 2]) % NUM_HEADINGS
    return min(dh, NUM_HEADINGS - dh) * HEADING_STEP_DEG


def allowed_actions(graph, pose: int, start: int, looks: bool = False, stop_at_start: bool = False,
                    min_turn: int = 0, turn_at_start: bool = False) -> torch.Tensor:
    """``(6,)`` bool: the actions a walker at scene-local ``pose`` that started at ``start`` may
    take (module docstring, "Tasks that ask the learner to move"): without ``looks`` no LookUp /
    LookDown; without ``stop_at_start`` no Stop while at the start's position (any heading or
    horizon), unless ``turn_at_start`` and the heading differs from the start's (a task of turning
    in place; never a target equal to the start); and no Stop while the walker's heading is less
    than ``min_turn`` degrees from the start's (:func:`heading_change`; 0, the default, asks for no
    turn)."""
    ok = torch.ones(len(Action), dtype=torch.bool)
    if not looks:
        ok[Action.LookUp] = ok[Action.LookDown] = False
    at_start = tuple(graph.poses[pose, :2]) == tuple(graph.poses[start, :2])
    if not stop_at_start and at_start and not (turn_at_start and heading_change(graph, pose, start) > 0):
        ok[STOP] = False
    if min_turn and heading_change(graph, pose, start) < min_turn:
        ok[STOP] = False
    return ok


def masked(logits: torch.Tensor, allowed: torch.Tensor | None) -> torch.Tensor:
    """``logits`` with the disallowed actions at :data:`MASKED_LOGIT` (``allowed`` None: as they are)."""
    return logits if allowed is None else logits.masked_fill(~allowed, MASKED_LOGIT)


def generator_rollout(policy: GeneratorPolicy, runtime, start_index: int, generator: torch.Generator,
                      views: Callable[[list], torch.Tensor] | None = None, looks: bool = False,
                      stop_at_start: bool = False, min_turn: int = 0, turn_at_start: bool = False) -> GeneratorRollout:
    """Walk π_μ^G in ``runtime`` (an ``envs.scene_cache.SceneRuntime``) from pose ``start_index``
    until it chooses Stop or reaches its cap (Algorithm 1, lines 4-8). ``views``: what the walker
    sees at scene-local pose indices (:func:`scene_views` of the env's table); by default the
    scene's frozen features, or its images for a pixels generator. ``looks``, ``stop_at_start``,
    ``min_turn``, ``turn_at_start``: the walker's action set (:func:`allowed_actions`; False, False,
    0 and False by default, module docstring)."""
    graph, cap = runtime.graph, policy.max_steps
    views = views if views is not None else _default_views(policy, runtime)
    poses, actions, logps, ents, values, imgs, fracs, oks = [int(start_index)], [], [], [], [], [], [], []
    while True:
        n = len(poses) - 1
        img = views([poses[-1]])
        frac = torch.tensor([n / cap])
        ok = allowed_actions(graph, poses[-1], poses[0], looks, stop_at_start, min_turn, turn_at_start)
        logits, value = policy(img, frac)
        logits = masked(logits, ok)
        imgs.append(img)
        fracs.append(frac)
        values.append(value)
        oks.append(ok)
        if n >= cap:
            break
        a = categorical_sample(logits, generator)
        lp, ent = categorical_logp_entropy(logits, a)
        actions.append(int(a))
        logps.append(lp)
        ents.append(ent)
        if int(a) == STOP:
            break
        poses.append(int(graph.next_pose[poses[-1], int(a)]))
    s0, sT = poses[0], poses[-1]
    p0, pT = graph.poses[s0], graph.poses[sT]
    mask = (graph.poses[:, 0] == pT[0]) & (graph.poses[:, 1] == pT[1]) & (graph.poses[:, 2] == pT[2])
    distance = int(graph.distance_to(mask)[s0]) if tuple(p0[:3]) != tuple(pT[:3]) else 0
    task = ImageGoalTask(runtime.scene.id, graph.pose_tuple(s0), graph.pose_tuple(sT))
    return GeneratorRollout(
        task=task, pose_indices=np.asarray(poses), actions=np.asarray(actions, dtype=np.int64),
        images=torch.cat(imgs), step_frac=torch.cat(fracs),
        logp=torch.cat(logps) if logps else torch.zeros(0), entropy=torch.cat(ents) if ents else torch.zeros(0),
        value=torch.cat(values), distance=distance, allowed=torch.stack(oks),
    )


class PolicyHistory:
    """Π: parameter snapshots of the last ``maxlen`` generator policies (Algorithm 1, lines 21-24)."""

    def __init__(self, maxlen: int = 4):
        self.maxlen = maxlen
        self.policies: deque[GeneratorPolicy] = deque(maxlen=maxlen)

    def append(self, policy: GeneratorPolicy) -> None:
        """Π.append(μ), dropping the oldest when full (``deque`` does the ``pop(0)``)."""
        snap = copy.deepcopy(policy)
        snap.requires_grad_(False)
        self.policies.append(snap)

    def __len__(self) -> int:
        return len(self.policies)

    def state_dicts(self) -> list[dict]:
        return [p.state_dict() for p in self.policies]

    def load_state_dicts(self, template: GeneratorPolicy, states: list[dict]) -> None:
        self.policies.clear()
        for s in states:
            snap = copy.deepcopy(template)
            snap.load_state_dict(s)
            snap.requires_grad_(False)
            self.policies.append(snap)


@torch.no_grad()
def diversity_kl(policy: GeneratorPolicy, history, images: torch.Tensor, step_frac: torch.Tensor,
                 allowed: torch.Tensor | None = None) -> torch.Tensor:
    """Σ_{π' ∈ Π} KL(π'(·|s_t) ‖ π(·|s_t)) at each state of the walk: ``(T,)``.

    ``history``: a :class:`PolicyHistory` or a list of policies; ``images`` the walk's views
    (``(T, FEATURE_DIM)`` features or ``(T, 3, H, W)`` images), ``step_frac (T,)`` the current
    trajectory's states; ``allowed (T, 6)`` the walk's action masks (``GeneratorRollout.allowed``),
    applied to every policy alike. Zero for an empty Π.
    """
    policies = history.policies if isinstance(history, PolicyHistory) else history
    out = torch.zeros(images.shape[0])
    if not policies:
        return out
    logits = masked(policy(images, step_frac)[0], allowed)
    for old in policies:
        out += categorical_kl(masked(old(images, step_frac)[0], allowed), logits)
    return out


@dataclass(frozen=True)
class GeneratorReward:
    """The three terms of Eq. 3 and their sum."""

    success_term: float
    """k (1 − r)"""
    step_term: float
    """−λ n"""
    diversity_term: float
    """η · KL sum"""
    total: float
    """R_G"""


def generator_reward(success_rate: float, num_steps: int, kl: float, k: float, lam: float, eta: float) -> GeneratorReward:
    """Eq. 3: R_G = k (1 − r) − λ n + η · kl, with each term kept for the log."""
    if not 0.0 <= success_rate <= 1.0:
        raise ValueError(f"success_rate={success_rate}: must lie in [0, 1]")
    if num_steps < 0:
        raise ValueError(f"num_steps={num_steps}: must be >= 0")
    success_term = k * (1.0 - success_rate)  # Eq. 1: R_f = k (1 − r)
    step_term = -lam * num_steps
    diversity_term = eta * kl  # Eq. 2: D, weighted by η
    return GeneratorReward(success_term, step_term, diversity_term, success_term + step_term + diversity_term)


def generator_update(policy: GeneratorPolicy, optimizer: torch.optim.Optimizer, rollout: GeneratorRollout,
                     kl_per_state: torch.Tensor, success_rate: float, k: float, lam: float, eta: float,
                     entropy_coef: float = 0.01, value_coef: float = 0.5, max_grad_norm: float = 10.0) -> dict:
    """REINFORCE with a learned baseline on one walk, rewarded by Eq. 3 (Algorithm 1, line 20).

    Per-state rewards (they sum to R_G): −λ per action executed, η·KL at every state, k(1 − r)
    at the last; returns-to-go are undiscounted (a walk is at most the cap long).
    """
    n, T = rollout.num_steps, rollout.value.shape[0]
    reward = eta * kl_per_state.clone()
    reward[:n] -= lam
    reward[-1] += k * (1.0 - success_rate)
    returns = torch.flip(torch.cumsum(torch.flip(reward, [0]), 0), [0])  # (T,)
    m = rollout.logp.shape[0]  # states where an action was chosen (all but a capped last one)
    adv = (returns - rollout.value.detach())[:m]
    loss_policy = -(rollout.logp * adv).sum()
    loss_value = 0.5 * ((returns - rollout.value) ** 2).sum()
    entropy = rollout.entropy.sum()
    loss = (loss_policy + value_coef * loss_value - entropy_coef * entropy) / T
    apply_gradients(loss, optimizer, policy.parameters(), max_grad_norm)
    terms = generator_reward(success_rate, n, float(kl_per_state.sum()), k, lam, eta)
    return {
        "reward/success_term": terms.success_term,
        "reward/step_term": terms.step_term,
        "reward/diversity_term": terms.diversity_term,
        "reward/total": terms.total,
        "generator/kl": float(kl_per_state.sum()),
        "losses/generator_policy": float(loss_policy.detach()) / T,
        "losses/generator_value": float(loss_value.detach()) / T,
        "losses/generator_entropy": float(entropy.detach()) / max(m, 1),
    }
