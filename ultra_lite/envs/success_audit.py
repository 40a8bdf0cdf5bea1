"""How the success-test bug was found: the old geometric visibility test beside the image.

Until the image-space success rule (:mod:`ultra_lite.envs.success`), a Done succeeded when the
geometric test of :mod:`ultra_lite.world.visibility` said the target was visible: a handful of
sample points of its footprint within 1.5 m, inside the field of view, not occluded. That test
does not look at pixels, so it could reward a Done whose frame holds a sliver of the target, or
none at all. Rendering each pose with the target's pixels recoloured (:func:`highlight_target`)
showed it; :func:`disagreement` counts, over every reachable pose of a scene, where the two tests
disagree.

* :func:`geometric_mask` — ``(P,)`` bool in pose-graph order: the geometric test for a class.
* :func:`class_counts` / :func:`pixel_counts` — ``(P, C)`` / ``(P,)`` int: pixels of the most visible instance of the class within
  the visibility distance, in the 64x64 label render (a Done succeeds iff ``>= MIN_TARGET_PIXELS``).
* :func:`disagreement` — per target class of a scene: how many poses each test accepts, and how
  many only one of them does.
"""

from __future__ import annotations

import numpy as np

from ultra_lite.envs.success import RENDER_CHUNK
from ultra_lite.render.camera import Camera
from ultra_lite.render.labels import MIN_TARGET_PIXELS, SUCCESS_IMAGE_SIZE, class_pixel_counts
from ultra_lite.world.graph import pose_graph
from ultra_lite.world.lattice import GRID, VISIBILITY_DISTANCE
from ultra_lite.world.scene import ALL_TARGETS, load_scene
from ultra_lite.world.visibility import visibility_table

__all__ = ["HIGHLIGHT_RGB", "class_counts", "disagreement", "geometric_mask", "highlight_target", "pixel_counts"]

HIGHLIGHT_RGB = (255, 0, 255)
"""The colour :func:`highlight_target` paints the target's pixels (magenta: no scene uses it)."""


def _class_index(scene_id: str, target: str) -> int:
    if target not in ALL_TARGETS:
        raise ValueError(f"target: {target!r} is not a target class (one of {', '.join(ALL_TARGETS)})")
    if target not in load_scene(scene_id).target_classes:
        raise ValueError(f"target: {target!r} has no instance in scene {scene_id!r}")
    return ALL_TARGETS.index(target)


def geometric_mask(scene_id: str, target: str) -> np.ndarray:
    """``(P,)`` bool, pose-graph order: some instance of ``target`` passes the geometric test."""
    _class_index(scene_id, target)
    graph = pose_graph(scene_id)
    table = visibility_table(graph.scene, graph.positions * GRID, graph.scene.instances(target), VISIBILITY_DISTANCE)
    return table.any(axis=-1).reshape(-1)  # (N, heading, horizon) -> position-major, as the graph's poses


def class_counts(scene_id: str, pose_idx=None) -> np.ndarray:
    """``(n, C)`` int32, C = ``len(ALL_TARGETS)``: pixels of the most visible instance of each class
    within the visibility distance in the 64x64 label render of poses ``pose_idx`` (default: every
    pose of the scene's graph), rendered in one pass per chunk."""
    graph = pose_graph(scene_id)
    idx = np.arange(graph.num_poses) if pose_idx is None else np.asarray(pose_idx, dtype=np.int64).reshape(-1)
    height, width = SUCCESS_IMAGE_SIZE
    camera = Camera(graph.scene, width=width, height=height)
    out = np.zeros((len(idx), len(ALL_TARGETS)), dtype=np.int32)
    for s in range(0, len(idx), RENDER_CHUNK):
        instance, depth = camera.render_labels(graph.poses[idx[s : s + RENDER_CHUNK]])
        out[s : s + RENDER_CHUNK] = class_pixel_counts(instance, depth, camera.box_class, VISIBILITY_DISTANCE)
    return out


def pixel_counts(scene_id: str, target: str, pose_idx=None) -> np.ndarray:
    """``(n,)`` int32: :func:`class_counts` of ``target`` alone (a Done there succeeds iff the count
    is at least ``MIN_TARGET_PIXELS``)."""
    return class_counts(scene_id, pose_idx)[:, _class_index(scene_id, target)]


def disagreement(scene_id: str, targets=None) -> list[dict]:
    """Per target class of ``scene_id`` (or ``targets``): ``{target, poses, geometric, image,
    geometric_only, image_only}`` counted over every reachable pose (``image``: a Done succeeds
    under the image rule, ``>= MIN_TARGET_PIXELS`` pixels)."""
    targets = list(targets) if targets is not None else list(load_scene(scene_id).target_classes)
    counts = class_counts(scene_id)
    rows = []
    for target in targets:
        geo = geometric_mask(scene_id, target)
        img = counts[:, _class_index(scene_id, target)] >= MIN_TARGET_PIXELS
        rows.append({"target": target, "poses": int(len(geo)), "geometric": int(geo.sum()), "image": int(img.sum()),
                     "geometric_only": int((geo & ~img).sum()), "image_only": int((img & ~geo).sum())})
    return rows


def highlight_target(rgb: np.ndarray, instance: np.ndarray, box_class: np.ndarray, target: str,
                     color=HIGHLIGHT_RGB) -> np.ndarray:
    """A copy of ``rgb`` ((N, H, W, 3) or (H, W, 3) uint8) with every pixel of a ``target``
    instance (from the same pass's ``instance`` labels) painted ``color``."""
    if target not in ALL_TARGETS:
        raise ValueError(f"target: {target!r} is not a target class (one of {', '.join(ALL_TARGETS)})")
    cls = np.append(np.asarray(box_class, dtype=np.int64), -1)[np.asarray(instance, dtype=np.int64)]
    out = np.array(rgb, copy=True)
    out[cls == ALL_TARGETS.index(target)] = color
    return out
