"""Regenerate the README pictures in docs/img/ from a real run (``ultra-lite reproduce`` output).

    python docs/img/make_images.py --run data/results/full

Every picture is drawn from that directory's result files and checkpoints — nothing synthetic:

* ``learning_curves.png`` (Figure 3): meta-testing reward on 10 fixed evaluation tasks, per method;
* ``k_sweep.png`` (Figure 5): only when the run holds the K-sweep jobs;
* ``curriculum.png`` (Figure 2): the tasks ULTRA's generator proposed, start to s*, by task index;
* ``subpolicy_grid.png`` / ``action_distributions.png`` (Figure 4): ULTRA's meta-trained
  sub-policies, each run alone from the same start in four scenes;
* ``topdown_trajectories.png`` / ``episode_strip.png``: ULTRA's transferred policy on validation
  episodes, each step coloured by the sub-policy in control.

``viewer_screenshot.py`` makes ``viewer.png``; ``ultra-lite demo`` makes ``env_demo.png``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ultra_lite.algos.transfer import evaluate, load_policy
from ultra_lite.render.camera import Camera
from ultra_lite.viz import figures as F
from ultra_lite.viz.rollouts import subpolicy_records
from ultra_lite.world.scene import load_scene

OUT = Path(__file__).resolve().parent
FIG4_SCENES = ("kitchen_01", "living_room_03", "bedroom_00", "bathroom_03")


def ultra_policy(job_dir: Path):
    """ULTRA's transferred policy (its best validation checkpoint, ``transfer_best``) from a job directory."""
    best = job_dir / "checkpoints" / "transfer_best.pt"
    if not best.is_file():
        raise FileNotFoundError(f"{best}: no transfer checkpoint")
    return load_policy(best)[0]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", type=Path, required=True, help="an `ultra-lite reproduce` output directory")
    args = ap.parse_args(argv)
    run = args.run
    jobs = F.load_jobs(run)
    if not jobs:
        print(f"{run}: no job results", file=sys.stderr)
        return 1
    profile = jobs[0].get("profile", "quick")
    tag = f"  [{profile} profile, {run.name}]"

    fig = F.plot_learning_curves(run)
    fig.axes[0].set_title(fig.axes[0].get_title() + tag, fontsize=10)
    F.save_figure(fig, OUT / "learning_curves.png", close=True)
    if any(j.get("K") not in (None, 7) for j in jobs):
        fig = F.plot_k_sweep(run)
        fig.suptitle("Number of sub-policies K (mean ± 95% CI across seeds)" + tag, fontsize=11)
        F.save_figure(fig, OUT / "k_sweep.png", close=True)
    else:
        (OUT / "k_sweep.png").unlink(missing_ok=True)

    job_dir = run / "runs" / "ultra__seed0"
    tasks = F.load_tasks(job_dir / "pretrain" / "meta_train.jsonl")
    fig = F.plot_curriculum(tasks, same_start=False)
    fig.suptitle("Tasks proposed by ULTRA's generator (start to s*), darker = later" + tag, fontsize=11)
    F.save_figure(fig, OUT / "curriculum.png", close=True)

    policy = ultra_policy(job_dir)
    sub = subpolicy_records(policy, FIG4_SCENES, steps=16)
    fig = F.plot_subpolicy_grid(sub)
    fig.suptitle("ULTRA's sub-policies, each run alone for 16 steps from the same start" + tag, fontsize=11)
    F.save_figure(fig, OUT / "subpolicy_grid.png", close=True)
    fig = F.plot_action_distributions(sub)
    F.save_figure(fig, OUT / "action_distributions.png", close=True)

    res = evaluate(policy, "val", limit=40, seed=0)
    by_scene: dict[str, list] = {}
    for r in res["records"]:
        by_scene.setdefault(r["scene"], []).append(r)
    scene_id, recs = max(by_scene.items(), key=lambda kv: (sum(r["success"] for r in kv[1]), len(kv[1])))
    scene = load_scene(scene_id)
    fig = F.plot_trajectories(scene, recs[:3])
    fig.axes[0].set_title(fig.axes[0].get_title() + "\nULTRA's transferred policy on validation episodes" + tag,
                          fontsize=9)
    F.save_figure(fig, OUT / "topdown_trajectories.png", close=True)
    rec = max(recs, key=lambda r: len(r["poses"]))
    cam = Camera(scene, 96, 96)
    rec["frames"] = [cam.render(tuple(p)) for p in rec["poses"]]
    fig = F.plot_episode_strip(scene, rec, n_frames=8)
    fig.suptitle("Egocentric frames along one episode (numbers match the map)" + tag, fontsize=10)
    F.save_figure(fig, OUT / "episode_strip.png", close=True)
    for p in sorted(OUT.glob("*.png")):
        print(p.relative_to(OUT.parent.parent), f"{p.stat().st_size // 1024} KiB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
