"""Render benchmarks: raw renders/s (one pose at a time, and batched) and cached look-ups/s.

``bench_render(scene)`` returns a plain dict; ``ultra-lite bench env`` prints it next to the env
step numbers. Measure on one core (``OMP_NUM_THREADS=1``; numpy's element-wise kernels are
single-threaded anyway).
"""

from __future__ import annotations

import time

import numpy as np

from ..world.lattice import GRID, HORIZONS_DEG, NUM_HEADINGS
from ..world.scene import Scene
from .cache import PoseImageCache
from .camera import Camera

__all__ = ["bench_render", "free_lattice_poses"]

AGENT_RADIUS = 0.2


def free_lattice_poses(scene: Scene, radius: float = AGENT_RADIUS) -> np.ndarray:
    """All lattice poses ``(P, 4)`` int ``(i, j, h, v)`` whose position is inside a room, at least
    ``radius`` from every wall and outside every blocking box grown by ``radius``.

    A geometric stand-in for the world's reachable-pose enumeration (no connectivity check), used by
    the benchmark and the tests.
    """
    from .camera import _points_in_polygon

    x0, y0, x1, y1 = scene.bounds()
    i = np.arange(int(np.floor(x0 / GRID)), int(np.ceil(x1 / GRID)) + 1)
    j = np.arange(int(np.floor(y0 / GRID)), int(np.ceil(y1 / GRID)) + 1)
    ii, jj = np.meshgrid(i, j, indexing="ij")
    X, Y = ii * GRID, jj * GRID
    ok = np.zeros(X.shape, dtype=bool)
    for room in scene.rooms:
        ok |= _points_in_polygon(X, Y, room.outline)
    for (ax, ay), (bx, by) in scene.walls:
        ex, ey = bx - ax, by - ay
        s = np.clip(((X - ax) * ex + (Y - ay) * ey) / (ex * ex + ey * ey), 0, 1)
        ok &= np.hypot(X - (ax + s * ex), Y - (ay + s * ey)) >= radius
    for b in list(scene.furniture) + [o for o in scene.objects if o.on is None]:
        bx0, by0, bx1, by1 = b.bounds
        ddx = np.maximum(np.maximum(bx0 - X, X - bx1), 0)
        ddy = np.maximum(np.maximum(by0 - Y, Y - by1), 0)
        ok &= np.hypot(ddx, ddy) >= radius
    pos = np.stack([ii[ok], jj[ok]], axis=-1)
    hv = np.array([(h, v) for h in range(NUM_HEADINGS) for v in range(len(HORIZONS_DEG))])
    P = np.concatenate([np.repeat(pos, len(hv), axis=0), np.tile(hv, (len(pos), 1))], axis=1)
    return P.astype(np.int64)


def _rate(fn, count: int, min_time: float) -> float:
    """Items per second of ``fn()`` (which handles ``count`` items), best of repeated runs."""
    fn()  # warm-up
    best = float("inf")
    spent, reps = 0.0, 0
    while spent < min_time or reps < 3:
        t0 = time.perf_counter()
        fn()
        dt = time.perf_counter() - t0
        best = min(best, dt)
        spent += dt
        reps += 1
    return count / best


def bench_render(scene: Scene, n: int = 2000, batch: int = 256, width: int = 64, height: int = 64,
                 lookup_batch: int = 64, seed: int = 0, min_time: float = 0.3) -> dict:
    """Measure the camera on ``scene``.

    Returns a dict with keys ``scene``, ``width``, ``height``, ``boxes``, ``walls``, ``poses``
    (free lattice poses), ``single_renders_per_s`` (``Camera.render`` one pose per call, over
    ``min(n, 500)`` poses), ``batch_renders_per_s`` (``render_batch`` of ``batch`` poses),
    ``batch_size``, ``cached_lookups_per_s`` (images/s from :class:`PoseImageCache` for batches of
    ``lookup_batch`` cached poses), ``cached_single_lookups_per_s`` (one pose per call),
    ``lookup_batch``, ``cache_fill_s`` (time to fill the whole cache) and ``cache_mb``.
    """
    cam = Camera(scene, width=width, height=height)
    poses = free_lattice_poses(scene)
    if len(poses) == 0:
        raise ValueError(f"bench_render: scene {scene.id!r} has no free lattice pose")
    rng = np.random.default_rng(seed)
    sample = poses[rng.integers(0, len(poses), size=max(n, batch))]
    ns = min(n, 500)
    tuples = [tuple(int(c) for c in p) for p in sample[:ns]]
    from ..world.lattice import LatticePose

    lp = [LatticePose(*p) for p in tuples]

    def single():
        for p in lp:
            cam.render(p)

    single_rate = _rate(single, ns, min_time)
    nb = max(batch, (n // batch) * batch)
    big = sample[:nb] if len(sample) >= nb else sample[rng.integers(0, len(sample), size=nb)]
    out = np.empty((batch,) + cam.shape, dtype=np.uint8)

    def batched():
        for s in range(0, nb, batch):
            cam.render_batch(big[s:s + batch], out=out)

    batch_rate = _rate(batched, nb, min_time)

    cache = PoseImageCache(cam, poses)
    t0 = time.perf_counter()
    cache.fill_all()
    fill_s = time.perf_counter() - t0
    idx = rng.integers(0, len(poses), size=(256, lookup_batch))
    lout = np.empty((lookup_batch,) + cam.shape, dtype=np.uint8)

    def lookups():
        for row in idx:
            cache.get(row, out=lout)

    lookup_rate = _rate(lookups, idx.size, min_time)
    one = idx[:, :1]

    def single_lookups():
        for row in one:
            cache.get(row)

    single_lookup_rate = _rate(single_lookups, len(one), min_time)
    return {
        "scene": scene.id,
        "width": width,
        "height": height,
        "boxes": len(cam.boxes),
        "walls": len(scene.walls),
        "poses": int(len(poses)),
        "single_renders_per_s": round(single_rate, 1),
        "batch_renders_per_s": round(batch_rate, 1),
        "batch_size": batch,
        "cached_lookups_per_s": round(lookup_rate, 1),
        "cached_single_lookups_per_s": round(single_lookup_rate, 1),
        "lookup_batch": lookup_batch,
        "cache_fill_s": round(fill_s, 4),
        "cache_mb": round(cache.nbytes / 2**20, 2),
    }
