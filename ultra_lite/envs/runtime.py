"""Per-scene runtime: scene + pose graph + camera + image cache, built once and shared.

The learner never renders in its inner loop: every lattice pose's image is rendered once (lazily,
in batches) and then looked up. :class:`SceneTable` concatenates several scenes into one global
pose index so that a batch of envs spread over many scenes steps with a handful of numpy calls.
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ultra_lite.render.cache import PoseImageCache
from ultra_lite.render.camera import Camera
from ultra_lite.world.graph import PoseGraph, pose_graph
from ultra_lite.world.scene import ALL_TARGETS, DATA_DIR, Scene, load_scene

EMBEDDINGS_FILE = DATA_DIR / "embeddings" / "targets.json"


@dataclass
class SceneRuntime:
    """One scene, ready to step: geometry, graph and a lazily filled image cache."""

    scene: Scene
    graph: PoseGraph
    camera: Camera
    cache: PoseImageCache

    def images(self, indices) -> np.ndarray:
        """Egocentric images at pose indices: ``(N,) -> (N, H, W, 3) uint8``."""
        return self.cache.get(np.asarray(indices, dtype=np.int64).reshape(-1))


@functools.cache
def get_runtime(scene_id: str, width: int = 64, height: int = 64) -> SceneRuntime:
    """The shared runtime of a scene (cached per process: its image cache fills as poses are visited,
    at most ``P x H x W x 3`` bytes, e.g. 119 MB for the largest room at 64x64)."""
    scene = load_scene(scene_id)
    graph = pose_graph(scene)
    camera = Camera(scene, width=width, height=height)
    return SceneRuntime(scene, graph, camera, PoseImageCache(camera, graph.poses))


@functools.lru_cache(maxsize=1)
def word_vectors(path: str = str(EMBEDDINGS_FILE)) -> tuple[np.ndarray, tuple[str, ...]]:
    """The target classes' word vectors ``(C, D) float32`` in ``ALL_TARGETS`` order.

    Written once by ``scripts/make_embeddings.py`` (the optional ``embeddings`` extra).
    """
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"{p}: word vectors missing; run scripts/make_embeddings.py")
    d = json.loads(p.read_text())
    missing = [c for c in ALL_TARGETS if c not in d["vectors"]]
    if missing:
        raise ValueError(f"{p}: field 'vectors' lacks the classes {missing}")
    return np.asarray([d["vectors"][c] for c in ALL_TARGETS], dtype=np.float32), ALL_TARGETS


class SceneTable:
    """Several scenes' pose graphs concatenated under one global pose index.

    ``next_pose (P_total, 6)`` and ``collided (P_total, 6)`` are the graphs' transition tables with
    offsets applied; ``images(g)`` gathers egocentric images for global indices ``g`` from the
    scenes' shared caches (:func:`get_runtime`), so every env of a process that visits a pose
    reuses the one image rendered for it.
    """

    def __init__(self, scene_ids, width: int = 64, height: int = 64):
        self.scene_ids = tuple(scene_ids)
        if not self.scene_ids:
            raise ValueError("scenes: need at least one scene")
        self.runtimes = [get_runtime(s, width, height) for s in self.scene_ids]
        sizes = [len(rt.graph.poses) for rt in self.runtimes]
        self.offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        self.next_pose = np.concatenate(
            [rt.graph.next_pose.astype(np.int64) + off for rt, off in zip(self.runtimes, self.offsets[:-1])]
        )
        self.collided = np.concatenate([rt.graph.collided for rt in self.runtimes])
        self.scene_of = np.repeat(np.arange(len(sizes)), sizes)
        self.local_of = np.concatenate([np.arange(n) for n in sizes])
        self.height, self.width = height, width

    @property
    def num_poses(self) -> int:
        return int(self.offsets[-1])

    def scene_index(self, scene_id: str) -> int:
        try:
            return self.scene_ids.index(scene_id)
        except ValueError:
            raise ValueError(f"scene {scene_id!r} is not one of this env's {len(self.scene_ids)} scenes") from None

    def to_global(self, scene_idx: int, local_idx) -> np.ndarray:
        return np.asarray(local_idx, dtype=np.int64) + self.offsets[scene_idx]

    def images(self, g: np.ndarray) -> np.ndarray:
        """Images at global pose indices ``g (N,)`` → a new ``(N, H, W, 3)`` uint8 array."""
        g = np.asarray(g, dtype=np.int64)
        scenes = self.scene_of[g]
        first = scenes[0] if len(g) else 0
        if (scenes == first).all():  # the common case (one task, one scene): a single gather
            return self.runtimes[first].images(self.local_of[g])
        out = np.empty((len(g), self.height, self.width, 3), dtype=np.uint8)
        for s in np.unique(scenes):
            sel = scenes == s
            out[sel] = self.runtimes[s].images(self.local_of[g[sel]])
        return out

    def image(self, g: int) -> np.ndarray:
        """The image at one global pose index (a new array)."""
        return self.runtimes[self.scene_of[g]].cache.get_one(self.local_of[g])
