"""Regenerate the README pictures in docs/img/ (``python docs/img/make_images.py``, ~20 s).

The scenes, collisions, shortest distances, visibility and camera frames are the real ones
(``data/scenes``, ``world.graph``, ``render.camera``). The *behaviour* is a stand-in until the
learner's runs are committed, and every picture says so in its title:

* four **scripted sub-policies** (0: go straight, turn left when blocked; 1: turn right and
  step; 2: turn left and step; 3: zig-zag) and a **greedy master** that picks, every
  ``N = 3`` steps, the sub-policy whose next two calls bring the agent closest (true BFS
  distance) to a pose where the target is visible, then issues Done;
* a **random-walk generator** whose walks grow longer with the task index (Figure 2);
* **synthetic runner results** (``jobs/*.json`` with made-up curves and metrics) for the
  learning-curve and K-sweep figures (Figures 3 and 5).

Once real runs exist, ``ultra-lite figures --run RUN --out docs/img`` draws the same figures from
them.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from ultra_lite.render.camera import Camera
from ultra_lite.viz import figures as F
from ultra_lite.world.graph import pose_graph
from ultra_lite.world.lattice import Action

OUT = Path(__file__).resolve().parent
N = 3  # primitive steps per sub-policy call
MA, RL, RR, LU, LD, DONE = (int(a) for a in Action)


def subpolicy_action(k: int, g, idx: int, t: int) -> int:
    """The scripted stand-in sub-policies (see the module docstring)."""
    blocked = g.next_pose[idx, MA] == idx
    if k == 0:
        return RL if blocked else MA
    if k == 1:
        return RR if (t % 2 == 0 or blocked) else MA
    if k == 2:
        return RL if (t % 2 == 0 or blocked) else MA
    if blocked:
        return RR
    return (MA, RL, MA, RR)[t % 4]  # zig-zag


def run_subpolicy(g, k: int, idx: int, steps: int, t0: int = 0):
    poses, acts = [idx], []
    for t in range(steps):
        a = subpolicy_action(k, g, poses[-1], t0 + t)
        acts.append(a)
        poses.append(int(g.next_pose[poses[-1], a]))
    return poses, acts


def greedy_episode(g, start: int, target: str, K: int = 4, cap: int = 60) -> dict:
    dist = g.distance_to_visible(target)
    poses, acts, opts = [start], [], []
    while len(acts) < cap:
        here = poses[-1]
        if dist[here] == 0:
            acts.append(DONE)
            opts.append(-1)  # the master's Done
            poses.append(here)
            break
        best = None
        for k1 in range(K):
            p1, _ = run_subpolicy(g, k1, here, N)
            for k2 in range(K):
                p2, _ = run_subpolicy(g, k2, p1[-1], N)
                d = min(dist[p] if dist[p] >= 0 else 999 for p in p1[1:] + p2[1:])
                score = (d, dist[p1[-1]], k1)
                best = min(best, score) if best else score
        k = best[2]
        p, a = run_subpolicy(g, k, here, N)
        for q, b in zip(p[1:], a):
            poses.append(q)
            acts.append(b)
            opts.append(k)
            if dist[q] == 0:
                break
    success = bool(acts and acts[-1] == DONE)
    return {"scene": g.scene.id, "target": target, "poses": [list(g.pose_tuple(p)) for p in poses],
            "actions": acts, "options": opts, "success": success}


def pick_start(g, rng, dist, lo: int = 10, hi: int = 30) -> int:
    cand = np.nonzero((dist >= lo) & (dist <= hi) & (g.poses[:, 3] == 1))[0]
    return int(rng.choice(cand))


def curriculum(g, rng, start: int, n_tasks: int = 30) -> list[dict]:
    tasks = []
    for i in range(n_tasks):
        length = int(2 + 0.5 * i + rng.integers(0, 3))
        poses = [start]
        for _ in range(int(rng.integers(0, 8))):  # face a random direction first
            poses.append(int(g.next_pose[poses[-1], RL]))
        for _ in range(length):
            a = int(rng.choice([MA, RL, RR], p=[0.7, 0.15, 0.15]))
            poses.append(int(g.next_pose[poses[-1], a]))
        path = [list(g.pose_tuple(p)) for p in poses]
        tasks.append({"task_index": 10 * i, "scene": g.scene.id, "start": path[0], "target": path[-1], "path": path})
    return tasks


def synthetic_run(root: Path, rng) -> Path:
    jobs = root / "jobs"
    jobs.mkdir(parents=True)
    iters = np.arange(0, 5001, 100)
    final = {"Random": -0.9, "A3C": 0.6, "DIAYN": 0.3, "Curiosity": 0.9, "ULTRA": 2.6}
    speed = {"Random": 1, "A3C": 1500, "DIAYN": 2000, "Curiosity": 1400, "ULTRA": 500}
    for m, f in final.items():
        for s in range(3):
            base = -1.0 + (f + 1.0) * (1 - np.exp(-iters / speed[m])) if m != "Random" else np.full(len(iters), f)
            noise = np.convolve(rng.normal(0, 0.25, len(iters)), np.ones(5) / 5, mode="same")
            d = {"method": m, "seed": s, "metrics": {}, "config": {},
                 "curve": {"iterations": iters.tolist(), "reward": (base + noise + rng.normal(0, 0.15)).tolist()}}
            (jobs / f"{m}__seed{s}.json").write_text(json.dumps(d))
    for K in range(4, 11):
        succ = 30 + 8 * min(K, 7) - 4 + (0.5 * (K - 7) if K > 7 else 0)
        spl = 10 + 2.2 * min(K, 7) - (1.2 * (K - 7) if K > 7 else 0)
        for s in range(3):
            m = {"success_all": succ + rng.normal(0, 2), "spl_all": spl + rng.normal(0, 1),
                 "success_l5": succ - 12 + rng.normal(0, 2.5), "spl_l5": spl - 3 + rng.normal(0, 1)}
            d = {"method": f"ULTRA (K={K})", "seed": s, "K": K, "metrics": m, "config": {"K": K}}
            (jobs / f"ultra_k{K}__seed{s}.json").write_text(json.dumps(d))
    return root


def main() -> int:
    rng = np.random.default_rng(2020)
    tag = "  [scripted stand-in behaviour]"

    # --- top-down trajectories: a greedy master over scripted sub-policies, three targets
    g = pose_graph("kitchen_01")
    recs = []
    for target in ("Fridge", "Microwave", "Toaster"):
        start = pick_start(g, rng, g.distance_to_visible(target), lo=16, hi=40)
        recs.append(greedy_episode(g, start, target))
    fig = F.plot_trajectories(g.scene, recs)
    fig.axes[0].set_title(fig.axes[0].get_title() + "\n" + tag.strip(), fontsize=10)
    F.save_figure(fig, OUT / "topdown_trajectories.png", close=True)

    # --- episode strip with real camera frames
    rec = recs[0]
    cam = Camera(g.scene, 96, 96)
    rec["frames"] = [cam.render(tuple(p)) for p in rec["poses"]]
    fig = F.plot_episode_strip(g.scene, rec, n_frames=8)
    fig.suptitle("Egocentric frames along an episode (numbers match the map)" + tag, fontsize=10)
    F.save_figure(fig, OUT / "episode_strip.png", close=True)

    # --- Figure 2: curriculum from one start in three scenes
    tasks = []
    for sid in ("kitchen_02", "living_room_00", "bedroom_01"):
        gs = pose_graph(sid)
        centre = np.array(gs.scene.bounds()).reshape(2, 2).mean(axis=0) / 0.25
        k = int(np.argmin(np.hypot(*(gs.positions - centre).T)))
        tasks += curriculum(gs, rng, k * 24 + 1)
    fig = F.plot_curriculum(tasks, scenes=["kitchen_02", "living_room_00", "bedroom_01"])
    fig.suptitle("Generator curriculum: tasks proposed from one start  [random-walk stand-in generator]", fontsize=11)
    F.save_figure(fig, OUT / "curriculum.png", close=True)

    # --- Figure 4: each sub-policy alone, same start pose per scene
    sub = {}
    for sid in ("kitchen_01", "living_room_03", "bedroom_00", "bathroom_03"):
        gs = pose_graph(sid)
        centre = np.array(gs.scene.bounds()).reshape(2, 2).mean(axis=0) / 0.25
        start = int(np.argmin(np.hypot(*(gs.positions - centre).T))) * 24 + 1
        for k in range(4):
            p, a = run_subpolicy(gs, k, start, 16)
            sub[(k, sid)] = {"scene": sid, "target": None, "poses": [list(gs.pose_tuple(q)) for q in p],
                             "actions": a, "options": [k] * len(a), "success": False}
    fig = F.plot_subpolicy_grid(sub)
    fig.suptitle("Each sub-policy run alone for 16 steps from the same start" + tag, fontsize=11)
    F.save_figure(fig, OUT / "subpolicy_grid.png", close=True)
    fig = F.plot_action_distributions(sub)
    fig.suptitle(fig.texts[0].get_text() + tag if fig.texts else tag, fontsize=11)
    F.save_figure(fig, OUT / "action_distributions.png", close=True)

    # --- Figures 3 and 5 from a synthetic runner directory
    with tempfile.TemporaryDirectory() as d:
        run = synthetic_run(Path(d), rng)
        fig = F.plot_learning_curves(run, methods=["Random", "A3C", "DIAYN", "Curiosity", "ULTRA"])
        fig.axes[0].set_title("Learning curves: mean ± 95% CI across seeds  [synthetic data]", fontsize=10)
        F.save_figure(fig, OUT / "learning_curves.png", close=True)
        fig = F.plot_k_sweep(run)
        fig.suptitle("Number of sub-policies (mean ± 95% CI across seeds)  [synthetic data]", fontsize=11)
        F.save_figure(fig, OUT / "k_sweep.png", close=True)
    for p in sorted(OUT.glob("*.png")):
        print(p.relative_to(OUT.parent.parent), f"{p.stat().st_size // 1024} KiB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
