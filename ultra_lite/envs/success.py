"""Where an object-goal Done succeeds: the one success table that the envs, the batched env,
evaluation, the fixed episodes' L, the demo and the notebooks all read.

The rule is judged in image space (:mod:`ultra_lite.render.labels`): a Done at a pose succeeds
for target class ``c`` iff, in the camera's label render of that pose at the canonical
:data:`~ultra_lite.render.labels.SUCCESS_IMAGE_SIZE` (64x64), some instance of ``c`` covers at
least :data:`~ultra_lite.render.labels.MIN_TARGET_PIXELS` pixels whose depth is within the
visibility distance (1.5 m). Success is a property of the task, so it is always judged at 64x64,
whatever size the agent observes.

:func:`success_table` renders the labels of every reachable lattice pose of a scene in one batch
(in chunks, so memory stays small) the first time the scene is asked for, and keeps the table for
the rest of the process. Rows follow the pose graph's order (:mod:`ultra_lite.world.graph`),
columns ``ALL_TARGETS``. The table is also kept on disk (:func:`cache_dir`, a few tens of kB a
scene), in a file named by a key over everything it depends on: the scene's content, its pose
order, the rule's constants and the source of the camera, the rule and this module. A file with
another key is never read; an unreadable or malformed one is recomputed and replaced; writes are
atomic (a temporary file in the same directory, then ``os.replace``). ::

    from ultra_lite.envs import success_poses
    success_poses("kitchen_00", "Fridge")   # [(x, y, heading, horizon), ...]

The geometric test of :mod:`ultra_lite.world.visibility` (``PoseGraph.visible_mask``) is not the
success rule; it serves only the scene generator's acceptance test.
"""

from __future__ import annotations

import functools
import hashlib
import os
import tempfile
from pathlib import Path

import numpy as np

from ultra_lite.perception.features import CACHE_ENV, fill_lock, remove_stale_tmp, warn_cache_once
from ultra_lite.perception.features import cache_dir as features_cache_dir
from ultra_lite.render.camera import Camera
from ultra_lite.render.labels import MIN_TARGET_PIXELS, SUCCESS_IMAGE_SIZE, class_success
from ultra_lite.world.graph import PoseGraph, pose_graph
from ultra_lite.world.lattice import VISIBILITY_DISTANCE, LatticePose, from_lattice
from ultra_lite.world.scene import ALL_TARGETS, Scene, load_scene

__all__ = [
    "CACHE_ENV",
    "RENDER_CHUNK",
    "cache_dir",
    "compute_success_table",
    "distance_to_success",
    "success_mask",
    "success_poses",
    "success_table",
]

RENDER_CHUNK = 2048
"""Poses whose labels are rendered and reduced together (about 30 MB of labels and depth)."""
_SOURCES = ("render/camera.py", "render/labels.py", "envs/success.py")


def cache_dir() -> Path:
    """Where the success tables are kept on disk: the kit's cache directory
    (:func:`ultra_lite.perception.features.cache_dir`, ``$ULTRA_LITE_CACHE``) / ``success``."""
    return features_cache_dir() / "success"


@functools.cache
def _code_key() -> bytes:
    pkg = Path(__file__).resolve().parents[1]
    return b"".join(hashlib.sha256((pkg / f).read_bytes()).digest() for f in _SOURCES)


def _table_key(scene: Scene, graph: PoseGraph) -> str:
    h = hashlib.sha256()
    h.update(scene.to_json().encode())
    h.update(np.ascontiguousarray(graph.poses, dtype=np.int32).tobytes())
    h.update(repr((MIN_TARGET_PIXELS, VISIBILITY_DISTANCE, SUCCESS_IMAGE_SIZE, ALL_TARGETS)).encode())
    h.update(_code_key())
    return h.hexdigest()[:32]


def _read_cached(path: Path, key: str, shape: tuple[int, int]) -> np.ndarray | None:
    try:
        with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as z:  # fh: closed even when np.load fails
            if str(z["key"]) != key:
                return None
            table = np.unpackbits(z["bits"], axis=0, count=shape[0]).astype(bool)
    except FileNotFoundError:
        return None
    except Exception as e:  # noqa: BLE001 - any damage (empty, truncated, not a zip, bad arrays): recompute
        warn_cache_once(path, f"{path}: a damaged success-table cache file ({type(e).__name__}: "
                        f"{(str(e).splitlines() or [''])[0][:120]}); recomputing it")
        return None
    if table.shape != shape:
        warn_cache_once(path, f"{path}: a success-table cache file of another shape; recomputing it")
        return None
    return table


def _write_cached(path: Path, key: str, table: np.ndarray) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.stem, suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as f:
                np.savez(f, key=np.array(key), bits=np.packbits(table, axis=0))
            os.replace(tmp, path)
            remove_stale_tmp(path.parent)
            for old in path.parent.glob(f"{path.stem.rsplit('-', 1)[0]}-*.npz"):
                if old != path:  # tables under an older key are never read again
                    old.unlink(missing_ok=True)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    except OSError as e:  # a read-only or full cache directory only costs the recomputation next time
        warn_cache_once(path.parent, f"{path.parent}: the success-table cache cannot be written "
                        f"({e.strerror or e}); every process recomputes its scenes' tables. Point "
                        f"${CACHE_ENV} at a writable directory")


def compute_success_table(scene: Scene, graph: PoseGraph | None = None) -> np.ndarray:
    """``(P, C)`` bool, uncached: row = pose index of ``graph`` (default: the scene's pose graph),
    column = index into ``ALL_TARGETS``; True where a Done succeeds for that class."""
    graph = graph or pose_graph(scene)
    height, width = SUCCESS_IMAGE_SIZE
    camera = Camera(scene, width=width, height=height)
    out = np.zeros((graph.num_poses, len(ALL_TARGETS)), dtype=bool)
    for s in range(0, graph.num_poses, RENDER_CHUNK):
        instance, depth = camera.render_labels(graph.poses[s : s + RENDER_CHUNK])
        out[s : s + RENDER_CHUNK] = class_success(
            instance, depth, camera.box_class, VISIBILITY_DISTANCE, MIN_TARGET_PIXELS
        )
    return out


@functools.cache
def success_table(scene_id: str) -> np.ndarray:
    """The committed scene's success table (:func:`compute_success_table`): read from the disk
    cache when its key matches, else computed and stored there; cached for the process; read-only."""
    scene = load_scene(scene_id)
    graph = pose_graph(scene)
    key = _table_key(scene, graph)
    path = cache_dir() / f"{scene_id}-{key}.npz"
    shape = (graph.num_poses, len(ALL_TARGETS))
    table = _read_cached(path, key, shape)
    if table is None:
        with fill_lock("success", scene_id):  # one process computes a scene's table; the others wait, then read it
            table = _read_cached(path, key, shape)
            if table is None:
                table = compute_success_table(scene, graph)
                _write_cached(path, key, table)
    table.setflags(write=False)
    return table


def success_mask(scene_id: str, target: str) -> np.ndarray:
    """``(P,)`` bool (read-only): the poses of ``scene_id`` where a Done succeeds for ``target``.

    Raises ValueError naming the class when it is not a target class or the scene holds no
    instance of it.
    """
    if target not in ALL_TARGETS:
        raise ValueError(f"target: {target!r} is not a target class (one of {', '.join(ALL_TARGETS)})")
    scene = load_scene(scene_id)
    if target not in scene.target_classes:
        raise ValueError(
            f"target: {target!r} has no instance in scene {scene_id!r} "
            f"(present: {', '.join(scene.target_classes)})"
        )
    return success_table(scene_id)[:, ALL_TARGETS.index(target)]


@functools.cache
def distance_to_success(scene_id: str, target: str) -> np.ndarray:
    """``(P,)`` int32 (read-only): fewest actions from each pose to one where a Done succeeds for
    ``target`` (-1 where none is reachable, e.g. when no pose shows the target at all)."""
    dist = pose_graph(scene_id).distance_to(success_mask(scene_id, target))
    dist.setflags(write=False)
    return dist


def success_poses(scene_id: str, target: str) -> list[tuple[float, float, int, int]]:
    """The public ``(x, y, heading, horizon)`` poses of ``scene_id`` where a Done succeeds for
    ``target``, in pose-graph order."""
    graph = pose_graph(scene_id)
    return [
        from_lattice(LatticePose(*map(int, graph.poses[k]))) for k in np.flatnonzero(success_mask(scene_id, target))
    ]
