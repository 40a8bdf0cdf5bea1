"""The two Gymnasium envs: ``UltraLite/ImageGoal-v0`` and ``UltraLite/ObjectGoal-v0``.

Both are single-episode views of :class:`~ultra_lite.envs.core.NavCore`, so they share every
rule with the batched env. ``environment.md`` is their full page; in short:

**Action space** ``Discrete(6)``: :class:`~ultra_lite.world.lattice.Action` — MoveAhead (0.25 m,
or the diagonal neighbour at 45-degree headings), RotateLeft/RotateRight (45 degrees),
LookUp/LookDown (30 degrees, horizons -30/0/+30), Done.

**Observation space** ``Dict``: ``rgb (H, W, 3) uint8`` and the goal — ``goal_rgb (H, W, 3)
uint8`` (image goal) or ``goal_class`` (``Discrete(C)``, index into ``ALL_TARGETS``) and
``goal_vector (D,) float32`` (object goal).

**Rewards**: +5 for a successful Done, -0.01 for every other step (SAVN).

**Episode end**: ``terminated`` on Done (successful or not); ``truncated`` by the registered
time limit (50 steps; evaluation uses 100).

**Starting state**: drawn from ``self.np_random`` unless ``reset(options=...)`` pins ``scene``,
``pose`` ``(x, y, heading, horizon)`` or ``target`` (a pose for image goals, a class name for
object goals). Starts look straight ahead (horizon 0).

**info**: ``scene``, ``pose``, ``target``, ``shortest_path_length`` (L: poses on the shortest
path, start included), ``collided``, and on Done ``success``.

Version history: v0 — first release.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ultra_lite.envs.core import EpisodeStart, ImageGoalSpec, NavCore, ObjectGoalSpec
from ultra_lite.envs.runtime import SceneTable
from ultra_lite.envs.tasks import ImageGoalTask
from ultra_lite.render.topdown import draw_topdown
from ultra_lite.world.lattice import NUM_ACTIONS, Action
from ultra_lite.world.scene import ALL_TARGETS
from ultra_lite.world.splits import split_scenes

_UNBOUNDED_STEPS = 10**9  # the registered TimeLimit wrapper truncates, not the env


class _NavEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, split: str, scenes=None, width: int = 64, height: int = 64, render_mode: str | None = None):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode={render_mode!r}: supported {self.metadata['render_modes']}")
        self.render_mode = render_mode
        self.split = split
        self.table = SceneTable(list(scenes) if scenes is not None else split_scenes(split), width, height)
        self.core = NavCore(self.table, 1, _UNBOUNDED_STEPS)
        self.action_space = spaces.Discrete(NUM_ACTIONS)
        self._rgb_space = spaces.Box(0, 255, (height, width, 3), dtype=np.uint8)
        self._path: list[tuple] = []
        self._collided = False

    def _scene_option(self, options: dict) -> int | None:
        return None if options.get("scene") is None else self.table.scene_index(options["scene"])

    def _begin(self, ep: EpisodeStart) -> tuple[dict, dict]:
        self.core.begin(0, ep)
        self._collided = False
        self._path = [self.core.public_pose(0)]
        return self._get_obs(), self._get_info()

    def step(self, action):
        if not (isinstance(action, (int, np.integer)) and 0 <= action < NUM_ACTIONS):
            raise ValueError(f"action={action!r} is not one of the six actions 0..5 ({', '.join(a.name for a in Action)})")
        reward, terminated, _, success, self._collided = self.core.step_one(int(action), self._success)
        info = self._get_info()
        self._path.append(info["pose"])
        if terminated:
            info["success"] = success
        return self._get_obs(), reward, terminated, False, info

    def _get_info(self) -> dict:
        ep = self.core.starts[0]
        return {
            "scene": self.core.scene_id(0),
            "pose": self.core.public_pose(0),
            "target": ep.target_label,
            "shortest_path_length": int(ep.L),
            "collided": self._collided,
        }

    def _rgb(self) -> np.ndarray:
        return self.table.image(int(self.core.pose[0]))

    def render(self):
        if self.render_mode == "rgb_array":
            rt = self.table.runtimes[self.table.scene_of[self.core.pose[0]]]
            return draw_topdown(rt.scene, pose=self._path[-1], path=self._path)
        return None

    def _success(self, k: int, g: int) -> bool:
        return self.goals.is_success(self.core.starts[k], g)


class ImageGoalEnv(_NavEnv):
    """Image-goal navigation (meta-training): reach the pose whose view is ``goal_rgb``."""

    def __init__(self, split: str = "meta_train", scenes=None, width: int = 64, height: int = 64,
                 render_mode: str | None = None):
        super().__init__(split, scenes, width, height, render_mode)
        self.goals = ImageGoalSpec(self.table)
        self.observation_space = spaces.Dict({"rgb": self._rgb_space, "goal_rgb": self._rgb_space})
        self._goal = np.zeros(self._rgb_space.shape, dtype=np.uint8)

    def set_task(self, task: ImageGoalTask) -> tuple[dict, dict]:
        """Start an episode of a fixed task (s_0, s*, o*)."""
        ep = self.goals.start_from_task(task)
        self._goal = self.table.images(np.array([ep.target_pose]))[0]
        return self._begin(ep)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        s = self._scene_option(options)
        task = self.goals.sample_task(self.np_random, s)
        task = ImageGoalTask(task.scene, options.get("pose") or task.start, options.get("target") or task.target)
        return self.set_task(task)

    def _get_obs(self) -> dict:
        return {"rgb": self._rgb(), "goal_rgb": self._goal.copy()}


class ObjectGoalEnv(_NavEnv):
    """Object-goal navigation (meta-testing): find an instance of the class named by ``goal_vector``."""

    def __init__(self, split: str = "train", scenes=None, width: int = 64, height: int = 64,
                 render_mode: str | None = None):
        super().__init__(split, scenes, width, height, render_mode)
        self.goals = ObjectGoalSpec(self.table)
        dim = self.goals.vectors.shape[1]
        self.observation_space = spaces.Dict({
            "rgb": self._rgb_space,
            "goal_class": spaces.Discrete(len(ALL_TARGETS)),
            "goal_vector": spaces.Box(-1.0, 1.0, (dim,), dtype=np.float32),  # unit-norm word vectors
        })

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        ep = self.goals.sample(self.np_random, self._scene_option(options), options.get("pose"), options.get("target"))
        return self._begin(ep)

    def _get_obs(self) -> dict:
        c = self.core.starts[0].target_cls
        return {"rgb": self._rgb(), "goal_class": np.int64(c), "goal_vector": self.goals.vectors[c].copy()}
