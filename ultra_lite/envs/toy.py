"""A toy batched env with the real envs' interface, for unit tests and for notebook cells that
should train in seconds: a corridor of ``length`` cells drawn as 64x64 images.

The agent starts at ``start`` and must issue Done on ``target``. ``MoveAhead`` steps one cell
right, ``RotateLeft`` one cell left (the other moves do nothing); each costs -0.01, success gives
+5, the cap truncates — the rewards and ``info`` of ``envs.batched``. The image of cell c is a
bright vertical band at c's place; the goal is that image (``goal_rgb``) and a one-hot "word
vector" of the target (``goal_vector``). Same-step autoreset, like the real batched envs.

``observation`` as the real envs': ``"features"`` (the default) gives ``features`` /
``goal_features``, a fixed ``FEATURE_DIM``-d vector per cell (non-negative, like the frozen
encoder's ReLU features, and the same for every seed: a stand-in for the pretrained encoder);
``"rgb"`` gives ``rgb`` / ``goal_rgb``; ``"both"`` all four.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ultra_lite.perception.encoder import FEATURE_DIM
from ultra_lite.world.lattice import Action

OBSERVATIONS = ("features", "rgb", "both")


@dataclass(frozen=True)
class ToyTask:
    """Start and target cells."""

    start: int
    target: int


class ToyCorridorEnv:
    """``num_envs`` corridors stepped together (see the module docstring)."""

    def __init__(self, num_envs: int = 8, length: int = 6, seed: int = 0, max_steps: int = 20,
                 width: int = 64, height: int = 64, task: ToyTask | None = ToyTask(0, 3),
                 observation: str = "features"):
        if observation not in OBSERVATIONS:
            raise ValueError(f"observation={observation!r}: expected one of {OBSERVATIONS}")
        self.observation = observation
        self.num_envs, self.length, self.max_steps = num_envs, length, max_steps
        self.rng = np.random.default_rng(seed)
        self.task = task
        self.images = np.zeros((length, height, width, 3), dtype=np.uint8)
        band = width // length
        for c in range(length):
            self.images[c, :, c * band:(c + 1) * band, :] = 255
            self.images[c, : height // 4, :, 1] = 40 * c  # a second cue: a tinted ceiling
        # A fixed code per cell (seed-independent, as a pretrained encoder's features are).
        self.features = np.abs(np.random.default_rng(12345).standard_normal((length, FEATURE_DIM))).astype(np.float32)
        self.pos = np.zeros(num_envs, dtype=np.int64)
        self.target = np.zeros(num_envs, dtype=np.int64)
        self.steps = np.zeros(num_envs, dtype=np.int64)
        self.L = np.ones(num_envs, dtype=np.int64)

    def set_task(self, task: ToyTask | None) -> None:
        self.task = task

    def _begin(self, k: int) -> None:
        if self.task is None:
            self.pos[k] = 0
            self.target[k] = self.rng.integers(self.length)
        else:
            self.pos[k], self.target[k] = self.task.start, self.task.target
        self.steps[k] = 0
        self.L[k] = abs(int(self.target[k]) - int(self.pos[k])) + 1  # poses on the path, start included

    def _obs(self) -> dict:
        obs = {"goal_vector": np.eye(self.length, dtype=np.float32)[self.target]}
        if self.observation != "rgb":
            obs.update(features=self.features[self.pos], goal_features=self.features[self.target])
        if self.observation != "features":
            obs.update(rgb=self.images[self.pos], goal_rgb=self.images[self.target])
        return obs

    def reset(self, seed: int | None = None) -> dict:
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        for k in range(self.num_envs):
            self._begin(k)
        return self._obs()

    def step(self, actions):
        a = np.asarray(actions, dtype=np.int64)
        L = self.L.copy()
        step = np.where(a == Action.MoveAhead, 1, np.where(a == Action.RotateLeft, -1, 0))
        new = np.clip(self.pos + step, 0, self.length - 1)
        collided = (step != 0) & (new == self.pos)
        self.pos = new
        self.steps += 1
        terminated = a == Action.Done
        success = terminated & (self.pos == self.target)
        truncated = ~terminated & (self.steps >= self.max_steps)
        reward = np.where(success, 5.0, -0.01).astype(np.float32)
        info = {"success": success, "collided": collided, "shortest_path_length": L,
                "episode_steps": self.steps.copy(), "pose_index": self.pos.copy()}
        for k in np.flatnonzero(terminated | truncated):
            self._begin(k)
        return self._obs(), reward, terminated, truncated, info
