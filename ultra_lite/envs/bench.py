"""``ultra-lite bench env``: the simulator's speed on this machine.

Reported as throughputs and ratios (tests check behaviour, not time): raw renders/s at 64x64
(one pose at a time; a batch), cached env steps/s (one env; batched 16 and 64), the MoveAhead
collision query in microseconds, first and repeated reset of a scene, and one scene's full
image cache in MB.
"""

from __future__ import annotations

import time

import numpy as np

from ultra_lite.world.scene import load_scene

TARGETS = {
    "raw_renders_per_s_batch": (">=", 7000.0),
    "env_steps_per_s_1": (">=", 50000.0),
    "env_steps_per_s_64": (">=", 500000.0),
    "reset_repeat_ms": ("<=", 50.0),
    "cache_full_mb": ("<=", 256.0),
}


def _timeit(fn, min_time: float = 0.5) -> tuple[float, int]:
    n, t0 = 0, time.perf_counter()
    while True:
        fn()
        n += 1
        dt = time.perf_counter() - t0
        if dt >= min_time:
            return dt, n


def bench_env(scene_id: str | None = None, quick: bool = False) -> dict:
    """Measure the simulator. ``scene_id`` defaults to the meta-training scene with most poses."""
    from ultra_lite.envs.batched import BatchedObjectGoalEnv
    from ultra_lite.envs.runtime import get_runtime
    from ultra_lite.render.bench import bench_render
    from ultra_lite.world.graph import pose_graph
    from ultra_lite.world.physics import World
    from ultra_lite.world.splits import split_scenes

    min_time = 0.2 if quick else 1.0
    out: dict = {}
    if scene_id is None:
        scene_id = max(split_scenes("train"), key=lambda s: len(pose_graph(load_scene(s)).poses))
    out["scene"] = scene_id
    scene = load_scene(scene_id)

    t0 = time.perf_counter()
    rt = get_runtime.__wrapped__(scene_id, 64, 64)  # a fresh runtime: first reset builds the graph cache
    out["reset_first_ms"] = 1e3 * (time.perf_counter() - t0)
    out["num_poses"] = int(len(rt.graph.poses))

    out.update({f"raw_{k}": v for k, v in bench_render(scene, n=300 if quick else 2000).items()})

    world = World(scene)
    xs = rt.graph.poses[:200, 0] * 0.25
    ys = rt.graph.poses[:200, 1] * 0.25
    t0 = time.perf_counter()
    for x, y in zip(xs, ys):
        world.can_move(float(x), float(y), float(x) + 0.25, float(y))
    out["move_collision_us"] = 1e6 * (time.perf_counter() - t0) / len(xs)

    for b in (1, 16, 64):
        env = BatchedObjectGoalEnv([scene_id], num_envs=b, seed=0)
        env.reset()
        env.table.images(np.arange(env.table.num_poses))  # warm the cache: steps are look-ups
        rng = np.random.default_rng(0)
        acts = rng.integers(0, 5, size=(256, b))  # no Done: episodes run to the cap
        i = [0]

        def one(env=env, acts=acts, i=i):
            env.step(acts[i[0] % 256])
            i[0] += 1

        dt, n = _timeit(one, min_time)
        out[f"env_steps_per_s_{b}"] = n * b / dt

    def reset_again():
        env.reset()

    dt, n = _timeit(reset_again, min_time)
    out["reset_repeat_ms"] = 1e3 * dt / n
    out["cache_full_mb"] = rt.graph.poses.shape[0] * 64 * 64 * 3 / 2**20
    return out


def format_report(res: dict) -> str:
    lines = [f"ultra-lite bench env — scene {res['scene']} ({res['num_poses']} lattice poses), one process"]
    for k, v in res.items():
        if k in ("scene", "num_poses"):
            continue
        target = TARGETS.get(k)
        mark = ""
        if target is not None:
            op, t = target
            ok = v >= t if op == ">=" else v <= t
            mark = f"   target {op} {t:g}: {'ok' if ok else 'MISSED'}"
        lines.append(f"  {k:28s} {v:14,.1f}{mark}")
    return "\n".join(lines)
