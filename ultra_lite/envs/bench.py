"""``ultra-lite bench env``: the simulator's speed on this machine.

Reported as throughputs and ratios (tests check behaviour, not time): raw renders/s at 64x64
(one pose at a time; a batch), cached env steps/s (one env; batched 16 and 64), the MoveAhead
collision query in microseconds, first and repeated reset of a scene, one scene's full image
cache in MB, and:

* **first use of a scene, fully cold** (``first_use_s``, split into ``first_use_render_s`` and
  ``first_use_encode_s``): the scene's features computed from nothing (no process copy, no disk
  copy), rendered and encoded on ``first_use_threads`` threads (2 on a two-core machine:
  ``perception.features.feature_threads``);
* **a user's gym.make** (``gym_steps_per_s``): ``UltraLite/ObjectGoal-v1`` (default: features,
  the train split, random scenes) stepped with uniform random actions, resets included, in a
  *fresh process*: no in-process cache, and the on-disk feature cache *as it is* (how many of the
  scenes it had to compute is reported as ``gym_scenes_computed``; if that is not 0 the run was
  fully cold for those scenes). The clock runs from ``gym.make`` to the last step (imports
  excluded, for both envs);
* **image-goal resets** (``image_goal_resets_per_s``): 32 image-goal envs on random tasks, every
  episode ended by a Done at its first step, so each frame is a reset (a random start and target
  and the fewest actions between them): the regime of an image-goal pre-training whose policy
  stops at once (the A3C-with-generator rows of Table 2); ``image_goal_resets_no_L_per_s``: the
  same without the search for each episode's L, which that pre-training does not read
  (``BatchedImageGoalEnv.path_lengths = False``, what it runs);
* **MiniGrid's RGB env** under the same protocol, same machine, same run
  (``minigrid_steps_per_s``: ``RGBImgPartialObsWrapper`` over ``MiniGrid-FourRooms-v0``), and the
  ratio ``gym_vs_minigrid``. MiniGrid is a bench-only dependency: without it the bench says so and
  skips the ratio.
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
    "first_use_s": ("<=", 2.0),
    "gym_vs_minigrid": (">=", 3.0),
}

MINIGRID_ENV = "MiniGrid-FourRooms-v0"

_GYM_SCRIPT = """
import json, sys, time
import numpy as np
import gymnasium as gym
import ultra_lite  # registers the envs
from ultra_lite.provenance import setup_torch
setup_torch(1)
steps, seed, scenes = int(sys.argv[1]), int(sys.argv[2]), json.loads(sys.argv[3])
t0 = time.perf_counter()
env = gym.make("UltraLite/ObjectGoal-v1", **({} if scenes is None else {"scenes": scenes}))
t1 = time.perf_counter()
rng = np.random.default_rng(seed)
env.reset(seed=seed)
for a in rng.integers(0, 6, size=steps).tolist():
    obs, r, term, trunc, info = env.step(a)
    if term or trunc:
        env.reset()
t2 = time.perf_counter()
first = env.unwrapped.table.first_use
print(json.dumps({"steps_per_s": steps / (t2 - t0), "make_s": t1 - t0, "step_s": t2 - t1,
                  "scenes": len(env.unwrapped.table.scene_ids), "visited": len(first),
                  "computed": sum(v.get("source") == "computed" for v in first.values()),
                  "disk": sum(v.get("source") == "disk" for v in first.values())}))
"""

_MINIGRID_SCRIPT = """
import json, sys, time
import numpy as np
import gymnasium as gym
try:
    import minigrid  # registers the MiniGrid envs
    from minigrid.wrappers import RGBImgPartialObsWrapper
except ImportError as e:
    print(json.dumps({"missing": str(e)}))
    raise SystemExit(0)
steps, seed, env_id = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
t0 = time.perf_counter()
env = RGBImgPartialObsWrapper(gym.make(env_id))
rng = np.random.default_rng(seed)
env.reset(seed=seed)
n = env.action_space.n
for a in rng.integers(0, n, size=steps).tolist():
    obs, r, term, trunc, info = env.step(a)
    if term or trunc:
        env.reset()
t1 = time.perf_counter()
print(json.dumps({"steps_per_s": steps / (t1 - t0), "version": minigrid.__version__,
                  "image": list(obs["image"].shape)}))
"""


def _fresh_process(script: str, *args) -> dict:
    """Run ``script`` in a new Python process (nothing cached in it) and parse its JSON line."""
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = str(Path(__file__).resolve().parents[2])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([root, *filter(None, [os.environ.get("PYTHONPATH")])])}
    res = subprocess.run([sys.executable, "-c", script, *map(str, args)], capture_output=True, text=True, env=env,
                         check=False)
    if res.returncode != 0:
        raise RuntimeError(f"bench subprocess failed ({res.returncode}): {res.stderr.strip()[-2000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def bench_first_use(scene_id: str) -> dict:
    """A scene's features from nothing (no process or disk copy): seconds, render and encoder."""
    from ultra_lite.envs.scene_cache import get_runtime
    from ultra_lite.perception.features import clear_memory_cache, scene_features

    rt = get_runtime(scene_id, 64, 64)
    clear_memory_cache()
    info: dict = {}
    t0, c0 = time.perf_counter(), time.process_time()
    scene_features(rt.scene, rt.graph.poses, camera=rt.camera, info=info, use_disk=False)
    return {"first_use_s": time.perf_counter() - t0, "first_use_cpu_s": time.process_time() - c0,
            "first_use_render_s": info["render_s"], "first_use_encode_s": info["encode_s"],
            "first_use_threads": info["threads"]}


def bench_gym_vs_minigrid(steps: int, seed: int = 0, scenes=None) -> tuple[dict, str | None]:
    """Steps/s of ``gym.make("UltraLite/ObjectGoal-v1")`` and of MiniGrid's RGB env, each in a
    fresh process (see the module docstring). Returns the figures and a note (MiniGrid missing)."""
    import json

    ours = _fresh_process(_GYM_SCRIPT, steps, seed, json.dumps(scenes))
    out = {"gym_steps_per_s": ours["steps_per_s"], "gym_make_s": ours["make_s"],
           "gym_scenes_visited": ours["visited"], "gym_scenes_computed": ours["computed"],
           "gym_scenes_from_disk": ours["disk"]}
    mg = _fresh_process(_MINIGRID_SCRIPT, steps, seed, MINIGRID_ENV)
    if "missing" in mg:
        return out, f"minigrid is not installed ({mg['missing']}): the MiniGrid comparison is skipped"
    out["minigrid_steps_per_s"] = mg["steps_per_s"]
    out["gym_vs_minigrid"] = ours["steps_per_s"] / mg["steps_per_s"]
    return out, None


def _timeit(fn, min_time: float = 0.5) -> tuple[float, int]:
    n, t0 = 0, time.perf_counter()
    while True:
        fn()
        n += 1
        dt = time.perf_counter() - t0
        if dt >= min_time:
            return dt, n


def bench_env(scene_id: str | None = None, quick: bool = False, gym_scenes=None) -> dict:
    """Measure the simulator. ``scene_id`` defaults to the training scene with most poses;
    ``gym_scenes`` are the scenes of the gym.make comparison (default: the train split; a quick
    run uses ``[scene_id]``)."""
    from ultra_lite.envs.batched import BatchedObjectGoalEnv
    from ultra_lite.envs.scene_cache import get_runtime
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
    from ultra_lite.perception.features import clear_memory_cache
    from ultra_lite.world import graph as graph_module

    graph_module._GRAPHS.pop(scene_id, None)
    get_runtime.cache_clear()
    success_module.success_table.cache_clear()
    success_module.distance_to_success.cache_clear()
    clear_memory_cache()  # as a fresh process: the scene's features come from disk, or are computed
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
    single.table.prepare(0)  # the scene's features in memory: steps are look-ups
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
        env.table.prepare(0)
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

    # Image-goal episodes on random tasks that end at their first step (a Done from every env):
    # what an image-goal pre-training whose policy stops at once costs, a reset (a random start
    # and target, and the shortest path between them) per frame.
    from ultra_lite.envs.batched import BatchedImageGoalEnv
    from ultra_lite.world.lattice import Action

    goal_env = BatchedImageGoalEnv([scene_id], num_envs=32, seed=0)
    goal_env.set_task(None)
    goal_env.reset()
    goal_env.table.prepare(0)
    stop = np.full(32, int(Action.Done))
    dt, n = _timeit(lambda: goal_env.step(stop), min_time)
    out["image_goal_resets_per_s"] = n * 32 / dt
    goal_env.path_lengths = False  # what the generator baselines' pre-training runs (it reads no L)
    dt, n = _timeit(lambda: goal_env.step(stop), min_time)
    out["image_goal_resets_no_L_per_s"] = n * 32 / dt
    out["cache_full_mb"] = rt.graph.poses.shape[0] * 64 * 64 * 3 / 2**20
    out["feature_cache_scene_mb"] = rt.graph.poses.shape[0] * single.table.feature_dim * 2 / 2**20

    out.update(bench_first_use(scene_id))
    steps = 2000 if quick else 30000
    scenes = ([scene_id] if quick else None) if gym_scenes is None else list(gym_scenes)
    figures, note = bench_gym_vs_minigrid(steps, 0, scenes)
    out.update(figures)
    out["gym_steps"] = steps
    if note:
        out["notes"] = [note]
    return out


def format_report(res: dict) -> str:
    lines = [f"ultra-lite bench env — scene {res['scene']} ({res['num_poses']} lattice poses), one process"]
    for k, v in res.items():
        if k in ("scene", "num_poses", "notes"):
            continue
        target = TARGETS.get(k)
        mark = ""
        if target is not None:
            op, t = target
            ok = v >= t if op == ">=" else v <= t
            mark = f"   target {op} {t:g}: {'ok' if ok else 'MISSED'}"
        lines.append(f"  {k:28s} {v:14,.1f}{mark}")
    lines.append("  cold = a fresh process (nothing cached in it) with the on-disk feature cache as it is "
                 f"({res.get('gym_scenes_computed', '?')} of {res.get('gym_scenes_visited', '?')} scenes visited had "
                 "to be computed); first_use_* = one scene's features from nothing")
    lines += [f"  note: {n}" for n in res.get("notes", [])]
    return "\n".join(lines)
