"""A geometric visibility test: the scene generator's acceptance test, not the success rule.

Object-goal success is judged in image space on the camera's label render
(:mod:`ultra_lite.envs.success`, :mod:`ultra_lite.render.labels`). This module only lets the
generator (:mod:`.scene_generator`, which sits below the camera) check cheaply that every target
instance can be seen from some reachable pose.

An instance is visible from a pose when at least one of its *sample points* passes all of:

1. **Distance**: the floor-plane distance from the camera (at the pose's x, y) to the point is at
   most ``max_dist`` (default ``VISIBILITY_DISTANCE`` = 1.5 m, AI2-THOR's default).
2. **Horizontal FOV**: the bearing to the point is within +-45 degrees of the heading.
3. **Vertical FOV**: some part of the object's vertical extent [z base, z top] above that point
   lies within +-45 degrees of the camera's pitch (camera at ``CAMERA_HEIGHT``; positive
   horizon = looking down). The *aim point* is the highest such part.
4. **Not occluded**: the 2D line of sight from the camera to the point crosses no wall segment
   (walls are taller than anything), and the 3D line of sight from the camera to the aim point
   passes through no other box (furniture or object) -- i.e. where the line runs over a box's
   footprint it is never between the box's base and top. The furniture an object stands on
   never occludes it.

Sample points: a 3x3 grid over the footprint (corners, edge midpoints, centre) plus the
footprint point nearest to the camera, all pulled 1 cm inside the footprint so that a point is
never exactly on a wall the object stands against. Taking the nearest point as a sample makes
rule 1 equivalent to "the nearest point of the footprint is within max_dist" whenever that point
is itself in view. This is a deliberately simple, documented stand-in for AI2-THOR's ray casts,
using the same boxes, heights and field of view (``lattice.FOV_DEG``, ``CAMERA_HEIGHT``) as the
raster camera; it tests a handful of points, not pixels, so the two can disagree at the margins
(a sliver of an object at the image's edge).

Everything is vectorized over camera positions: :func:`visibility_table` computes, for N floor
positions and K instances, a ``(N, 8, 3, K)`` table over the 8 headings and 3 horizons.
"""

from __future__ import annotations

import math

import numpy as np

from .lattice import CAMERA_HEIGHT, FOV_DEG, GRID, HORIZONS_DEG, NUM_HEADINGS, VISIBILITY_DISTANCE, to_lattice
from .scene import Box, Scene

_INSET = 0.01
"""Sample points are pulled this far (m) inside the footprint."""
_HALF_FOV = math.radians(FOV_DEG / 2)
_ANGLE_EPS = 1e-9


def _fixed_samples(box: Box) -> np.ndarray:
    """(9, 2) footprint sample points: a 3x3 grid over the inset footprint."""
    x0, y0, x1, y1 = _inset_bounds(box)
    xs = np.array([x0, (x0 + x1) / 2, x1])
    ys = np.array([y0, (y0 + y1) / 2, y1])
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    return np.stack([gx.ravel(), gy.ravel()], axis=-1)


def _inset_bounds(box: Box) -> tuple[float, float, float, float]:
    x0, y0, x1, y1 = box.bounds
    dx = min(_INSET, (x1 - x0) / 4)
    dy = min(_INSET, (y1 - y0) / 4)
    return (x0 + dx, y0 + dy, x1 - dx, y1 - dy)


def _sample_points(cam: np.ndarray, instances: list[Box]) -> np.ndarray:
    """(N, K, 10, 2) sample points: the 9 fixed ones and the nearest one to each camera."""
    fixed = np.stack([_fixed_samples(b) for b in instances])  # (K, 9, 2)
    lo = np.array([_inset_bounds(b)[:2] for b in instances])  # (K, 2)
    hi = np.array([_inset_bounds(b)[2:] for b in instances])
    nearest = np.clip(cam[:, None, :], lo[None], hi[None])  # (N, K, 2)
    n = len(cam)
    return np.concatenate([np.broadcast_to(fixed, (n,) + fixed.shape), nearest[:, :, None, :]], axis=2)


def _wall_blocked(cam: np.ndarray, pts: np.ndarray, walls: np.ndarray) -> np.ndarray:
    """Whether each camera->point segment crosses a wall.

    ``cam``: (M, 2); ``pts``: (M, 2); ``walls``: (W, 2, 2). Returns (M,) bool. A crossing needs
    the two segment ends strictly on opposite sides of the wall's line; touching a wall's end
    (a door jamb) counts, running along a wall's line does not.
    """
    if len(walls) == 0 or len(cam) == 0:
        return np.zeros(len(cam), dtype=bool)
    p, r = cam[:, None, :], (pts - cam)[:, None, :]  # (M, 1, 2)
    a, s = walls[None, :, 0, :], (walls[:, 1, :] - walls[:, 0, :])[None]  # (1, W, 2)

    def cross(u, v):
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    o1 = cross(r, a - p)  # sides of the wall's ends w.r.t. the line of sight
    o2 = cross(r, a + s - p)
    o3 = cross(s, p - a)  # sides of the line of sight's ends w.r.t. the wall
    o4 = cross(s, p + r - a)
    return ((o1 * o2 <= 0) & (o3 * o4 < 0)).any(axis=1)


def _slab_interval(cam: np.ndarray, pts: np.ndarray, boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Parameter interval [t0, t1] of each segment cam + t (pts - cam), t in [0, 1], inside each box.

    ``cam``, ``pts``: (M, 2); ``boxes``: (B, 4) as (xmin, ymin, xmax, ymax). Returns t0, t1 of
    shape (M, B); the segment meets the box's interior when t0 < t1.
    """
    d = (pts - cam)[:, None, :]  # (M, 1, 2)
    o = cam[:, None, :]
    lo, hi = boxes[None, :, :2], boxes[None, :, 2:]
    with np.errstate(divide="ignore", invalid="ignore"):
        ta = (lo - o) / d
        tb = (hi - o) / d
    # A zero direction component: inside the slab for all t, or never.
    parallel = d == 0
    inside = (o > lo) & (o < hi)
    tmin = np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(ta, tb))
    tmax = np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(ta, tb))
    t0 = np.maximum(tmin.max(axis=-1), 0.0)
    t1 = np.minimum(tmax.min(axis=-1), 1.0)
    return t0, t1


def visibility_table(
    scene: Scene, xy: np.ndarray, instances: list[Box], max_dist: float = VISIBILITY_DISTANCE
) -> np.ndarray:
    """Visibility of ``instances`` from cameras at floor positions ``xy``.

    ``xy``: (N, 2) metres. Returns ``(N, NUM_HEADINGS, len(HORIZONS_DEG), K)`` bool, K =
    ``len(instances)``: entry [n, h, v, k] is True when instance k is visible from the pose at
    xy[n] with heading index h and horizon index v (see the module docstring for the rules).
    """
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    n, k_inst = len(xy), len(instances)
    nh, nv = NUM_HEADINGS, len(HORIZONS_DEG)
    out = np.zeros((n, nh, nv, k_inst), dtype=bool)
    if n == 0 or k_inst == 0:
        return out
    pts = _sample_points(xy, instances)  # (N, K, S, 2)
    s_count = pts.shape[2]
    delta = pts - xy[:, None, None, :]
    dist = np.hypot(delta[..., 0], delta[..., 1])  # (N, K, S)
    # Only rays within range are examined further: this prunes almost everything.
    cand = np.nonzero((dist <= max_dist + 1e-9) & (dist > 1e-9))
    if len(cand[0]) == 0:
        return out
    cn, ck, cs = cand
    cam, pt, d = xy[cn], pts[cn, ck, cs], dist[cn, ck, cs]  # (M, 2), (M, 2), (M,)
    walls = np.asarray(scene.walls, dtype=float).reshape(-1, 2, 2)
    clear = ~_wall_blocked(cam, pt, walls)

    # Rule 2: bearing within the horizontal FOV of each heading -> (M, H).
    bearing = np.arctan2(pt[:, 1] - cam[:, 1], pt[:, 0] - cam[:, 0])
    headings = np.arange(nh) * (2 * math.pi / nh)
    off = np.angle(np.exp(1j * (bearing[:, None] - headings[None, :])))
    in_h = np.abs(off) <= _HALF_FOV + _ANGLE_EPS

    # Rule 3: the part of [base, top] inside the vertical FOV of each horizon -> (M, V).
    zb = np.array([b.z[0] for b in instances])[ck]
    zt = np.array([b.z[1] for b in instances])[ck]
    pitch = np.radians(np.array(HORIZONS_DEG, dtype=float))  # positive = down
    z_low = CAMERA_HEIGHT + d[:, None] * np.tan(-pitch[None, :] - _HALF_FOV)
    z_high = CAMERA_HEIGHT + d[:, None] * np.tan(-pitch[None, :] + _HALF_FOV)
    aim = np.minimum(zt[:, None], z_high)
    in_v = aim >= np.maximum(zb[:, None], z_low) - 1e-9

    # Rule 4 (boxes): the 3D line of sight to the aim point over each box's footprint -> (M, V).
    occluded = _box_occluded(scene, instances, ck, cam, pt, aim)
    ok = clear[:, None, None] & in_h[:, :, None] & (in_v & ~occluded)[:, None, :]  # (M, H, V)
    # Any sample point of an instance suffices.
    flat = np.zeros((n, k_inst, s_count, nh, nv), dtype=bool)
    flat[cn, ck, cs] = ok
    return flat.any(axis=2).transpose(0, 2, 3, 1)


def _box_occluded(
    scene: Scene, instances: list[Box], ck: np.ndarray, cam: np.ndarray, pt: np.ndarray, aim: np.ndarray
) -> np.ndarray:
    """(M, V) bool: the line of sight from the camera to the aim point passes through a box."""
    boxes = list(scene.furniture) + list(scene.objects)
    if not boxes:
        return np.zeros(aim.shape, dtype=bool)
    bounds = np.array([b.bounds for b in boxes])  # (B, 4)
    base = np.array([b.z[0] for b in boxes])
    top = np.array([b.z[1] for b in boxes])
    # An instance never hides itself, nor does the furniture it stands on.
    ids = [b.id for b in boxes]
    exempt = np.zeros((len(instances), len(boxes)), dtype=bool)
    for k, inst in enumerate(instances):
        exempt[k, ids.index(inst.id)] = True
        if inst.on is not None:
            exempt[k, ids.index(inst.on)] = True
    t0, t1 = _slab_interval(cam, pt, bounds)  # (M, B)
    meets = (t0 < t1) & ~exempt[ck]
    t0, t1 = np.where(meets, t0, 0.0), np.where(meets, t1, 0.0)  # misses may hold +-inf
    # Height of the line of sight at t0 and t1, per horizon: (M, V, B); it is linear in t.
    h0 = CAMERA_HEIGHT + t0[:, None, :] * (aim[:, :, None] - CAMERA_HEIGHT)
    h1 = CAMERA_HEIGHT + t1[:, None, :] * (aim[:, :, None] - CAMERA_HEIGHT)
    through = (np.minimum(h0, h1) < top - 1e-9) & (np.maximum(h0, h1) > base + 1e-9)
    return (meets[:, None, :] & through).any(axis=-1)


def visible_instances(scene: Scene, pose, max_dist: float = VISIBILITY_DISTANCE) -> list[str]:
    """Ids of the scene's objects visible from ``pose``.

    ``pose``: a :class:`~ultra_lite.world.lattice.LatticePose` or ``(x, y, heading, horizon)``
    (metres, degrees; raises PoseError when off the lattice). The pose is not checked for
    reachability: any lattice pose may be asked about.
    """
    p = to_lattice(pose)
    objects = list(scene.objects)
    table = visibility_table(scene, np.array([[p.i * GRID, p.j * GRID]]), objects, max_dist)
    return [o.id for o, seen in zip(objects, table[0, p.h, p.v]) if seen]
