"""Hand-made scenes, episode records, generator tasks and runner outputs for the viz tests.

Built here rather than loaded from ``data/scenes`` so that the viz tests do not depend on the
committed scenes. (No tests in this module; the ``test_`` prefix keeps it in the viz test set.)
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ultra_lite.world.lattice import LatticePose, apply_action_kinematics, from_lattice, to_lattice
from ultra_lite.world.scene import Box, Room, Scene


def make_scene(sid: str = "kitchen_t0", w: float = 4.0, d: float = 3.0, category: str = "kitchen") -> Scene:
    """A rectangular room with two pieces of furniture and three objects (two of one class)."""
    outline = ((0.0, 0.0), (w, 0.0), (w, d), (0.0, d))
    walls = tuple((outline[k], outline[(k + 1) % 4]) for k in range(4))
    furniture = (
        Box("counter_0", "counter", (w - 0.4, d / 2), (0.6, 1.6), (0.0, 0.9), (150, 110, 80)),
        Box("table_0", "table", (1.2, 0.8), (0.8, 0.6), (0.0, 0.75), (120, 90, 60)),
    )
    objects = (
        Box("Toaster_0", "Toaster", (w - 0.4, d / 2 + 0.3), (0.3, 0.2), (0.9, 1.15), (200, 30, 30), "counter_0"),
        Box("Toaster_1", "Toaster", (1.1, 0.8), (0.3, 0.2), (0.75, 1.0), (200, 30, 30), "table_0"),
        Box("GarbageCan_0", "GarbageCan", (0.3, d - 0.3), (0.35, 0.35), (0.0, 0.6), (60, 60, 60), None),
    )
    return Scene(sid, category, 0, 2.5, (Room(category, outline),), walls, furniture, objects)


def rollout(start, actions) -> list[list[float]]:
    """Poses of an action sequence from ``start`` on the lattice (kinematics only, no collisions)."""
    p = to_lattice(start)
    poses = [list(from_lattice(p))]
    for a in actions:
        p = apply_action_kinematics(p, a)
        poses.append(list(from_lattice(p)))
    return poses


def make_record(scene_id="kitchen_t0", start=(1.0, 1.5, 0, 0), actions=(0, 0, 1, 0, 0, 2, 4, 5),
                options=None, target="Toaster", success=True, frames=False) -> dict:
    actions = list(actions)
    if options is None:
        options = [(t // 3) % 3 for t in range(len(actions))]
    rec = {"scene": scene_id, "target": target, "poses": rollout(start, actions), "actions": actions,
           "options": list(options), "success": success}
    if frames:
        rec["frames"] = [np.full((16, 16, 3), 20 * t % 255, dtype=np.uint8) for t in range(len(rec["poses"]))]
    return rec


def make_tasks(scene_id: str, n: int = 6, start=(1.0, 1.0, 0, 0)) -> list[dict]:
    """n tasks from one start, growing longer with the task index, plus one from elsewhere."""
    tasks = []
    for i in range(n):
        acts = [1] * (i % 4) + [0] * (1 + i // 2)
        path = rollout(start, acts)
        tasks.append({"task_index": i * 10, "scene": scene_id, "start": path[0], "target": path[-1], "path": path})
    other = rollout((3.0, 2.0, 180, 0), [0, 0])
    tasks.append({"task_index": 5, "scene": scene_id, "start": other[0], "target": other[-1], "path": other})
    return tasks


def write_run(root: Path, methods=("a3c", "ULTRA"), seeds=(0, 1, 2), ks=(4, 5, 6, 7), iters=(0, 10, 20, 30, 40)):
    """A synthetic runner output: ``root/jobs/<method>__seed<k>.json`` with curves and metrics,
    plus a K sweep of ULTRA (``"ULTRA (K=k)"`` jobs carrying ``"K"``)."""
    jobs = root / "jobs"
    jobs.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(0)
    for mi, m in enumerate(methods):
        for s in seeds:
            reward = [float(mi + 0.1 * t + 0.05 * s) for t in range(len(iters))]
            d = {"method": m, "seed": s, "metrics": {"success_all": 0.3 + 0.1 * mi, "spl_all": 0.2, "success_l5": 0.2,
                                                     "spl_l5": 0.1},
                 "curve": {"iterations": list(iters), "reward": reward}, "config": {}}
            (jobs / f"{m}__seed{s}.json").write_text(json.dumps(d))
    for k in ks:
        for s in seeds[:2]:
            d = {"method": f"ULTRA (K={k})", "seed": s, "K": k,
                 "metrics": {"success_all": 0.3 + 0.02 * k + 0.01 * s, "spl_all": 0.1 + 0.01 * k,
                             "success_l5": 0.2 + 0.02 * k, "spl_l5": 0.05 + 0.01 * k + rng.uniform(0, 0.01)},
                 "curve": {"iterations": list(iters), "reward": [0.0] * len(iters)}, "config": {"K": k}}
            (jobs / f"ultra_k{k}__seed{s}.json").write_text(json.dumps(d))
    return root


__all__ = ["LatticePose", "make_record", "make_scene", "make_tasks", "rollout", "write_run"]
