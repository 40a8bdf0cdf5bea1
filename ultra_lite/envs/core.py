"""The navigation core shared by the Gymnasium envs and the batched env.

One :class:`NavCore` holds ``B`` episodes as arrays over a :class:`SceneTable`; stepping is a
transition-table look-up (``next_pose[g, a]``) plus an image gather. The two goal types differ
only in how an episode begins (what the goal is, what L is) and in what counts as success, so
those live in :class:`ImageGoalSpec` and :class:`ObjectGoalSpec`.

Semantics (SAVN's): every step costs ``REWARD_STEP``; ``Done`` ends the episode, with
``REWARD_SUCCESS`` instead when it succeeds; the cap truncates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ultra_lite.envs.metrics import path_length_from_actions
from ultra_lite.envs.scene_cache import SceneTable, word_vectors
from ultra_lite.envs.success import distance_to_success, success_mask, success_table
from ultra_lite.envs.tasks import REWARD_STEP, REWARD_SUCCESS, ImageGoalTask, ObjectGoalEpisode
from ultra_lite.perception.features import in_fill_order
from ultra_lite.world.lattice import NUM_ACTIONS, Action, LatticePose, PoseError, from_lattice, to_lattice
from ultra_lite.world.scene import ALL_TARGETS

START_HORIZON = 1  # index of 0 degrees: episodes start looking straight ahead
START_MAY_SUCCEED = True
"""Whether an object-goal start may be a pose where Done already succeeds (L = 1)."""


@dataclass
class EpisodeStart:
    """What a new episode needs: where it starts, its goal, and its L."""

    scene_idx: int
    start: int  # global pose index
    L: int
    target_label: object  # class name or target pose tuple, reported in info["target"]
    target_cls: int = -1  # object goal: index into ALL_TARGETS
    target_pose: int = -1  # image goal: global pose index of s*


class NavCore:
    """``B`` navigation episodes stepped together. Knows nothing of resets or sampling."""

    def __init__(self, table: SceneTable, num_envs: int, max_steps: int):
        if num_envs < 1:
            raise ValueError(f"num_envs={num_envs}: need at least 1")
        if max_steps < 1:
            raise ValueError(f"max_steps={max_steps}: need at least 1")
        self.table = table
        self.num_envs = num_envs
        self.max_steps = max_steps
        self.pose = np.zeros(num_envs, dtype=np.int64)
        self.steps = np.zeros(num_envs, dtype=np.int64)
        self.L = np.zeros(num_envs, dtype=np.int64)
        self.starts: list[EpisodeStart | None] = [None] * num_envs

    @property
    def observation(self) -> str:
        """What the episodes observe: "features", "rgb" or "both" (the table's mode)."""
        return self.table.observation

    def observe(self, prefix: str = "") -> dict:
        """The batch's observation keys at the current poses (:meth:`SceneTable.observe`)."""
        return self.table.observe(self.pose, prefix)

    def begin(self, k: int, ep: EpisodeStart) -> None:
        self.starts[k] = ep
        self.pose[k] = ep.start
        self.steps[k] = 0
        self.L[k] = ep.L

    def step(self, actions: np.ndarray, is_success) -> tuple[np.ndarray, ...]:
        """Advance every episode one action. ``is_success(k, g) -> bool`` judges a Done.

        Returns ``reward (B,) float32, terminated, truncated, success, collided (B,) bool``.
        """
        a = np.asarray(actions)
        if a.shape != (self.num_envs,):
            raise ValueError(f"actions: expected shape ({self.num_envs},), got {a.shape}")
        if a.dtype.kind not in "iu" or a.min() < 0 or a.max() >= NUM_ACTIONS:
            bad = a[(a < 0) | (a >= NUM_ACTIONS)] if np.issubdtype(a.dtype, np.number) else a
            raise ValueError(f"action: {bad.tolist()[:4]} is not one of the six actions 0..{NUM_ACTIONS - 1} ({', '.join(x.name for x in Action)})")
        a = a.astype(np.int64)
        collided = self.table.collided[self.pose, a]
        self.pose = self.table.next_pose[self.pose, a]
        self.steps += 1
        done = a == Action.Done
        success = np.zeros(self.num_envs, dtype=bool)
        for k in np.flatnonzero(done):
            success[k] = is_success(k, int(self.pose[k]))
        reward = np.where(success, REWARD_SUCCESS, REWARD_STEP).astype(np.float32)
        terminated = done
        truncated = ~done & (self.steps >= self.max_steps)
        return reward, terminated, truncated, success, collided

    def step_one(self, action: int, is_success) -> tuple[float, bool, bool, bool, bool]:
        """:meth:`step` for a single episode (``num_envs == 1``) in scalar code: the Gymnasium
        env's hot path. Returns ``reward, terminated, truncated, success, collided``."""
        g = int(self.pose[0])
        collided = bool(self.table.collided[g, action])
        g = int(self.table.next_pose[g, action])
        self.pose[0] = g
        self.steps[0] += 1
        done = action == Action.Done
        success = bool(done and is_success(0, g))
        reward = REWARD_SUCCESS if success else REWARD_STEP
        return reward, done, (not done) and self.steps[0] >= self.max_steps, success, collided

    def public_pose(self, k: int) -> tuple:
        g = int(self.pose[k])
        rt = self.table.runtimes[self.table.scene_of[g]]
        return from_lattice(LatticePose(*map(int, rt.graph.poses[self.table.local_of[g]])))

    def scene_id(self, k: int) -> str:
        return self.table.scene_ids[self.table.scene_of[self.pose[k]]]


def _local_index(table: SceneTable, scene_idx: int, pose, field: str) -> int:
    rt = table.runtimes[scene_idx]
    try:
        return int(rt.graph.index(to_lattice(pose)))
    except PoseError as e:
        raise PoseError(f"{field}: {e} (scene {rt.scene.id})") from None


class ObjectGoalSpec:
    """Object-goal navigation: goal = target class (index and word vector); success = Done where
    the label render shows enough of an instance of the target within the visibility distance
    (:mod:`ultra_lite.envs.success`, the one success table)."""

    def __init__(self, table: SceneTable):
        self.table = table
        self.vectors, self.classes = word_vectors()
        # Per scene, per class present: success mask and distance (actions) to it.
        self._starts: dict[tuple[int, str], np.ndarray] = {}
        self.success: list[dict[str, np.ndarray]] = []
        self.dist: list[dict[str, np.ndarray]] = []
        for sid in in_fill_order("success", [rt.scene.id for rt in table.runtimes]):
            success_table(sid)  # a scene another process is computing comes last, by then on disk
        for rt in table.runtimes:
            ok, dist = {}, {}
            for cls in rt.scene.target_classes:
                m = success_mask(rt.scene.id, cls)
                if m.any():
                    ok[cls] = m
                    dist[cls] = distance_to_success(rt.scene.id, cls)
            self.success.append(ok)
            self.dist.append(dist)

    def start_from(self, scene_idx: int, start, target: str) -> EpisodeStart:
        """An episode from a public start pose ``(x, y, heading, horizon)`` (validated)."""
        self._check_target(scene_idx, target)
        return self._start_at(scene_idx, _local_index(self.table, scene_idx, start, "pose"), target, start)

    def _check_target(self, scene_idx: int, target: str) -> None:
        if target not in self.success[scene_idx]:
            sid = self.table.scene_ids[scene_idx]
            raise ValueError(f"target: {target!r} is not a target class of scene {sid!r} that a Done "
                             f"can succeed on (have: {sorted(self.success[scene_idx])})")

    def _start_at(self, scene_idx: int, local: int, target: str, shown=None) -> EpisodeStart:
        d = int(self.dist[scene_idx][target][local])
        if d < 0:
            raise PoseError(f"pose: {shown!r} cannot reach a view of {target!r}")
        g = int(self.table.to_global(scene_idx, local))
        return EpisodeStart(scene_idx, g, path_length_from_actions(d), target, ALL_TARGETS.index(target))

    def sample(self, rng: np.random.Generator, scene_idx: int | None = None, start=None, target=None) -> EpisodeStart:
        """Draw what is not pinned: scene, target class, start (:meth:`start_poses`)."""
        if scene_idx is None:
            scene_idx = int(rng.integers(len(self.table.scene_ids)))
        if target is None:
            classes = sorted(self.success[scene_idx])
            target = classes[int(rng.integers(len(classes)))]
        if start is not None:
            return self.start_from(scene_idx, start, target)
        ok = self.start_poses(scene_idx, target)
        return self._start_at(scene_idx, int(ok[rng.integers(len(ok))]), target)

    def start_poses(self, scene_idx: int, target: str) -> np.ndarray:
        """Local pose indices a start is drawn from, uniformly (the env and the fixed episodes):
        every reachable pose at horizon 0 from which a success pose can be reached."""
        self._check_target(scene_idx, target)
        key = (scene_idx, target)
        if key not in self._starts:
            poses = self.table.runtimes[scene_idx].graph.poses
            d = self.dist[scene_idx][target]
            self._starts[key] = np.flatnonzero(((d >= 0) if START_MAY_SUCCEED else (d > 0)) & (poses[:, 3] == START_HORIZON))
        return self._starts[key]

    def is_success(self, ep: EpisodeStart, g: int) -> bool:
        s = self.table.scene_of[g]
        return bool(self.success[s][ep.target_label][self.table.local_of[g]])


class ImageGoalSpec:
    """Image-goal navigation (meta-training): goal = the egocentric image at s*; success = Done at
    s*'s position and heading (any horizon)."""

    def __init__(self, table: SceneTable):
        self.table = table
        self._dist_cache: dict[int, np.ndarray] = {}

    def goal_mask(self, g_target: int) -> np.ndarray:
        """(P,) bool: the poses of the target's scene where a Done succeeds (s*'s position and heading)."""
        s = self.table.scene_of[g_target]
        poses = self.table.runtimes[s].graph.poses
        p = poses[self.table.local_of[g_target]]
        return (poses[:, 0] == p[0]) & (poses[:, 1] == p[1]) & (poses[:, 2] == p[2])

    def distances(self, g_target: int) -> np.ndarray:
        """Actions from every pose of the target's scene to s* (cached per target)."""
        if g_target not in self._dist_cache:
            if len(self._dist_cache) > 4096:
                self._dist_cache.clear()
            s = self.table.scene_of[g_target]
            self._dist_cache[g_target] = self.table.runtimes[s].graph.distance_to(self.goal_mask(g_target))
        return self._dist_cache[g_target]

    def start_from_task(self, task: ImageGoalTask) -> EpisodeStart:
        s = self.table.scene_index(task.scene)
        start = int(self.table.to_global(s, _local_index(self.table, s, task.start, "task.start")))
        target = int(self.table.to_global(s, _local_index(self.table, s, task.target, "task.target")))
        d = self._steps(s, int(self.table.local_of[start]), target)
        if d < 0:
            raise PoseError(f"task.target: {task.target!r} is not reachable from {task.start!r}")
        return EpisodeStart(s, start, path_length_from_actions(d), tuple(task.target), target_pose=target)

    def _draw(self, rng: np.random.Generator, scene_idx: int | None) -> tuple[int, int, int]:
        """``(scene, start, target)`` local indices of a random task (:meth:`sample_task`'s draws)."""
        if scene_idx is None:
            scene_idx = int(rng.integers(len(self.table.scene_ids)))
        rt = self.table.runtimes[scene_idx]
        level = rt.graph.poses_at_horizon(START_HORIZON)
        while True:
            a, b = (int(x) for x in rng.choice(level, size=2, replace=False))
            if tuple(rt.graph.poses[a, :3]) != tuple(rt.graph.poses[b, :3]):
                return scene_idx, a, b

    def sample_task(self, rng: np.random.Generator, scene_idx: int | None = None) -> ImageGoalTask:
        """A random task: start and target drawn uniformly (horizon 0), at least one action apart."""
        scene_idx, a, b = self._draw(rng, scene_idx)
        graph = self.table.runtimes[scene_idx].graph
        return ImageGoalTask(self.table.runtimes[scene_idx].scene.id, graph.pose_tuple(a), graph.pose_tuple(b))

    def random_start(self, rng: np.random.Generator, path_length: bool = True) -> EpisodeStart:
        """``start_from_task(sample_task(rng))`` from the same draws, without the round trip through
        public poses. With ``path_length=False`` the episode's L is not searched for and is 0 ("not
        computed"): the image-goal pre-training loops read only Done's success, never an SPL, and that
        search was about 60% of a reset (cProfile of 9,600 resets, 2026-12-18), and a reset follows
        nearly every frame once a policy learns to stop at once (Table 2's generator rows)."""
        s, a, b = self._draw(rng, None)
        start, target = (int(x) for x in self.table.to_global(s, np.array([a, b])))
        L = 0
        if path_length:
            d = self._steps(s, a, target)
            if d < 0:
                graph = self.table.runtimes[s].graph
                raise PoseError(f"task.target: {graph.pose_tuple(b)!r} is not reachable from {graph.pose_tuple(a)!r}")
            L = path_length_from_actions(d)
        return EpisodeStart(s, start, L, self.table.runtimes[s].graph.pose_tuple(b), target_pose=target)

    def _steps(self, s: int, local: int, target: int) -> int:
        """Fewest actions from local pose ``local`` of scene ``s`` to global target ``target``."""
        if target in self._dist_cache:
            return int(self._dist_cache[target][local])
        # a random task's target seldom comes back: search only as far as the start (its L)
        return self.table.runtimes[s].graph.steps_to(local, self.goal_mask(target))

    def is_success(self, ep: EpisodeStart, g: int) -> bool:
        if self.table.scene_of[g] != ep.scene_idx:
            return False
        s = self.table.runtimes[ep.scene_idx].graph.poses
        return bool((s[self.table.local_of[g], :3] == s[self.table.local_of[ep.target_pose], :3]).all())


def episode_start_from_fixed(spec: ObjectGoalSpec, ep: ObjectGoalEpisode) -> EpisodeStart:
    start = spec.start_from(spec.table.scene_index(ep.scene), ep.start, ep.target)
    if start.L != ep.L:
        raise ValueError(f"episode {ep}: field 'L' is {ep.L} but the pose graph gives {start.L}")
    return start
