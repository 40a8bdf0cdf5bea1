"""Batched envs for the learner: ``B`` episodes stepped as arrays, same semantics as the
Gymnasium envs (rewards, success, caps), with same-step autoreset.

========================  ==========================  ===========================================
key                       shape, dtype                meaning
========================  ==========================  ===========================================
``obs["features"]``       (B, D) float32              frozen features of the view ("features", "both")
``obs["goal_features"]``  (B, D) float32              image goal: features of the view at s*
``obs["rgb"]``            (B, H, W, 3) uint8          egocentric camera ("rgb", "both")
``obs["goal_rgb"]``       (B, H, W, 3) uint8          image goal: the view at s*
``obs["goal_class"]``     (B,) int64                  object goal: index into ``ALL_TARGETS``
``obs["goal_vector"]``    (B, D) float32              object goal: the class's word vector
``reward``                (B,) float32                +5 on success, -0.01 otherwise
``terminated``            (B,) bool                   Done was issued (success or not)
``truncated``             (B,) bool                   the step cap was reached
``obs["privileged_blocked"]``  (B,) bool              ``privileged=True`` only: MoveAhead is blocked here
``obs["privileged_horizon"]``  (B,) int64             ``privileged=True`` only: camera horizon, degrees
``info["success"]``       (B,) bool                   Done succeeded this step
``info["collided"]``      (B,) bool                   MoveAhead was blocked
``info["shortest_path_length"]``  (B,) int64          L of the episode that just ran (poses)
``info["episode_steps"]`` (B,) int64                  actions taken in the episode that just ran
``info["pose_index"]``    (B,) int64                  global pose index after the step
========================  ==========================  ===========================================

``privileged=True`` adds the env's true state at each env's pose (``SceneTable.privileged``),
which no learner reads: only the hand-written skills of ``agents.skills`` do. It is off by
default, so every other policy's observations are the keys above and nothing else.

``observation=`` picks the keys: ``"features"`` (the default; D = ``FEATURE_DIM``, see
:mod:`ultra_lite.perception.features`), ``"rgb"`` or ``"both"``; ``encoder=`` the frozen encoder
(``None``: ``$ULTRA_LITE_ENCODER``, else the committed weights; a path; a ``FrozenEncoder``).

When an episode ends at step ``t``, the env starts the next one inside the same call: the
returned ``obs`` is the new episode's first observation, while ``reward``, ``terminated``,
``truncated`` and ``info`` describe the step that ended the old one.
"""

from __future__ import annotations

import numpy as np

from ultra_lite.envs.core import (
    EpisodeStart,
    ImageGoalSpec,
    NavCore,
    ObjectGoalSpec,
    episode_start_from_fixed,
)
from ultra_lite.envs.scene_cache import SceneTable
from ultra_lite.envs.tasks import TRAIN_MAX_STEPS, ImageGoalTask, ObjectGoalEpisode
from ultra_lite.world.splits import split_scenes


def _resolve_scenes(scenes) -> list[str]:
    if isinstance(scenes, str):
        return list(split_scenes(scenes))
    scenes = list(scenes)
    if not scenes:
        raise ValueError("scenes: empty list")
    return scenes


class _BatchedNav:
    def __init__(self, scenes, num_envs: int, seed: int, max_steps: int, width: int, height: int,
                 observation: str = "features", encoder=None, privileged: bool = False):
        self.privileged = bool(privileged)
        self.table = SceneTable(_resolve_scenes(scenes), width, height, observation=observation, encoder=encoder)
        self.observation = self.table.observation
        self.feature_dim = self.table.feature_dim  # resolves the encoder now: missing weights fail here
        self.core = NavCore(self.table, num_envs, max_steps)
        self.num_envs = num_envs
        self.rng = np.random.default_rng(seed)

    def _next_start(self, k: int) -> EpisodeStart:
        raise NotImplementedError

    def _goal_obs(self) -> dict:
        raise NotImplementedError

    def _success(self, k: int, g: int) -> bool:
        """Does a Done at global pose ``g`` end episode ``k`` in success (the goal spec decides)."""
        return self.goals.is_success(self.core.starts[k], g)

    def _obs(self) -> dict:
        obs = {**self.core.observe(), **self._goal_obs()}
        if self.privileged:
            obs.update(self.table.privileged(self.core.pose))
        return obs

    def reset(self, seed: int | None = None) -> dict:
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        for k in range(self.num_envs):
            self.core.begin(k, self._next_start(k))
        return self._obs()

    def step(self, actions):
        L = self.core.L.copy()
        reward, terminated, truncated, success, collided = self.core.step(actions, self._success)
        steps = self.core.steps.copy()
        pose_index = self.core.pose.copy()
        for k in np.flatnonzero(terminated | truncated):
            self.core.begin(k, self._next_start(k))
        info = {
            "success": success,
            "collided": collided,
            "shortest_path_length": L,
            "episode_steps": steps,
            "pose_index": pose_index,
        }
        return self._obs(), reward, terminated, truncated, info

    @property
    def poses(self) -> list[tuple]:
        """Current public poses ``(x, y, heading, horizon)`` of every env (notebook 4 draws a walk with them)."""
        return [self.core.public_pose(k) for k in range(self.num_envs)]


class BatchedImageGoalEnv(_BatchedNav):
    """Image-goal navigation, batched. ``set_task(task)`` makes every env run episodes of one
    task (Algorithm 1 runs many episodes of each generated task); ``set_task(None)`` draws a
    random task per episode."""

    def __init__(self, scenes="meta_train", num_envs: int = 16, seed: int = 0,
                 max_steps: int = TRAIN_MAX_STEPS, width: int = 64, height: int = 64,
                 observation: str = "features", encoder=None, privileged: bool = False):
        super().__init__(scenes, num_envs, seed, max_steps, width, height, observation, encoder, privileged)
        self.goals = ImageGoalSpec(self.table)
        self.task: ImageGoalTask | None = None
        self._task_start: EpisodeStart | None = None
        self._goal: dict[str, np.ndarray] = {}
        if self.table.use_features:
            self._goal["goal_features"] = np.zeros((num_envs, self.feature_dim), dtype=np.float32)
        if self.table.use_rgb:
            self._goal["goal_rgb"] = np.zeros((num_envs, height, width, 3), dtype=np.uint8)

    def set_task(self, task: ImageGoalTask | None) -> None:
        self.task = task
        self._task_start = None if task is None else self.goals.start_from_task(task)

    path_lengths: bool = True
    """Random tasks search their L (``info["shortest_path_length"]``); False: L is 0, not computed
    (``ImageGoalSpec.random_start``: the pre-training loops that never read it)."""

    def _next_start(self, k: int) -> EpisodeStart:
        ep = self._task_start or self.goals.random_start(self.rng, self.path_lengths)
        for key, view in self.table.observe(int(ep.target_pose), "goal_").items():
            self._goal[key][k] = view
        return ep

    def _goal_obs(self) -> dict:
        return {k: v.copy() for k, v in self._goal.items()}


class BatchedObjectGoalEnv(_BatchedNav):
    """Object-goal navigation, batched. Random episodes from ``scenes``, or, with
    ``episodes=``, each fixed evaluation episode once in order (``info["episode_index"]``; envs
    left without an episode idle on a finished one and report ``-1``)."""

    def __init__(self, scenes="train", num_envs: int = 16, seed: int = 0, max_steps: int = TRAIN_MAX_STEPS,
                 episodes: list[ObjectGoalEpisode] | None = None, width: int = 64, height: int = 64,
                 observation: str = "features", encoder=None, privileged: bool = False):
        if episodes is not None and isinstance(scenes, str):
            scenes = sorted({e.scene for e in episodes})
        super().__init__(scenes, num_envs, seed, max_steps, width, height, observation, encoder, privileged)
        self.goals = ObjectGoalSpec(self.table)
        self.episodes = episodes
        self._next_episode = 0
        self.episode_index = np.full(num_envs, -1, dtype=np.int64)
        self._cls = np.zeros(num_envs, dtype=np.int64)

    def _next_start(self, k: int) -> EpisodeStart:
        if self.episodes is None:
            ep = self.goals.sample(self.rng)
        elif self._next_episode < len(self.episodes):
            ep = episode_start_from_fixed(self.goals, self.episodes[self._next_episode])
            self.episode_index[k] = self._next_episode
            self._next_episode += 1
        else:
            ep = self.core.starts[k] or episode_start_from_fixed(self.goals, self.episodes[0])
            self.episode_index[k] = -1
        self._cls[k] = ep.target_cls
        return ep

    def reset(self, seed: int | None = None) -> dict:
        self._next_episode = 0
        return super().reset(seed)

    def step(self, actions):
        index = self.episode_index.copy()
        obs, reward, terminated, truncated, info = super().step(actions)
        info["episode_index"] = index
        return obs, reward, terminated, truncated, info

    @property
    def exhausted(self) -> bool:
        """True once every fixed episode has been started and all envs idle."""
        return self.episodes is not None and self._next_episode >= len(self.episodes) and (self.episode_index < 0).all()

    def _goal_obs(self) -> dict:
        return {"goal_class": self._cls.copy(), "goal_vector": self.goals.vectors[self._cls]}
