"""The scene cache: per scene, a runtime (scene + pose graph + camera + image cache), built once
and shared by every env, generator and evaluation of the process.

The learner never renders in its inner loop. :class:`SceneTable` concatenates several scenes into
one global pose index so that a batch of envs spread over many scenes steps with a handful of
numpy calls, and serves what the envs observe (``observation=``):

* ``"features"`` (the default): the frozen encoder's features of every pose, computed for a whole
  scene in one batch on its first use and cached in the process and on disk
  (:mod:`ultra_lite.perception.features`);
* ``"rgb"``: the egocentric images, all of a scene's poses rendered in one batch on its first use
  (so that a new pose is never rendered alone) and kept in the scene's :class:`PoseImageCache`;
* ``"both"``: both (the features then come from the same images).

A scene's first use is the first look-up of one of its poses, not the table's construction, so
a table over many scenes pays only for the scenes its episodes visit.
"""

from __future__ import annotations

import functools
import json
import time
from pathlib import Path

import numpy as np

from ultra_lite.perception.features import check_observation, in_fill_order, resolve_encoder, scene_features
from ultra_lite.render.cache import PoseImageCache
from ultra_lite.render.camera import Camera
from ultra_lite.world.graph import PoseGraph, pose_graph
from ultra_lite.world.lattice import HORIZONS_DEG, Action
from ultra_lite.world.scene import ALL_TARGETS, DATA_DIR, Scene, load_scene

EMBEDDINGS_FILE = DATA_DIR / "embeddings" / "targets.json"


class SceneRuntime:
    """One scene, ready to step: geometry, graph, and (built on first need: a feature-mode env
    never renders once the scene's features are cached) its camera and image cache."""

    def __init__(self, scene: Scene, graph: PoseGraph, width: int = 64, height: int = 64):
        self.scene, self.graph, self.width, self.height = scene, graph, width, height

    @functools.cached_property
    def camera(self) -> Camera:
        return Camera(self.scene, width=self.width, height=self.height)

    @functools.cached_property
    def cache(self) -> PoseImageCache:
        return PoseImageCache(self.camera, self.graph.poses)

    def images(self, indices) -> np.ndarray:
        """Egocentric images at pose indices: ``(N,) -> (N, H, W, 3) uint8``."""
        return self.cache.get(np.asarray(indices, dtype=np.int64).reshape(-1))


@functools.cache
def get_runtime(scene_id: str, width: int = 64, height: int = 64) -> SceneRuntime:
    """The shared runtime of a scene (cached per process: its image cache fills on the scene's
    first image look-up, at most ``P x H x W x 3`` bytes, e.g. 160 MB for the largest room at 64x64)."""
    scene = load_scene(scene_id)
    return SceneRuntime(scene, pose_graph(scene), width, height)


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
    offsets applied. ``features(g)`` gathers the frozen features ``(N, D) float32`` of global pose
    indices ``g`` (``observation`` "features" or "both"); ``images(g)`` the egocentric images
    (``observation`` "rgb" or "both") from the scenes' shared caches (:func:`get_runtime`), so every
    env of a process that visits a pose reuses the one image rendered for it. ``encoder``: ``None``
    (``$ULTRA_LITE_ENCODER``, else the committed weights), a path or a ``FrozenEncoder``; it is
    loaded on first need (:attr:`encoder`, which the envs read at construction, so missing
    weights fail there, naming the file).
    """

    def __init__(self, scene_ids, width: int = 64, height: int = 64, observation: str = "features", encoder=None):
        self.observation = check_observation(observation)
        self.scene_ids = tuple(scene_ids)
        if not self.scene_ids:
            raise ValueError("scenes: need at least one scene")
        self.use_features = observation in ("features", "both")
        self.use_rgb = observation in ("rgb", "both")
        self._encoder_arg = encoder
        self._encoder = None
        self.runtimes = [get_runtime(s, width, height) for s in self.scene_ids]
        sizes = [len(rt.graph.poses) for rt in self.runtimes]
        self.offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        self.next_pose = np.concatenate(
            [rt.graph.next_pose.astype(np.int64) + off for rt, off in zip(self.runtimes, self.offsets[:-1])]
        )
        self.collided = np.concatenate([rt.graph.collided for rt in self.runtimes])
        self.horizon_deg = np.asarray(HORIZONS_DEG, dtype=np.int64)[
            np.concatenate([rt.graph.poses[:, 3] for rt in self.runtimes])]
        """(P_total,) int64: each pose's camera horizon in degrees (positive looks down)."""
        self.scene_of = np.repeat(np.arange(len(sizes)), sizes)
        self.local_of = np.concatenate([np.arange(n) for n in sizes])
        self.height, self.width = height, width
        self._ready = np.zeros(len(sizes), dtype=bool)
        self._all_ready = False
        self._features: list[np.ndarray | None] = [None] * len(sizes)
        self.first_use: dict[str, dict] = {}
        """Per scene prepared so far: how its features/images were obtained and what it cost."""

    @property
    def encoder(self):
        """The frozen encoder (``None`` in "rgb" mode), resolved on first access."""
        if self._encoder is None and self.use_features:
            enc = resolve_encoder(self._encoder_arg)
            if (self.height, self.width) != tuple(enc.image_size):
                raise ValueError(
                    f"width={self.width}, height={self.height}: observation={self.observation!r} needs the "
                    f"encoder's image size {enc.image_size[1]}x{enc.image_size[0]} ({enc.path or 'in memory'}); "
                    "use that size or observation='rgb'"
                )
            self._encoder = enc
        return self._encoder

    @property
    def feature_dim(self) -> int:
        """Length of a feature vector (0 in "rgb" mode)."""
        return self.encoder.feature_dim if self.use_features else 0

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

    # ------------------------------------------------------------------ first use of a scene
    def prepare(self, scene_idx: int) -> None:
        """Make scene ``scene_idx`` ready to look up: in one batch, its images (rgb) and features
        (from the process, the disk cache, or computed and written). Idempotent."""
        s = int(scene_idx)
        if self._ready[s]:
            return
        rt = self.runtimes[s]
        info: dict = {}
        t0 = time.perf_counter()
        if self.use_rgb:
            rt.cache.fill_all()
            info["render_all_s"] = time.perf_counter() - t0
        if self.use_features:
            poses = rt.graph.poses
            # "both": encode the images just rendered; else scene_features builds its cameras (one
            # per thread) only if the features are not cached
            render = (lambda a, b: rt.cache.get(np.arange(a, b))) if self.use_rgb and not rt.cache.bounded else None
            self._features[s] = scene_features(
                rt.scene, poses, self.encoder, render=render, image_size=(rt.height, rt.width), info=info
            )
        info["total_s"] = time.perf_counter() - t0
        self.first_use[rt.scene.id] = info
        self._ready[s] = True
        self._all_ready = bool(self._ready.all())

    def _prepare_for(self, scenes: np.ndarray) -> None:
        if not self._all_ready:
            todo = [s for s in np.unique(scenes) if not self._ready[s]]
            if self.use_features:  # scenes another process is computing last: by then they are on disk
                todo = in_fill_order("features", todo, lambda s: self.runtimes[s].scene.id)
            for s in todo:
                self.prepare(s)

    # ------------------------------------------------------------------ look-ups
    def _need(self, what: str) -> None:
        raise ValueError(
            f"{what}: this table was made with observation={self.observation!r}; "
            f"pass observation='{'rgb' if what.startswith('images') else 'features'}' or 'both'"
        )

    def features(self, g) -> np.ndarray:
        """Frozen features at global pose indices ``g (N,)`` → a new ``(N, D)`` float32 array."""
        if not self.use_features:
            self._need("features")
        g = np.asarray(g, dtype=np.int64)
        scenes = self.scene_of[g]
        self._prepare_for(scenes)
        first = scenes[0] if len(g) else 0
        if (scenes == first).all():
            return np.take(self._features[first], self.local_of[g], axis=0)
        out = np.empty((len(g), self.feature_dim), dtype=np.float32)
        for s in np.unique(scenes):
            sel = scenes == s
            out[sel] = self._features[s][self.local_of[g[sel]]]
        return out

    def feature(self, g: int) -> np.ndarray:
        """The features at one global pose index ``(D,) float32`` (a new array)."""
        s = self.scene_of[g]
        if not self._ready[s]:
            if not self.use_features:
                self._need("features")
            self.prepare(s)
        return self._features[s][self.local_of[g]].copy()

    def images(self, g: np.ndarray) -> np.ndarray:
        """Images at global pose indices ``g`` (N,) → a new ``(N, H, W, 3)`` uint8 array."""
        if not self.use_rgb:
            self._need("images")
        g = np.asarray(g, dtype=np.int64)
        scenes = self.scene_of[g]
        self._prepare_for(scenes)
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
        s = self.scene_of[g]
        if not self._ready[s]:
            if not self.use_rgb:
                self._need("images")
            self.prepare(s)
        return self.runtimes[s].cache.get_one(self.local_of[g])

    def privileged(self, g) -> dict:
        """The env's true state at global pose indices ``g (N,)``, which no learner reads:
        ``privileged_blocked (N,) bool`` (MoveAhead is blocked at the pose) and
        ``privileged_horizon (N,) int64`` (the camera's horizon in degrees, positive down). Only
        the hand-written skills read them (``agents.skills``; the envs' ``privileged=True``)."""
        g = np.asarray(g, dtype=np.int64)
        return {"privileged_blocked": self.collided[g, int(Action.MoveAhead)].astype(bool),
                "privileged_horizon": self.horizon_deg[g].copy()}

    def observe(self, g, prefix: str = "") -> dict:
        """The observation keys of global pose indices ``g`` (an int: one pose; an array: a batch):
        ``{prefix}features`` and/or ``{prefix}rgb`` by the table's mode."""
        out = {}
        if np.ndim(g) == 0:
            if self.use_features:
                out[prefix + "features"] = self.feature(int(g))
            if self.use_rgb:
                out[prefix + "rgb"] = self.image(int(g))
        else:
            if self.use_features:
                out[prefix + "features"] = self.features(g)
            if self.use_rgb:
                out[prefix + "rgb"] = self.images(g)
        return out
