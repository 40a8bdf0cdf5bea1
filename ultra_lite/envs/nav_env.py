"""The two Gymnasium envs: ``UltraLite/ImageGoal-v1`` and ``UltraLite/ObjectGoal-v1``.

Both are single-episode views of :class:`~ultra_lite.envs.core.NavCore`, so they share every
rule with the batched env. ``environment.md`` is their full page; in short:

**Action space** ``Discrete(6)``: :class:`~ultra_lite.world.lattice.Action` — MoveAhead (0.25 m,
or the diagonal neighbour at 45-degree headings), RotateLeft/RotateRight (45 degrees),
LookUp/LookDown (30 degrees, horizons -30/0/+30), Done.

**Observation space** ``Dict``, by ``observation=`` (default ``"features"``):

* ``"features"``: ``features (D,) float32``, the frozen encoder's features of the view (D =
  ``FEATURE_DIM`` = 256; :mod:`ultra_lite.perception.features`), and for image goals
  ``goal_features (D,) float32``, those of the view at s*;
* ``"rgb"``: ``rgb (H, W, 3) uint8`` and for image goals ``goal_rgb (H, W, 3) uint8``;
* ``"both"``: all of them.

Object goals add ``goal_class`` (``Discrete(C)``, index into ``ALL_TARGETS``) and ``goal_vector
(D_w,) float32`` (the class's word vector) in every mode.

**Rewards**: +5 for a successful Done, -0.01 for every other step (SAVN).

**Episode end**: ``terminated`` on Done (successful or not); ``truncated`` by the registered
time limit (50 steps; evaluation uses 100).

**Starting state**: drawn from ``self.np_random`` unless ``reset(options=...)`` pins ``scene``,
``pose`` ``(x, y, heading, horizon)`` or ``target`` (a pose for image goals, a class name for
object goals); ``pose`` and a pose ``target`` need ``scene`` when the env has several scenes.
Any other key is a ValueError that lists the valid ones. Starts look straight ahead (horizon 0).

**After the end**: once an episode has terminated (Done) or been truncated (the registered time
limit), ``step()`` raises ``gymnasium.error.ResetNeeded`` until ``reset()``.

**info**: ``scene``, ``pose``, ``target``, ``shortest_path_length`` (L: poses on the shortest
path, start included), ``collided``, and on Done ``success``.

Version history (``environment.md``, "Version history"): v0, the first release, judged success
geometrically; v1 judges it in image space (``envs.success``), takes ``observation=`` (features by
default), validates its arguments and reset options and refuses ``step()`` after the end. Only v1
is registered (``gym.make`` of a v0 id names v1).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded

from ultra_lite.envs.core import EpisodeStart, ImageGoalSpec, NavCore, ObjectGoalSpec
from ultra_lite.envs.scene_cache import SceneTable
from ultra_lite.envs.tasks import ImageGoalTask
from ultra_lite.perception.features import FEATURE_MAX
from ultra_lite.render.topdown import draw_topdown
from ultra_lite.world.lattice import NUM_ACTIONS, Action, from_lattice, to_lattice
from ultra_lite.world.scene import ALL_TARGETS
from ultra_lite.world.splits import split_scenes

_UNBOUNDED_STEPS = 10**9  # the registered TimeLimit wrapper truncates, not the env


OPTION_KEYS = ("scene", "pose", "target")
"""The keys ``reset(options=...)`` accepts (both envs)."""


class EpisodeEndGuard(gym.Wrapper):
    """Refuses ``step()`` after a terminated or truncated step until ``reset()`` (Gymnasium's
    convention; applied by ``gym.make`` above the time limit, which is what truncates)."""

    def __init__(self, env):
        super().__init__(env)
        self._ended = False

    def reset(self, **kwargs):
        self._ended = False
        return self.env.reset(**kwargs)

    def step(self, action):
        if self._ended:
            raise ResetNeeded("step() after the episode ended (terminated or truncated); call reset() first")
        out = self.env.step(action)
        self._ended = bool(out[2] or out[3])
        return out


class _NavEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, split: str, scenes=None, width: int = 64, height: int = 64, render_mode: str | None = None,
                 observation: str = "features", encoder=None):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode={render_mode!r}: supported {self.metadata['render_modes']}")
        self.render_mode = render_mode
        self.split = split
        for name, v in (("width", width), ("height", height)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 8 <= v <= 256:
                raise ValueError(f"{name}={v!r}: the camera's {name} is a whole number of pixels from 8 to 256")
        if isinstance(scenes, str):
            scenes = [s.strip() for s in scenes.split(",") if s.strip()]  # one id, or ids separated by commas
        elif scenes is not None:
            if not hasattr(scenes, "__iter__"):
                raise ValueError(f"scenes={scenes!r}: expected a scene id or a list of scene ids")
            scenes = list(scenes)
            if not all(isinstance(s, str) for s in scenes):
                raise ValueError(f"scenes={scenes!r}: expected a scene id or a list of scene ids")
        self.table = SceneTable(list(scenes) if scenes is not None else split_scenes(split), int(width), int(height),
                                observation=observation, encoder=encoder)
        self.observation = self.table.observation
        self.core = NavCore(self.table, 1, _UNBOUNDED_STEPS)
        self.action_space = spaces.Discrete(NUM_ACTIONS)
        self._rgb_space = spaces.Box(0, 255, (height, width, 3), dtype=np.uint8)
        self._view_spaces: dict = {}
        if self.table.use_features:  # resolves the encoder now: missing weights fail here
            # the encoder's trunk ends in a ReLU; the cache stores float16 (features.FEATURE_MAX)
            self._feature_space = spaces.Box(0.0, FEATURE_MAX, (self.table.feature_dim,), dtype=np.float32)
            self._view_spaces["features"] = self._feature_space
        if self.table.use_rgb:
            self._view_spaces["rgb"] = self._rgb_space
        self._path: list[tuple] = []
        self._collided = False
        self._ended = True  # no episode yet: step() needs reset() first

    def _options(self, options) -> dict:
        if options is None:
            return {}
        if not isinstance(options, dict):
            raise ValueError(f"options={options!r}: expected a dict with the keys {', '.join(OPTION_KEYS)}")
        for k in options:
            if k not in OPTION_KEYS:
                raise ValueError(f"options: unknown key {k!r}; valid keys: {', '.join(map(repr, OPTION_KEYS))}")
        return dict(options)

    def _scene_option(self, options: dict) -> int | None:
        if options.get("scene") is not None:
            return self.table.scene_index(options["scene"])
        if len(self.table.scene_ids) == 1:
            return 0
        pinned = [k for k in ("pose", "target") if options.get(k) is not None and self._is_pose_key(k)]
        if pinned:
            raise ValueError(f"options: {pinned[0]!r} needs 'scene' too (this env has {len(self.table.scene_ids)} scenes)")
        return None

    def _is_pose_key(self, key: str) -> bool:
        return key == "pose"

    @staticmethod
    def _pose_option(options: dict, key: str):
        """``options[key]`` as a canonical ``(x, y, heading, horizon)`` tuple, or None if absent."""
        value = options.get(key)
        if value is None:
            return None
        from ultra_lite.world.lattice import PoseError

        try:
            return from_lattice(to_lattice(value))
        except PoseError as e:
            raise PoseError(f"options[{key!r}]: {e}") from None

    def _begin(self, ep: EpisodeStart) -> tuple[dict, dict]:
        self.core.begin(0, ep)
        self._collided = False
        self._ended = False
        self._path = [self.core.public_pose(0)]
        return self._get_obs(), self._get_info()

    def step(self, action):
        if self._ended:
            raise ResetNeeded("step() after the episode ended (or before the first reset()); call reset() first")
        if isinstance(action, (bool, np.bool_)) or not (isinstance(action, (int, np.integer)) and 0 <= action < NUM_ACTIONS):
            raise ValueError(f"action={action!r} is not one of the six actions 0..5 ({', '.join(a.name for a in Action)})")
        reward, terminated, _, success, self._collided = self.core.step_one(int(action), self._success)
        info = self._get_info()
        self._path.append(info["pose"])
        if terminated:
            info["success"] = success
            self._ended = True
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

    def _view(self) -> dict:
        return self.table.observe(int(self.core.pose[0]))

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
    """Image-goal navigation (meta-training): reach the pose whose view is the goal
    (``goal_features`` / ``goal_rgb``)."""

    def __init__(self, split: str = "meta_train", scenes=None, width: int = 64, height: int = 64,
                 render_mode: str | None = None, observation: str = "features", encoder=None):
        super().__init__(split, scenes, width, height, render_mode, observation, encoder)
        self.goals = ImageGoalSpec(self.table)
        self.observation_space = spaces.Dict({
            **self._view_spaces, **{"goal_" + k: v for k, v in self._view_spaces.items()},
        })
        self._goal: dict = {}

    def _is_pose_key(self, key: str) -> bool:
        return key in ("pose", "target")

    def set_task(self, task: ImageGoalTask) -> tuple[dict, dict]:
        """Start an episode of a fixed task (s_0, s*, o*)."""
        ep = self.goals.start_from_task(task)
        self._goal = self.table.observe(int(ep.target_pose), "goal_")
        return self._begin(ep)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = self._options(options)
        pose, target = self._pose_option(options, "pose"), self._pose_option(options, "target")
        task = self.goals.sample_task(self.np_random, self._scene_option(options))
        task = ImageGoalTask(task.scene, task.start if pose is None else pose, task.target if target is None else target)
        return self.set_task(task)

    def _get_obs(self) -> dict:
        return {**self._view(), **{k: v.copy() for k, v in self._goal.items()}}


class ObjectGoalEnv(_NavEnv):
    """Object-goal navigation (meta-testing): find an instance of the class named by ``goal_vector``."""

    def __init__(self, split: str = "train", scenes=None, width: int = 64, height: int = 64,
                 render_mode: str | None = None, observation: str = "features", encoder=None):
        super().__init__(split, scenes, width, height, render_mode, observation, encoder)
        self.goals = ObjectGoalSpec(self.table)
        dim = self.goals.vectors.shape[1]
        self.observation_space = spaces.Dict({
            **self._view_spaces,
            "goal_class": spaces.Discrete(len(ALL_TARGETS)),
            "goal_vector": spaces.Box(-1.0, 1.0, (dim,), dtype=np.float32),  # unit-norm word vectors
        })

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = self._options(options)
        pose = self._pose_option(options, "pose")
        target = options.get("target")
        if target is not None and not isinstance(target, str):
            raise ValueError(f"options['target']={target!r}: expected a class name, one of {list(ALL_TARGETS)}")
        ep = self.goals.sample(self.np_random, self._scene_option(options), pose, target)
        return self._begin(ep)

    def _get_obs(self) -> dict:
        c = self.core.starts[0].target_cls
        return {**self._view(), "goal_class": np.int64(c), "goal_vector": self.goals.vectors[c].copy()}
