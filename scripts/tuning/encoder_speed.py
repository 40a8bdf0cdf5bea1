"""How fast is the frozen encoder on one thread? A scene's first use renders and encodes every pose.

Renders every lattice pose of a scene (default: the committed scene with the most poses), then
times :meth:`FrozenEncoder.features` on those frames (one torch thread, best of ``--repeats``),
and prints render and encoder frames/s and the scene's total first-use cost (render + encoder).

    python scripts/tuning/encoder_speed.py                       # data/perception/encoder.pt
    python scripts/tuning/encoder_speed.py --encoder PATH --batch 256
"""

import argparse
import time

from ultra_lite.perception.encoder import load_encoder
from ultra_lite.provenance import setup_torch
from ultra_lite.render.camera import Camera
from ultra_lite.world import PoseGraph, load_scene, scene_ids


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--encoder", default=None, help="encoder file (default data/perception/encoder.pt)")
    ap.add_argument("--scene", default=None, help="scene id (default: the committed scene with the most poses)")
    ap.add_argument("--batch", type=int, default=128)
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    setup_torch(1)
    if a.scene is None:
        graphs = {s: PoseGraph(load_scene(s)) for s in scene_ids()}
        a.scene = max(graphs, key=lambda s: graphs[s].num_poses)
        graph = graphs[a.scene]
    else:
        graph = PoseGraph(load_scene(a.scene))
    enc = load_encoder(a.encoder)
    cam = Camera(graph.scene, *enc.image_size[::-1])
    t = time.perf_counter()
    rgb = cam.render_batch(graph.poses)
    t_render = time.perf_counter() - t
    best = float("inf")
    for _ in range(a.repeats):
        t = time.perf_counter()
        enc.features(rgb, batch=a.batch)
        best = min(best, time.perf_counter() - t)
    n = len(rgb)
    print(f"{a.scene}: {n} poses; render {n / t_render:,.0f} frames/s ({t_render:.2f} s); encoder "
          f"{n / best:,.0f} frames/s ({best:.2f} s, batch {a.batch}, best of {a.repeats}); first use "
          f"{t_render + best:.2f} s; encoder {enc.path} ({enc.fingerprint[:12]})")


if __name__ == "__main__":
    main()
