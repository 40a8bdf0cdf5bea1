"""The simulator's demonstration: one object-goal episode walked along its shortest path."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ultra_lite.envs.metrics import summarize
from ultra_lite.world.lattice import Action


def shortest_path_actions(env) -> list[int]:
    """The actions that follow a shortest path from the env's current pose to success, then Done."""
    core, spec = env.core, env.goals
    g = int(core.pose[0])
    s = env.table.scene_of[g]
    target = core.starts[0].target_label
    dist = spec.dist[s][target]
    rt = env.table.runtimes[s]
    local = int(env.table.local_of[g])
    actions = []
    while dist[local] > 0:
        nxt = rt.graph.next_pose[local]
        a = int(np.flatnonzero(dist[nxt] == dist[local] - 1)[0])
        actions.append(a)
        local = int(nxt[a])
    return actions + [int(Action.Done)]


def run_demo(scene_id: str = "kitchen_00", seed: int = 0, out_dir: str | Path = "runs/demo") -> dict:
    """Reset the object-goal env in ``scene_id``, walk the shortest path, save the map and frames."""
    import gymnasium as gym
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    env = gym.make("UltraLite/ObjectGoal-v1", scenes=[scene_id], render_mode="rgb_array", observation="rgb").unwrapped
    obs, info = env.reset(seed=seed)
    frames = [obs["rgb"]]
    ret, steps = 0.0, 0
    for a in shortest_path_actions(env):
        obs, r, term, trunc, info = env.step(a)
        frames.append(obs["rgb"])
        ret += r
        steps += 1
    record = {"success": info["success"], "L": info["shortest_path_length"], "steps": steps}
    summary = summarize([record])
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(10, 5), gridspec_kw={"width_ratios": [1, 1.6]})
    axes[0].imshow(env.render())
    axes[0].set_title(f"{scene_id}: shortest path to a {info['target']}")
    strip = np.concatenate(frames[:: max(1, len(frames) // 6)][:6], axis=1)
    axes[1].imshow(strip)
    axes[1].set_title("egocentric frames along the path")
    for ax in axes:
        ax.axis("off")
    fig.tight_layout()
    png = out / "demo.png"
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return {
        "scene": scene_id, "target": info["target"], "L": record["L"], "steps": steps,
        "success": bool(info["success"]), "return": round(ret, 3), "spl_percent": summary["spl_all"],
        "png": str(png),
    }
