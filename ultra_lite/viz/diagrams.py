"""The course's conceptual diagrams, drawn by code: the pipeline (which parameters each stage
trains or freezes, like the paper's Figure 1), one iteration of Algorithm 1 as a timeline, Reptile
in parameter space, and what each of Table 2's removals costs in our results.

Each function returns a :class:`~ultra_lite.viz.common.NotebookFigure` (shown once as a cell's
value; :func:`ultra_lite.viz.common.save_figure` writes it). Artists that carry meaning have a
``gid`` so that tests can find them. Algorithm 1's line numbers are algpseudocode's numbering of
the paper's listing (the Reptile step is line 19, the R_G update line 20, Π's bookkeeping lines
21-24).
"""

from __future__ import annotations

import numpy as np
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch, Patch

from ultra_lite.viz.common import NotebookFigure

TRAINED, FROZEN, FRESH, DATA = "#d62728", "#7f7f7f", "#ff7f0e", "#1f77b4"
"""Colours of the pipeline figure: trained, frozen, re-initialised then trained, inputs."""


def _figure(w: float, h: float) -> NotebookFigure:
    return NotebookFigure(figsize=(w, h), dpi=100, layout="constrained")


def _box(ax, x, y, w, h, text, color, gid, fill=0.18, fontsize=8.5, hatch=None):
    ax.add_patch(FancyBboxPatch((x, y), w, h, boxstyle="round,pad=0.02,rounding_size=0.04", lw=1.8,
                                edgecolor=color, facecolor=(*_rgb(color), fill), hatch=hatch, gid=gid))
    ax.text(x + w / 2, y + h / 2, text, ha="center", va="center", fontsize=fontsize)


def _rgb(color: str) -> tuple[float, float, float]:
    from matplotlib.colors import to_rgb

    return to_rgb(color)


def _arrow(ax, a, b, color="black", gid="arrow", style="-|>", ls="-"):
    ax.add_patch(FancyArrowPatch(a, b, arrowstyle=style, mutation_scale=12, lw=1.3, color=color, ls=ls, gid=gid))


# --------------------------------------------------------------------------- the pipeline


def _stage(ax, title, goal_text, master_text, theta_text, theta_color, generator: bool):
    ax.set_xlim(0, 10)
    ax.set_ylim(0, 6.4)
    ax.axis("off")
    ax.set_title(title, fontsize=10.5, fontweight="bold")
    _box(ax, 0.2, 4.9, 2.2, 0.9, "egocentric\nobservation o_t", DATA, "input")
    _box(ax, 0.2, 0.5, 2.2, 0.9, goal_text, DATA, "input")
    _box(ax, 3.0, 4.7, 2.6, 1.3, "perception encoder\n(pretrained, frozen:\nfeatures of o_t)", FROZEN,
         "frozen", fill=0.35)
    _box(ax, 3.0, 2.4, 2.6, 1.5, theta_text, theta_color, "theta")
    _box(ax, 6.3, 0.3, 3.5, 2.3, master_text, FRESH, "phi")
    _box(ax, 6.6, 4.7, 3.1, 1.3, "action a_t\n(5 moves, or Done\nfrom φ's Done head)", DATA, "output")
    _arrow(ax, (2.4, 5.35), (3.0, 5.35))
    _arrow(ax, (4.3, 4.7), (4.3, 3.9))
    _arrow(ax, (5.6, 5.1), (7.0, 2.6))  # features to the master
    _arrow(ax, (2.4, 0.95), (6.3, 0.95))
    _arrow(ax, (6.3, 2.0), (5.6, 2.9), color=FRESH)  # the master picks an option
    ax.text(5.4, 1.9, "option k\n(every N steps)", fontsize=7.5, color=FRESH, ha="right")
    _arrow(ax, (5.6, 3.6), (6.9, 4.7))  # the sub-policy's move
    _arrow(ax, (9.2, 2.6), (9.2, 4.7), color=FRESH)  # the master's Done
    ax.text(9.3, 3.6, "Done?", fontsize=7.5, color=FRESH)
    if generator:
        _box(ax, 0.2, 2.5, 2.2, 1.4, "task generator\nπ_μ^G (trained,\nEq. 3 + REINFORCE)", TRAINED,
             "generator")
        _arrow(ax, (1.3, 2.5), (1.3, 1.4), color=TRAINED)
        ax.text(1.45, 1.95, "(s_0, s*, o*)", fontsize=7.5, color=TRAINED)


def pipeline_figure() -> NotebookFigure:
    """ULTRA's two stages side by side: which parameters each trains, freezes or re-initialises."""
    fig = _figure(13.5, 4.6)
    left, right = fig.subplots(1, 2)
    _stage(left, "meta-training (image goals, no labels; Algorithm 1)", "goal image o*\n(the generator's view)",
           "master φ: LSTM, option,\nDone and value heads\nRE-INITIALISED every task,\ntrained W + J updates",
           r"θ: K sub-policy heads" "\n" r"(goal-blind), a copy $\tilde\theta$ trained," "\n" r"θ moved by Reptile:" "\n" r"$\theta \leftarrow \theta + \beta(\tilde\theta - \theta)$",
           TRAINED, generator=True)
    _stage(right, "meta-testing (object goals; Section 3.6)", "goal: the target's\nword vector",
           "a NEW master φ\n(goal = word vector)\ntrained by A2C on the\n20 training scenes",
           "θ: the meta-trained\nsub-policies, FROZEN\n(no gradient)", FROZEN, generator=False)
    handles = [Patch(facecolor=(*_rgb(c), 0.25), edgecolor=c, label=t) for c, t in
               ((TRAINED, "trained"), (FRESH, "re-initialised, then trained"), (FROZEN, "frozen"),
                (DATA, "input / output"))]
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=8.5, frameon=False, bbox_to_anchor=(0.5, -0.06))
    return fig


# --------------------------------------------------------------------------- Algorithm 1 as a timeline


def algorithm1_timeline(warmup: int = 4, joint: int = 4, rollout_steps: int | None = None,
                        num_envs: int | None = None) -> NotebookFigure:
    """One pass of Algorithm 1's loop (lines 4-24) drawn against time: who is updated when."""
    fig = _figure(13, 3.4)
    ax = fig.subplots()
    ax.set_xlim(-0.2, warmup + joint + 8.6)
    ax.set_ylim(-0.15, 3.75)
    ax.axis("off")
    lanes = {"μ (generator)": 3.0, "φ (master)": 2.0, r"$\tilde\theta$ / θ (sub-policies)": 1.0, "Π": 0.0}
    for name, y in lanes.items():
        ax.text(-0.15, y + 0.3, name, ha="right", va="center", fontsize=9)
        ax.plot([0, warmup + joint + 6.6], [y + 0.3, y + 0.3], color="0.9", lw=1, zorder=0)
    _box(ax, 0.0, 3.0, 1.8, 0.6, "lines 4-8: walk π_μ^G,\nSetTask(s_0, s*, o*)", DATA, "walk", fontsize=7.5)
    x = 2.0
    _box(ax, x, 2.0, 0.5, 0.6, "new φ", FRESH, "reset", fontsize=7)
    x += 0.6
    per = "" if rollout_steps is None or num_envs is None else f"\n{rollout_steps}×{num_envs} frames"
    for w in range(warmup):
        _box(ax, x + w, 2.0, 0.9, 0.6, f"w={w}{per}", FRESH, "warmup", fontsize=6.5)
        _box(ax, x + w, 1.0, 0.9, 0.6, "fixed", FROZEN, "theta_fixed", fill=0.05, fontsize=6.5)
    ax.text(x + warmup / 2, 2.75, f"lines 9-12: warm-up, W = {warmup} updates of φ only", ha="center", fontsize=8)
    x += warmup
    ax.axvline(x + 0.02, ymin=0.25, ymax=0.55, color="black", ls=":", lw=1)
    ax.text(x + 0.05, 1.72, r"line 13:" "\n" r"$\tilde\theta \leftarrow \theta$", fontsize=7, va="center")
    x += 0.5
    for j in range(joint):
        _box(ax, x + j, 2.0, 0.9, 0.6, f"j={j}{per}", FRESH, "joint", fontsize=6.5)
        _box(ax, x + j, 1.0, 0.9, 0.6, r"$\tilde\theta$ step", TRAINED, "joint_theta", fontsize=6.5)
    ax.text(x + joint / 2, 2.75, f"lines 14-18: joint period, J = {joint} updates of φ and " + r"$\tilde\theta$", ha="center", fontsize=8)
    x += joint + 0.2
    _box(ax, x, 1.0, 1.3, 0.6, r"line 19: Reptile" "\n" r"$\theta \leftarrow \theta + \beta(\tilde\theta - \theta)$", TRAINED, "reptile", fontsize=7)
    x += 1.5
    _box(ax, x, 3.0, 1.6, 0.6, "line 20: R_G (Eq. 3)\nfrom r; update μ", TRAINED, "generator_update", fontsize=7)
    _arrow(ax, (x - 0.2, 1.6), (x + 0.2, 3.0), color=TRAINED, gid="success_rate")
    ax.text(x - 0.1, 2.25, "success\nrate r", fontsize=7, color=TRAINED)
    x += 1.8
    _box(ax, x, 0.0, 1.6, 0.6, "lines 21-24: Π keeps\nthe last 4 μ's", DATA, "history", fontsize=7)
    _arrow(ax, (x + 0.2, 3.0), (x + 0.6, 0.6), color=DATA, ls="--")
    ax.text(x + 0.3, 2.2, "then line 3:\nthe next task", fontsize=7.5, ha="left", va="top")
    return fig


# --------------------------------------------------------------------------- Reptile in parameter space


def _quadratic_tasks():
    """Three 2-d tasks, each a long valley L_i(w) = ½ (w − c_i)ᵀ A_i (w − c_i) (flat along one
    direction, steep across it, each as steep as its own): the valleys cross pairwise, at three
    different points."""
    tasks = []
    for angle, c, steep in ((0.15, (1.5, 1.3), 1.5), (1.25, (0.2, 1.9), 0.2), (2.45, (-0.7, -0.8), 0.8)):
        u = np.array([np.cos(angle), np.sin(angle)])
        v = np.array([-u[1], u[0]])
        tasks.append((0.01 * np.outer(u, u) + steep * np.outer(v, v), np.array(c, dtype=float)))
    return tasks


def reptile_parameter_space(iterations: int = 60, inner_steps: int = 5, inner_lr: float = 0.4,
                            beta: float = 0.3) -> NotebookFigure:
    """Reptile and joint training on three quadratic tasks in a 2-d parameter space.

    Left: one Reptile iteration — inner SGD from θ to θ̃ on one task, then θ moves β of the way.
    Right: θ over many iterations (each the average step over the three tasks: batched Reptile,
    the expected update), against joint training (SGD on the average loss), with each task's
    valley. Joint training ends where the average loss is lowest *before* adapting; Reptile where
    it is lowest *after* ``inner_steps`` steps of adapting — the legend gives both losses."""
    tasks = _quadratic_tasks()

    def inner(theta, task):
        A, c = task
        path = [theta.copy()]
        w = theta.copy()
        for _ in range(inner_steps):
            w = w - inner_lr * A @ (w - c)
            path.append(w.copy())
        return np.array(path)

    def losses(w):
        before = np.mean([0.5 * (w - c) @ A @ (w - c) for A, c in tasks])
        after = np.mean([0.5 * (q - c) @ A @ (q - c) for (A, c) in tasks for q in [inner(w, (A, c))[-1]]])
        return before, after

    fig = _figure(12, 4.8)
    ax0, ax1 = fig.subplots(1, 2)
    grid = np.linspace(-2.5, 3.0, 120)
    X, Y = np.meshgrid(grid, grid)
    W = np.stack([X, Y], -1)
    colors = ("tab:blue", "tab:green", "tab:purple")
    for ax in (ax0, ax1):
        for (A, c), col in zip(tasks, colors):
            D = W - c
            L = 0.5 * np.einsum("...i,ij,...j->...", D, A, D)
            ax.contour(X, Y, L, levels=[0.01, 0.05], colors=[col], linewidths=[1.5, 0.7], alpha=0.8)
        ax.set_aspect("equal")
        ax.set_xlim(-2.5, 3.0)
        ax.set_ylim(-2.5, 3.0)
        ax.set_xlabel("parameter 1")
        ax.set_ylabel("parameter 2")
    theta0 = np.array([2.5, -2.0])
    path = inner(theta0, tasks[0])
    new = theta0 + beta * (path[-1] - theta0)
    ax0.plot(path[:, 0], path[:, 1], ".-", color=colors[0], gid="inner_path", label=f"{inner_steps} SGD steps on task 1")
    ax0.scatter(*theta0, s=70, c="black", zorder=5, label="θ")
    ax0.scatter(*path[-1], s=70, marker="s", c=colors[0], edgecolors="black", zorder=5, label=r"$\tilde\theta$ (adapted)")
    _arrow(ax0, tuple(theta0), tuple(new), color="tab:red", gid="reptile_step")
    ax0.scatter(*new, s=70, marker="*", c="tab:red", zorder=6, label=r"$\theta + \beta(\tilde\theta - \theta)$" + f", β = {beta}")
    ax0.set_title("one Reptile iteration (rings: each task's valley of good solutions)", fontsize=9.5)
    ax0.legend(fontsize=7.5, loc="upper left")

    theta, joint = theta0.copy(), theta0.copy()
    trail, joint_trail = [theta.copy()], [joint.copy()]
    for _ in range(iterations):
        theta = theta + beta * np.mean([inner(theta, t)[-1] - theta for t in tasks], axis=0)
        for _ in range(inner_steps):
            joint = joint - inner_lr * np.mean([A @ (joint - c) for A, c in tasks], axis=0)
        trail.append(theta.copy())
        joint_trail.append(joint.copy())
    trail, joint_trail = np.array(trail), np.array(joint_trail)
    (r0, rk), (j0, jk) = losses(trail[-1]), losses(joint_trail[-1])
    ax1.plot(trail[:, 0], trail[:, 1], ".-", color="tab:red", ms=3, gid="reptile_trail",
             label=f"Reptile: loss {r0:.3f} before, {rk:.3f} after {inner_steps} steps")
    ax1.plot(joint_trail[:, 0], joint_trail[:, 1], ".-", color="tab:gray", ms=3, gid="joint_trail",
             label=f"joint: loss {j0:.3f} before, {jk:.3f} after {inner_steps} steps")
    for task, col in zip(tasks, colors):
        p = inner(trail[-1], task)
        ax1.plot(p[:, 0], p[:, 1], ":", color=col, lw=1.2)
    ax1.scatter(*trail[-1], s=80, marker="*", c="tab:red", zorder=6)
    ax1.scatter(*joint_trail[-1], s=60, marker="D", c="tab:gray", zorder=6)
    ax1.set_title(f"{iterations} iterations; dotted: {inner_steps} steps from Reptile's θ to each task", fontsize=9.5)
    ax1.legend(fontsize=7.5, loc="upper left")
    return fig
