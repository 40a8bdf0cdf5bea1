"""A scene's first use (render + encode every pose) on one thread and on two. (2026-12-18)

For each scene (default: the two committed scenes with the most poses, both apartments, and the
largest single room), computes its features from nothing (``scene_features(use_disk=False)``,
no process copy) with ``threads=1`` and ``threads=2`` alternately, ``--repeats`` times each, and
prints the wall seconds (min / median) and the render and encoder seconds of the median run.

    OMP_NUM_THREADS=1 python scripts/tuning/first_use_threads.py [--scene ID ...] [--repeats 3]

Needs an idle machine: the two-thread figure assumes the second core is free.
"""

import argparse
import time

import numpy as np

from ultra_lite.perception.features import clear_memory_cache, scene_features
from ultra_lite.provenance import setup_torch
from ultra_lite.world import PoseGraph, load_scene, scene_ids


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", action="append", default=None, help="scene id (repeatable)")
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    setup_torch(1)
    sizes = {s: PoseGraph(load_scene(s)).num_poses for s in scene_ids()}
    if a.scene is None:
        apartments = sorted((s for s in sizes if s.startswith("apartment")), key=sizes.get, reverse=True)[:2]
        rooms = max((s for s in sizes if not s.startswith("apartment")), key=sizes.get)
        a.scene = apartments + [rooms]
    for sid in a.scene:
        scene = load_scene(sid)
        runs: dict[int, list] = {1: [], 2: []}
        for _ in range(a.repeats):
            for threads in (1, 2):
                clear_memory_cache()
                info: dict = {}
                t = time.perf_counter()
                scene_features(scene, use_disk=False, threads=threads, info=info)
                runs[threads].append((time.perf_counter() - t, info["render_s"], info["encode_s"]))
        parts = []
        for threads, rs in runs.items():
            wall = sorted(r[0] for r in rs)
            med = sorted(rs)[len(rs) // 2]
            parts.append(f"{threads} thread{'s' if threads > 1 else ''} {wall[0]:.2f} / {np.median(wall):.2f} s "
                         f"(render {med[1]:.2f}, encode {med[2]:.2f})")
        print(f"{sid} ({sizes[sid]} poses): " + "; ".join(parts), flush=True)
    clear_memory_cache()


if __name__ == "__main__":
    main()
