"""The scene top-down with matplotlib patches (floor polygons, wall segments, furniture and
object rectangles), so that figures do not depend on the raster renderer and their artists can
be counted; trajectories on it (:func:`plot_trajectories`), the generator's curriculum (the
paper's Figure 2, :func:`plot_curriculum`) and egocentric frames beside the map
(:func:`plot_episode_strip`).
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection
from matplotlib.colors import ListedColormap, Normalize
from matplotlib.figure import Figure
from matplotlib.gridspec import GridSpec
from matplotlib.lines import Line2D
from matplotlib.patches import FancyArrow, Patch, Polygon, Rectangle

from ultra_lite.world.scene import Scene

from .common import (
    ACTION_NAMES,
    END_COLOR,
    FLOOR_COLORS,
    START_COLOR,
    TARGET_COLOR,
    WALL_COLOR,
    _darker,
    _is_pose,
    _new_figure,
    _options,
    _pose,
    _poses,
    _rgb01,
    _scene_id,
    as_scene,
    subpolicy_color,
)


def draw_scene(ax, scene: Scene, highlight: str | Sequence[str] | None = None, labels: bool = False,
               margin: float = 0.3) -> dict[str, list]:
    """Draw ``scene`` top-down on ``ax``: floor polygons, walls, furniture, objects.

    ``highlight`` names target classes (or object ids) to outline in gold. Returns the artists
    by layer: ``{"floor", "walls", "furniture", "objects", "highlight"}``.
    """
    if isinstance(highlight, str):
        highlight = [highlight]
    hl = set(highlight or ())
    art: dict[str, list] = {"floor": [], "walls": [], "furniture": [], "objects": [], "highlight": []}
    for room in scene.rooms:
        p = Polygon(room.outline, closed=True, facecolor=FLOOR_COLORS.get(room.category, "#eeeeee"),
                    edgecolor="none", zorder=0, gid="floor")
        ax.add_patch(p)
        art["floor"].append(p)
    walls = LineCollection([list(w) for w in scene.walls], colors=WALL_COLOR, linewidths=2.5,
                           capstyle="round", zorder=4, gid="walls")
    ax.add_collection(walls)
    art["walls"].append(walls)
    for b in scene.furniture:
        x0, y0, x1, y1 = b.bounds
        rgb = _rgb01(b.color)
        r = Rectangle((x0, y0), x1 - x0, y1 - y0, facecolor=rgb, edgecolor=_darker(rgb), lw=0.8,
                      zorder=1, gid=f"furniture:{b.id}")
        ax.add_patch(r)
        art["furniture"].append(r)
    for b in scene.objects:
        x0, y0, x1, y1 = b.bounds
        rgb = _rgb01(b.color)
        r = Rectangle((x0, y0), x1 - x0, y1 - y0, facecolor=rgb, edgecolor="black", lw=0.6,
                      zorder=2, gid=f"object:{b.id}")
        ax.add_patch(r)
        art["objects"].append(r)
        if b.kind in hl or b.id in hl:
            pad = 0.08
            h = Rectangle((x0 - pad, y0 - pad), x1 - x0 + 2 * pad, y1 - y0 + 2 * pad, fill=False,
                          edgecolor=TARGET_COLOR, lw=2.5, zorder=5, gid=f"highlight:{b.id}")
            ax.add_patch(h)
            art["highlight"].append(h)
            if labels:
                ax.annotate(b.kind, (b.center[0], y1 + pad), ha="center", va="bottom", fontsize=7,
                            color="black", zorder=6,
                            bbox={"boxstyle": "round,pad=0.15", "fc": TARGET_COLOR, "ec": "none", "alpha": 0.9})
    x0, y0, x1, y1 = scene.bounds()
    ax.set_xlim(x0 - margin, x1 + margin)
    ax.set_ylim(y0 - margin, y1 + margin)
    ax.set_aspect("equal")
    return art


def _heading_arrow(ax, pose, color, length=0.28, gid="heading", zorder=7):
    x, y, h, _ = _pose(pose)
    dx, dy = length * math.cos(math.radians(h)), length * math.sin(math.radians(h))
    a = FancyArrow(x, y, dx, dy, width=0.035, head_width=0.13, head_length=0.11,
                   length_includes_head=True, color=color, ec="black", lw=0.5, zorder=zorder, gid=gid)
    ax.add_patch(a)
    return a


def draw_trajectory(ax, record: Mapping, color_by: str = "option", color=None, lw: float = 2.4,
                    markers: bool = True, zorder: int = 6, alpha: float = 1.0) -> dict[str, Any]:
    """Draw one episode's path on ``ax``: one line segment per step, coloured per step.

    ``color_by``: ``"option"`` (the sub-policy that acted), ``"time"`` (step index, viridis) or
    ``"none"`` (the single ``color``). In-place steps (rotations, looks, Done) are zero-length
    segments, counted all the same (``len(segments) == len(poses) - 1``), and rotations and looks
    are also shown as small dots in the acting colour. Marks the start (black circle + heading)
    and the end (white, black-edged square + heading): achromatic, so that no marker shares a
    sub-policy's colour (``viz.common``).
    """
    poses = _poses(record)
    n = max(len(poses) - 1, 0)
    segs = [[poses[t, :2], poses[t + 1, :2]] for t in range(n)]
    if color_by == "option":
        colors = [subpolicy_color(o) for o in _options(record, n)]
    elif color_by == "time":
        cmap = colormaps["viridis"]
        colors = [cmap(t / max(n - 1, 1)) for t in range(n)]
    else:
        colors = [color or "#1f77b4"] * n
    lc = LineCollection(segs, colors=colors, linewidths=lw, capstyle="round", zorder=zorder,
                        alpha=alpha, gid="trajectory")
    ax.add_collection(lc)
    out: dict[str, Any] = {"segments": lc, "start": None, "end": None, "turns": None}
    # in-place steps (rotations, looks) would be invisible: a small dot in the acting colour
    still = [t for t in range(n) if np.allclose(poses[t, :2], poses[t + 1, :2]) and
             not np.allclose(poses[t, 2:], poses[t + 1, 2:])]
    if still and markers:
        out["turns"] = ax.scatter(poses[still, 0], poses[still, 1], s=26, c=[colors[t] for t in still],
                                  edgecolors="white", linewidths=0.6, zorder=zorder + 1, alpha=alpha, gid="turns")
    if markers and len(poses):
        out["start"] = ax.scatter([poses[0, 0]], [poses[0, 1]], s=70, c=START_COLOR, edgecolors="black",
                                  linewidths=0.8, zorder=zorder + 2, gid="start")
        _heading_arrow(ax, poses[0], START_COLOR, zorder=zorder + 1)
        out["end"] = ax.scatter([poses[-1, 0]], [poses[-1, 1]], s=55, marker="s", c=END_COLOR,
                                edgecolors="black", linewidths=0.8, zorder=zorder + 2, gid="end")
        _heading_arrow(ax, poses[-1], "black", zorder=zorder + 1)  # a white arrow would vanish on the floor
    return out


def _draw_target(ax, target, zorder: int = 8):
    """A pose target (image goal): gold star + heading arrow. Class targets are highlighted by
    :func:`draw_scene` instead."""
    if target is None or isinstance(target, str) or not _is_pose(target):
        return None
    x, y, _, _ = _pose(target)
    s = ax.scatter([x], [y], s=240, marker="*", c=TARGET_COLOR, edgecolors="black", linewidths=0.8,
                   zorder=zorder, gid="target")
    _heading_arrow(ax, target, TARGET_COLOR, zorder=zorder - 1, gid="target_heading")
    return s


def _option_legend(ax, options: Iterable[int], loc="upper left", extra: Sequence = (), **kw):
    opts = sorted({int(o) for o in options})
    handles = [Line2D([0], [0], color=subpolicy_color(o), lw=3,
                      label=f"sub-policy {o}" if o >= 0 else "no sub-policy") for o in opts]
    handles += list(extra)
    if handles:
        ax.legend(handles=handles, loc=loc, fontsize=7, framealpha=0.9, **kw)


def _marker_legend_handles(class_target: bool, pose_target: bool) -> list:
    h = [Line2D([0], [0], marker="o", ls="none", mfc=START_COLOR, mec="black", ms=7, label="start"),
         Line2D([0], [0], marker="s", ls="none", mfc=END_COLOR, mec="black", ms=6, label="end")]
    if class_target:
        h.append(Patch(fill=False, ec=TARGET_COLOR, lw=2.5, label="target object"))
    if pose_target:
        h.append(Line2D([0], [0], marker="*", ls="none", mfc=TARGET_COLOR, mec="black", ms=12, label="goal pose"))
    return h


def _style_map_axes(ax, ticks: bool = True):
    if ticks:
        ax.tick_params(labelsize=7)
        ax.set_xlabel("x (m)", fontsize=8)
        ax.set_ylabel("y (m)", fontsize=8)
    else:
        ax.set_xticks([])
        ax.set_yticks([])
    for s in ax.spines.values():
        s.set_color("#999999")


# --------------------------------------------------------------------------- top-down trajectories


def plot_trajectories(scene, records: Mapping | Sequence[Mapping], color_by: str = "option",
                      title: str | None = None, legend: bool = True, ax=None) -> Figure:
    """Top-down map of ``scene`` with one or more episode records.

    Each step is coloured by the sub-policy that acted (``color_by="option"``; or ``"time"``,
    or ``"episode"`` for one colour per record); start and end marked; the target highlighted
    (class targets outlined in gold with a label, pose targets as a gold star). Pass ``ax`` to
    draw into an existing axes (its figure is returned).
    """
    scene = as_scene(scene)
    if isinstance(records, Mapping):
        records = [records]
    records = list(records)
    if ax is None:
        x0, y0, x1, y1 = scene.bounds()
        aspect = (y1 - y0 + 0.6) / max(x1 - x0 + 0.6, 1e-6)
        fig = _new_figure(6.4, max(3.0, min(9.0, 5.0 * aspect + 0.8)))
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    class_targets = sorted({r.get("target") for r in records if isinstance(r.get("target"), str)})
    draw_scene(ax, scene, highlight=class_targets, labels=True)
    all_opts: set[int] = set()
    ep_cmap = colormaps["tab10"]
    for i, r in enumerate(records):
        if color_by == "episode":
            draw_trajectory(ax, r, color_by="none", color=ep_cmap(i % 10))
        else:
            draw_trajectory(ax, r, color_by=color_by)
        all_opts.update(_options(r, max(len(r.get("poses") or []) - 1, 0)))
        _draw_target(ax, r.get("target"))
    pose_targets = any(_is_pose(r.get("target")) and not isinstance(r.get("target"), str) for r in records)
    if title is None:
        succ = [bool(r.get("success")) for r in records]
        tgt = ", ".join(class_targets) if class_targets else ("goal pose" if pose_targets else "")
        title = f"{scene.id}" + (f" — target: {tgt}" if tgt else "")
        if records:
            title += f" — {sum(succ)}/{len(succ)} success"
    ax.set_title(title, fontsize=10)
    _style_map_axes(ax)
    if legend and records:
        extra = _marker_legend_handles(bool(class_targets), pose_targets)
        if color_by == "option":
            _option_legend(ax, all_opts, extra=extra, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        else:
            ax.legend(handles=extra, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    return fig


# --------------------------------------------------------------------------- Figure 2: curriculum


def _group_tasks(tasks) -> dict[str, list[dict]]:
    if isinstance(tasks, Mapping):
        return {str(k): list(v) for k, v in tasks.items()}
    groups: dict[str, list[dict]] = defaultdict(list)
    for t in tasks:
        groups[str(t.get("scene"))].append(t)
    return dict(groups)


def _start_key(t) -> tuple[float, float]:
    x, y, _, _ = _pose(t["start"] if t.get("start") is not None else t["path"][0])
    return (round(x, 3), round(y, 3))


def plot_curriculum(tasks, scenes=None, max_scenes: int = 3, same_start: bool = True,
                    cmap: str = "Blues", max_tasks: int | None = 60) -> Figure:
    """The generator's curriculum (the paper's Figure 2), one subplot per scene.

    ``tasks``: a list of task dicts (grouped by their ``"scene"``) or a mapping scene id -> tasks.
    ``scenes``: Scene objects or ids choosing which scenes (and their order); by default the
    ``max_scenes`` scenes with the most tasks. With ``same_start`` only the tasks from the most
    frequent start position of each scene are drawn (the paper shows tasks from one start); if
    every start differs, all are drawn. Each task's path is a line whose darkness grows with its
    task index (shared colour scale, colour bar at the right), ending in a dot at its target.
    ``max_tasks`` thins a long curriculum evenly (first and last task kept).
    """
    groups = _group_tasks(tasks)
    if scenes is None:
        order = sorted(groups, key=lambda s: (-len(groups[s]), s))[:max_scenes]
        scene_objs = {s: None for s in order}
    else:
        if isinstance(scenes, (str, Scene)):
            scenes = [scenes]
        scene_objs = {_scene_id(s): (s if isinstance(s, Scene) else None) for s in scenes}
        order = list(scene_objs)
    if not order:
        raise ValueError("plot_curriculum: no tasks to draw")
    chosen: dict[str, list[dict]] = {}
    for sid in order:
        ts = sorted(groups.get(sid, []), key=lambda t: t["task_index"])
        if same_start and ts:
            counts = Counter(_start_key(t) for t in ts)
            key, c = counts.most_common(1)[0]
            if c > 1:
                ts = [t for t in ts if _start_key(t) == key]
        if max_tasks is not None and len(ts) > max_tasks:
            idx = np.unique(np.linspace(0, len(ts) - 1, max_tasks).round().astype(int))
            ts = [ts[i] for i in idx]
        chosen[sid] = ts
    all_idx = [t["task_index"] for ts in chosen.values() for t in ts] or [0, 1]
    norm = Normalize(vmin=min(all_idx), vmax=max(max(all_idx), min(all_idx) + 1))
    cm = colormaps[cmap]

    def shade(i):  # keep the lightest tasks visible on the floor colour
        return cm(0.3 + 0.7 * norm(i))

    fig = _new_figure(4.2 * len(order) + 0.8, 4.6)
    axes = [fig.add_subplot(1, len(order), c + 1) for c in range(len(order))]
    for ax, sid in zip(axes, order):
        scene = scene_objs[sid] or as_scene(sid)
        draw_scene(ax, scene)
        ts = chosen[sid]
        for t in ts:
            p = np.array([_pose(q)[:2] for q in t["path"]])
            col = shade(t["task_index"])
            ax.add_line(Line2D(p[:, 0], p[:, 1], color=col, lw=2.0, alpha=0.95, solid_capstyle="round",
                               zorder=6 + norm(t["task_index"]), gid="task"))
            tx, ty, _, _ = _pose(t["target"])
            ax.scatter([tx], [ty], s=22, color=col, edgecolors="black", linewidths=0.4, zorder=8, gid="task_target")
        starts = {_start_key(t) for t in ts}
        if starts:
            sx, sy = zip(*starts)
            ax.scatter(sx, sy, s=110, c=START_COLOR, edgecolors="black", linewidths=1.0, zorder=9, gid="start")
        rng = f"#{ts[0]['task_index']}–#{ts[-1]['task_index']}" if ts else ""
        ax.set_title(f"{sid}\n{len(ts)} tasks ({rng})" if ts else f"{sid}\nno tasks", fontsize=9)
        _style_map_axes(ax, ticks=False)
    shades = ListedColormap(cm(np.linspace(0.3, 1.0, 256)))
    cb = fig.colorbar(ScalarMappable(norm=norm, cmap=shades), ax=axes, shrink=0.8, pad=0.02)
    cb.set_label("task index (darker = later in training)", fontsize=8)
    cb.ax.tick_params(labelsize=7)
    fig.suptitle("Generator curriculum: tasks proposed from one start", fontsize=11)
    return fig


# --------------------------------------------------------------------------- egocentric strip


def _default_camera(scene: Scene, size: int):
    try:
        from ultra_lite.render.camera import Camera
    except ImportError:
        return None
    try:
        return Camera(scene, size, size)
    except Exception:  # a half-written renderer must not break figures
        return None


def _frame_at(record, t, camera):
    frames = record.get("frames")
    if frames is not None and t < len(frames) and frames[t] is not None:
        return np.asarray(frames[t])
    if camera is not None:
        try:
            return np.asarray(camera.render(tuple(record["poses"][t])))
        except Exception:
            return None
    return None


def plot_episode_strip(scene, record: Mapping, n_frames: int = 8, camera=None, image_size: int = 64,
                       steps: Sequence[int] | None = None) -> Figure:
    """An episode's egocentric camera frames side by side with its top-down map.

    Frames come from ``record["frames"]`` when present, else from ``camera.render(pose)`` (by
    default ``ultra_lite.render.camera.Camera(scene, image_size, image_size)`` if that module
    exists), else a grey placeholder. ``steps`` picks the time steps shown (default: ``n_frames``
    evenly spaced, first and last included). Each frame's border has the colour of the
    sub-policy acting at that step and its title gives the step and the action taken; the map
    numbers the same poses.
    """
    scene = as_scene(scene)
    poses = _poses(record)
    T = len(poses)
    if T == 0:
        raise ValueError("plot_episode_strip: the record has no poses")
    if steps is None:
        steps = sorted(set(np.linspace(0, T - 1, min(n_frames, T)).round().astype(int).tolist()))
    steps = [int(s) for s in steps if 0 <= int(s) < T]
    if camera is None and record.get("frames") is None:
        camera = _default_camera(scene, image_size)
    ncols = math.ceil(len(steps) / 2) if len(steps) > 4 else len(steps)
    nrows = 2 if len(steps) > 4 else 1
    fig = _new_figure(3.6 + 1.7 * ncols, 3.9 if nrows == 2 else 2.6)
    gs = GridSpec(nrows, ncols + 2, figure=fig, width_ratios=[1.05, 1.05] + [1] * ncols)
    ax_map = fig.add_subplot(gs[:, :2])
    actions = list(record.get("actions") or [])
    opts = _options(record, max(T - 1, 0))
    tgt = record.get("target")
    draw_scene(ax_map, scene, highlight=[tgt] if isinstance(tgt, str) else None, labels=True)
    draw_trajectory(ax_map, record, color_by="option")
    _draw_target(ax_map, tgt)
    seen: Counter = Counter()
    for n, t in enumerate(steps):
        x, y = poses[t, :2]
        key = (round(x, 3), round(y, 3))
        dx = 4 + 10 * seen[key]  # labels of poses at the same spot side by side
        seen[key] += 1
        ax_map.annotate(str(n + 1), (x, y), xytext=(dx, 4), textcoords="offset points", fontsize=7,
                        zorder=12, bbox={"boxstyle": "circle,pad=0.15", "fc": "white", "ec": "black", "lw": 0.5})
    ok = "success" if record.get("success") else "failure"
    ax_map.set_title(f"{scene.id} — {tgt if isinstance(tgt, str) else 'goal pose'} — {ok}", fontsize=9)
    _style_map_axes(ax_map, ticks=False)
    for n, t in enumerate(steps):
        ax = fig.add_subplot(gs[n // ncols, 2 + n % ncols])
        img = _frame_at(record, t, camera)
        if img is None:
            ax.imshow(np.full((8, 8, 3), 200, dtype=np.uint8), gid="frame")
            ax.text(0.5, 0.5, "no camera", transform=ax.transAxes, ha="center", va="center", fontsize=7)
        else:
            ax.imshow(img, interpolation="nearest", gid="frame")
        act = ACTION_NAMES[actions[t]] if t < len(actions) and 0 <= actions[t] < len(ACTION_NAMES) else "end"
        ax.set_title(f"{n + 1}: t={t} {act}", fontsize=7)
        ax.set_xticks([])
        ax.set_yticks([])
        col = subpolicy_color(opts[t]) if t < len(opts) else "black"
        for s in ax.spines.values():
            s.set_color(col)
            s.set_linewidth(2.5)
    return fig
