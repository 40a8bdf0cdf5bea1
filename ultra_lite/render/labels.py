"""Per-pixel labels -> what a Done would see: the image-space success test (docs/design.md, "The tasks").

The camera's label render (:meth:`~ultra_lite.render.camera.Camera.render_labels`) gives, for the
same pixels as the RGB image, the box each pixel shows and its depth. An object-goal Done
succeeds iff some instance of the target class covers at least :data:`MIN_TARGET_PIXELS` pixels
of the 64x64 frame whose depth is within the visibility distance (1.5 m, AI2-THOR's default that
SAVN keeps). The test is made on the rendered frame, so a rewarded Done always has the target in
view: what the agent sees and what it is rewarded for agree by construction.

``MIN_TARGET_PIXELS = 4`` at 64x64 (a 2x2 patch, 0.1 % of the frame): at 1.5 m a 15 cm object
spans about 3x3 pixels, so every target class can be recognised at the visibility distance, and
a sliver of one or two pixels at the image's edge does not count. Success is always judged at
:data:`SUCCESS_IMAGE_SIZE` whatever size the agent observes, so the task (and the fixed
evaluation episodes' L) does not depend on the observation size.
"""

from __future__ import annotations

import numpy as np

from ..world.lattice import VISIBILITY_DISTANCE
from ..world.scene import ALL_TARGETS

__all__ = ["MIN_TARGET_PIXELS", "SUCCESS_IMAGE_SIZE", "class_pixel_counts", "class_success"]

MIN_TARGET_PIXELS = 4
"""Pixels of one target instance, within the visibility distance, that a successful Done needs (64x64)."""
SUCCESS_IMAGE_SIZE = (64, 64)
"""(height, width) at which success is judged."""


def class_pixel_counts(
    instance: np.ndarray, depth: np.ndarray, box_class: np.ndarray, max_dist: float = VISIBILITY_DISTANCE
) -> np.ndarray:
    """Largest per-instance pixel count of each target class within ``max_dist``.

    ``instance`` (N, H, W) int box indices (-1 background), ``depth`` (N, H, W) metres,
    ``box_class`` (n_boxes,) class index per box (-1 furniture). Returns ``(N, C)`` int32, C =
    ``len(ALL_TARGETS)``: entry [n, c] is the pixel count of the most visible instance of class c
    in frame n (0 when none).
    """
    instance = np.asarray(instance)
    n_frames = instance.shape[0]
    box_class = np.asarray(box_class)
    nb = len(box_class)
    near = (instance >= 0) & (np.asarray(depth) <= max_dist + 1e-6)
    frame = np.broadcast_to(np.arange(n_frames)[:, None, None], instance.shape)
    key = frame[near].astype(np.int64) * max(nb, 1) + instance[near]
    per_box = np.bincount(key, minlength=n_frames * max(nb, 1)).reshape(n_frames, max(nb, 1))[:, :nb]
    out = np.zeros((n_frames, len(ALL_TARGETS)), dtype=np.int32)
    for b in np.flatnonzero(box_class >= 0):
        c = int(box_class[b])
        np.maximum(out[:, c], per_box[:, b], out=out[:, c])
    return out


def class_success(
    instance: np.ndarray,
    depth: np.ndarray,
    box_class: np.ndarray,
    max_dist: float = VISIBILITY_DISTANCE,
    min_pixels: int = MIN_TARGET_PIXELS,
) -> np.ndarray:
    """``(N, C)`` bool: would a Done in frame n succeed for target class c (see the module docstring)."""
    return class_pixel_counts(instance, depth, box_class, max_dist) >= min_pixels
