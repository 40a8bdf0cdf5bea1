"""Render benchmarks: raw renders/s (one pose at a time, and batched) and cached look-ups/s.

``bench_render(scene)`` returns a plain dict; ``ultra-lite bench env`` prints it next to the env
step numbers. Measure on one core (``OMP_NUM_THREADS=1``; numpy's element-wise kernels are
single-threaded anyway). Rates are best-of-several runs, timed by default with the process's CPU
clock (``time.process_time``), so that other work on a shared machine does not distort them;
``clock="wall"`` uses ``time.perf_counter`` instead.
"""

from __future__ import annotations

import time

import numpy as np

from ..world.lattice import GRID, HORIZONS_DEG, NUM_HEADINGS, LatticePose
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
    from ..world.scene import point_in_polygon

    x0, y0, x1, y1 = scene.bounds()
    i = np.arange(int(np.floor(x0 / GRID)), int(np.ceil(x1 / GRID)) + 1)
    j = np.arange(int(np.floor(y0 / GRID)), int(np.ceil(y1 / GRID)) + 1)
    ii, jj = np.meshgrid(i, j, indexing="ij")
    X, Y = ii * GRID, jj * GRID
    ok = np.zeros(X.shape, dtype=bool)
    for room in scene.rooms:
        ok |= point_in_polygon(X, Y, room.outline)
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


def _rate(fn, count: int, min_time: float, clock=time.process_time) -> float:
    """Items per second of ``fn()`` (which handles ``count`` items), best of repeated runs."""
    fn()  # warm-up
    best = float("inf")
    spent, reps = 0.0, 0
    # process_time ticks coarsely on some systems: never divide by a zero interval
    while spent < min_time or reps < 3:
        t0 = clock()
        fn()
        dt = clock() - t0
        best = min(best, max(dt, 1e-9))
        spent += dt
        reps += 1
    return count / best


def bench_render(
    scene: Scene,
    n: int = 2000,
    batch: int = 256,
    width: int = 64,
    height: int = 64,
    lookup_batch: int = 64,
    seed: int = 0,
    min_time: float = 0.3,
    poses=None,
    clock: str = "process",
) -> dict:
    """Measure the camera on ``scene`` (one core; see the module docstring for the clock).

    ``poses``: the lattice poses to use, ``(P, 4)`` int (default :func:`free_lattice_poses`, in
    ``(i, j, h, v)`` order like the world's pose graph). Returns a dict with keys ``scene``,
    ``width``, ``height``, ``boxes``, ``walls``, ``poses`` (how many), ``clock``,
    ``single_renders_per_s`` (``Camera.render``, one pose per call, over ``min(n, 500)`` random
    poses), ``batch_renders_per_s`` (``render_batch`` of ``batch`` random poses),
    ``batch_size``, ``fill_renders_per_s`` and ``cache_fill_s`` (``PoseImageCache.fill_all``: all
    poses in order, where poses differing only in horizon share their ray casting),
    ``cached_lookups_per_s`` (images/s for batches of ``lookup_batch`` cached poses, ``get`` into
    a preallocated array), ``cached_single_lookups_per_s`` (one pose per ``get``), ``lookup_batch``
    and ``cache_mb``.
    """
    if clock not in ("process", "wall"):
        raise ValueError(f"bench_render: clock={clock!r} must be 'process' or 'wall'")
    tick = time.process_time if clock == "process" else time.perf_counter
    cam = Camera(scene, width=width, height=height)
    poses = free_lattice_poses(scene) if poses is None else cam._check_poses(poses)
    if len(poses) == 0:
        raise ValueError(f"bench_render: scene {scene.id!r} has no free lattice pose")
    rng = np.random.default_rng(seed)
    sample = poses[rng.integers(0, len(poses), size=max(n, batch))]
    ns = min(n, 500)
    lp = [LatticePose(*(int(c) for c in p)) for p in sample[:ns]]

    def single():
        for p in lp:
            cam.render(p)

    single_rate = _rate(single, ns, min_time, tick)
    nb = max(batch, (n // batch) * batch)
    big = sample[:nb] if len(sample) >= nb else sample[rng.integers(0, len(sample), size=nb)]
    out = np.empty((batch,) + cam.shape, dtype=np.uint8)

    def batched():
        for s in range(0, nb, batch):
            cam.render_batch(big[s : s + batch], out=out)

    batch_rate = _rate(batched, nb, min_time, tick)

    cache = PoseImageCache(cam, poses)
    t0 = tick()
    cache.fill_all()
    fill_s = max(tick() - t0, 1e-9)
    idx = rng.integers(0, len(poses), size=(256, lookup_batch))
    lout = np.empty((lookup_batch,) + cam.shape, dtype=np.uint8)

    def lookups():
        for row in idx:
            cache.get(row, out=lout)

    lookup_rate = _rate(lookups, idx.size, min_time, tick)
    one = idx[:, :1]

    def single_lookups():
        for row in one:
            cache.get(row)

    single_lookup_rate = _rate(single_lookups, len(one), min_time, tick)
    return {
        "scene": scene.id,
        "width": width,
        "height": height,
        "boxes": len(cam.boxes),
        "walls": len(scene.walls),
        "poses": int(len(poses)),
        "clock": clock,
        "single_renders_per_s": round(single_rate, 1),
        "batch_renders_per_s": round(batch_rate, 1),
        "batch_size": batch,
        "fill_renders_per_s": round(len(poses) / fill_s, 1),
        "cache_fill_s": round(fill_s, 4),
        "cached_lookups_per_s": round(lookup_rate, 1),
        "cached_single_lookups_per_s": round(single_lookup_rate, 1),
        "lookup_batch": lookup_batch,
        "cache_mb": round(cache.nbytes / 2**20, 2),
    }
