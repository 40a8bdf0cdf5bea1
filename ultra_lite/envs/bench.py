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
    "raw_batch_renders_per_s": (">=", 7000.0),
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

    # First reset of a scene: pose graph, success table, distances, camera — nothing cached in the
    # process yet (the success table's disk cache, envs/success.py, may still be warm).
    from ultra_lite.envs import success as success_module
    from ultra_lite.world import graph as graph_module

    graph_module._GRAPHS.pop(scene_id, None)
    get_runtime.cache_clear()
    success_module.success_table.cache_clear()
    success_module.distance_to_success.cache_clear()
    t0 = time.perf_counter()
    BatchedObjectGoalEnv([scene_id], num_envs=1, seed=0).reset()
    out["reset_first_ms"] = 1e3 * (time.perf_counter() - t0)
    rt = get_runtime(scene_id, 64, 64)
    out["num_poses"] = int(len(rt.graph.poses))

    raw = bench_render(scene, n=300 if quick else 2000)
    out["raw_single_renders_per_s"] = raw["single_renders_per_s"]
    out["raw_batch_renders_per_s"] = raw["batch_renders_per_s"]

    world = World(scene)
    xs = rt.graph.poses[:200, 0] * 0.25
    ys = rt.graph.poses[:200, 1] * 0.25
    t0 = time.perf_counter()
    for x, y in zip(xs, ys):
        world.can_move(float(x), float(y), float(x) + 0.25, float(y))
    out["move_collision_us"] = 1e6 * (time.perf_counter() - t0) / len(xs)

    from ultra_lite.envs.nav_env import ObjectGoalEnv

    single = ObjectGoalEnv(scenes=[scene_id])
    single.reset(seed=0)
    single.table.images(np.arange(single.table.num_poses))  # warm the cache: steps are look-ups
    moves = np.random.default_rng(0).integers(0, 5, size=4096).tolist()  # no Done: one long episode
    i = [0]

    def one_step():
        single.step(moves[i[0] & 4095])
        i[0] += 1

    dt, n = _timeit(one_step, min_time)
    out["env_steps_per_s_1"] = n / dt

    for b in (16, 64):
        env = BatchedObjectGoalEnv([scene_id], num_envs=b, seed=0)
        env.reset()
        env.table.images(np.arange(env.table.num_poses))
        acts = np.random.default_rng(0).integers(0, 5, size=(256, b))  # no Done: episodes run to the cap
        i = [0]

        def batch_step(env=env, acts=acts, i=i):
            env.step(acts[i[0] % 256])
            i[0] += 1

        dt, n = _timeit(batch_step, min_time)
        out[f"env_steps_per_s_{b}"] = n * b / dt

    def reset_again():  # a later reset of the same scene: everything is cached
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
