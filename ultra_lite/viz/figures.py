"""The paper's figures in matplotlib, as functions a notebook calls and the CLI saves.

Every ``plot_*`` function returns a :class:`matplotlib.figure.Figure` built without pyplot (a
:class:`NotebookFigure`: a notebook shows it exactly once, as the cell's value, and it is safe
from threads); :func:`save_figure` writes it. The
scene is drawn here with matplotlib patches (floor polygons, wall segments, furniture and
object rectangles), so that figures do not depend on the raster renderer and their artists can
be counted. Artists that carry data have a ``gid`` (``"trajectory"``, ``"task"``, ``"curve"``,
...) so tests and notebooks can find them.

The plain structures drawn:

* **Episode record** (``algos.transfer.evaluate``, ``ultra-lite evaluate --json``, sub-policy
  rollouts; ``ultra_lite.records.EpisodeRecord``): ``{"scene", "target", "poses",
  "actions", "options", "success", "frames"?}``; ``poses`` are ``[x, y, heading, horizon]``
  (start included, one per step), ``options[t]`` is the sub-policy that chose ``actions[t]``
  (``-1`` if none). ``target`` is a class name (object goal) or a pose (image goal).
* **Generator task** (a line of Algorithm 1's ``meta_train.jsonl``, ``ultra_lite.records``):
  ``{"task_index", "scene", "start", "target", "path"}``; see :func:`as_tasks`.
* **Runner jobs** (``RUN/jobs/<method>__seed<k>.json``): ``{"method", "seed", "metrics":
  {"success_all", "spl_all", "success_l5", "spl_l5"}, "curve": {"iterations", "reward"},
  "config", "K"?}``; see :func:`load_jobs`.

Figure map: :func:`plot_trajectories` (top-down map), :func:`plot_curriculum` (the paper's
Figure 2), :func:`plot_learning_curves` (Figure 3), :func:`plot_subpolicy_grid` and
:func:`plot_action_distributions` (Figure 4, with :func:`subpolicy_consistency` making
"consistent behaviour" a number), :func:`plot_k_sweep` (Figure 5) and
:func:`plot_episode_strip` (egocentric frames beside the map).
"""

from __future__ import annotations

import json
import math
import re
from collections import Counter, defaultdict
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection
from matplotlib.colors import ListedColormap, Normalize, to_rgb
from matplotlib.figure import Figure
from matplotlib.gridspec import GridSpec
from matplotlib.lines import Line2D
from matplotlib.patches import FancyArrow, Patch, Polygon, Rectangle

from ultra_lite.world.lattice import GRID, NUM_ACTIONS, Action, LatticePose, from_lattice
from ultra_lite.world.scene import Scene, load_scene

__all__ = [
    "ACTION_NAMES",
    "FLOOR_COLORS",
    "NotebookFigure",
    "SUBPOLICY_COLORS",
    "as_scene",
    "draw_scene",
    "draw_trajectory",
    "as_tasks",
    "load_jobs",
    "load_records",
    "load_tasks",
    "mean_ci95",
    "plot_action_distributions",
    "plot_curriculum",
    "plot_episode_strip",
    "plot_k_sweep",
    "plot_learning_curves",
    "plot_subpolicy_grid",
    "plot_trajectories",
    "save_figure",
    "split_k_suffix",
    "subpolicy_color",
    "subpolicy_consistency",
    "t_quantile_975",
]

ACTION_NAMES = tuple(a.name for a in Action)

# Ten distinguishable colours for sub-policies 0..9 (tab10 with its grey replaced), and a grey
# for steps no sub-policy chose (option -1: e.g. a flat policy, or the master's Done).
SUBPOLICY_COLORS = (
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
    "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#393b79",
)  # fmt: skip
NO_OPTION_COLOR = "#7f7f7f"

DISPLACEMENT_REF_M = 4 * GRID
"""Net distance (metres) a sub-policy's run must carry the agent for its displacement factor to
reach 1 in :func:`subpolicy_consistency`: four lattice cells, what an option of N = 4 steps
covers walking straight ahead."""

FLOOR_COLORS = {
    "kitchen": "#f3ecdc",
    "living_room": "#efe6d8",
    "bedroom": "#eae4f0",
    "bathroom": "#e3eef2",
}
WALL_COLOR = "#2b2b2b"
TARGET_COLOR = "#ffc400"
START_COLOR = "#2ca02c"
END_COLOR = "#d62728"


# --------------------------------------------------------------------------- small helpers


def subpolicy_color(k: int | None) -> str:
    """The colour of sub-policy ``k`` (grey for ``-1``/``None``; cycles past 10)."""
    if k is None or int(k) < 0:
        return NO_OPTION_COLOR
    return SUBPOLICY_COLORS[int(k) % len(SUBPOLICY_COLORS)]


def _pose(p) -> tuple[float, float, float, float]:
    """Any pose form -> ``(x, y, heading_deg, horizon_deg)`` as floats."""
    if isinstance(p, LatticePose):
        p = from_lattice(p)
    if isinstance(p, Mapping):
        p = (p.get("x", 0.0), p.get("y", 0.0), p.get("heading", 0.0), p.get("horizon", 0.0))
    vals = [float(v) for v in p]
    while len(vals) < 4:
        vals.append(0.0)
    return vals[0], vals[1], vals[2], vals[3]


def _poses(record: Mapping) -> np.ndarray:
    poses = record.get("poses") or []
    if len(poses) == 0:
        return np.zeros((0, 4))
    return np.array([_pose(p) for p in poses], dtype=float)


def _options(record: Mapping, n: int) -> list[int]:
    """Per-step options, padded with -1 to ``n`` steps."""
    opts = [(-1 if o is None else int(o)) for o in (record.get("options") or [])]
    return (opts + [-1] * n)[:n]


def _is_pose(target) -> bool:
    return isinstance(target, (list, tuple, np.ndarray, LatticePose)) and len(target) >= 2


def as_scene(s) -> Scene:
    """A Scene as is, or a scene id loaded with :func:`ultra_lite.world.scene.load_scene`."""
    return s if isinstance(s, Scene) else load_scene(str(s))


def _scene_id(s) -> str:
    return s.id if isinstance(s, Scene) else str(s)


def _rgb01(color) -> tuple[float, float, float]:
    if isinstance(color, str):
        return to_rgb(color)
    c = tuple(float(v) for v in color[:3])
    return tuple(v / 255.0 for v in c) if max(c) > 1.0 else c


def _darker(rgb, f: float = 0.6) -> tuple[float, float, float]:
    return tuple(f * v for v in rgb)


class NotebookFigure(Figure):
    """A pyplot-free :class:`~matplotlib.figure.Figure` that Jupyter shows as a PNG when it is a
    cell's value, once (pyplot figures would be shown a second time by the inline backend)."""

    def _repr_png_(self) -> bytes:
        import io

        buf = io.BytesIO()
        self.savefig(buf, format="png", dpi=100, facecolor="white")
        return buf.getvalue()


def _new_figure(w: float, h: float) -> Figure:
    return NotebookFigure(figsize=(w, h), dpi=100, layout="constrained")


def save_figure(fig: Figure, path: str | Path, dpi: int = 150, close: bool = False) -> Path:
    """Write ``fig`` to ``path`` (parents created; format from the suffix, PNG by default).

    ``close=True`` also releases the figure's memory (for batch scripts).
    """
    path = Path(path)
    if not path.suffix:
        path = path.with_suffix(".png")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, facecolor="white")
    if close:
        fig.clear()
    return path


# --------------------------------------------------------------------------- loaders


def _read_json_or_jsonl(path: Path) -> list:
    text = path.read_text()
    try:
        data = json.loads(text)
    except json.JSONDecodeError:
        data = None
    if data is not None:
        return data if isinstance(data, list) else [data]
    rows = []
    for line in text.splitlines():
        line = line.strip()
        if not line:
            continue
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            continue  # tolerate a truncated last line of a live log
    return rows


def load_records(path: str | Path) -> list[dict]:
    """Episode records with their trajectories: the ``records`` of ``ultra-lite evaluate --json
    FILE`` (``ultra_lite.records.EpisodeRecord``), or a JSON list or JSON Lines of such records.
    Records without poses (a job's ``test.json`` keeps none) are dropped; missing optional keys
    get defaults."""
    rows = _read_json_or_jsonl(Path(path))
    if len(rows) == 1 and isinstance(rows[0], dict) and "poses" not in rows[0]:
        for key in ("episodes", "records"):
            if isinstance(rows[0].get(key), list):
                rows = rows[0][key]
                break
    out = []
    for r in rows:
        if not isinstance(r, dict) or not r.get("poses"):
            continue
        r = dict(r)
        r.setdefault("scene", None)
        r.setdefault("target", None)
        r.setdefault("actions", [])
        r.setdefault("options", [-1] * len(r["actions"]))
        r.setdefault("success", False)
        out.append(r)
    return out


def as_tasks(rows: Iterable[Mapping]) -> list[dict]:
    """Generator tasks to draw from Algorithm 1's per-task records (``meta_train.jsonl``: see
    ``ultra_lite.records.TaskRecord``): each gets ``path`` (``[start, target]`` when the record
    has no path), ``start``/``target`` as poses and ``task_index`` (its ``task``, else its
    position). Rows with neither a path nor a start and a target are dropped."""
    tasks = []
    for n, row in enumerate(rows):
        if not isinstance(row, Mapping):
            continue
        t = dict(row)
        pth = [list(_pose(p)) for p in (t.get("path") or [])]
        start = t.get("start")
        target = t.get("target")
        if not pth and start is not None and target is not None and _is_pose(start) and _is_pose(target):
            pth = [list(_pose(start)), list(_pose(target))]
        if not pth:
            continue
        t["path"] = pth
        t["start"] = list(_pose(start)) if start is not None and _is_pose(start) else pth[0]
        t["target"] = list(_pose(target)) if target is not None and _is_pose(target) else pth[-1]
        t["task_index"] = int(t.get("task_index", t.get("task", n)))
        t.setdefault("scene", None)
        tasks.append(t)
    return tasks


def load_tasks(path: str | Path) -> list[dict]:
    """The generator's tasks of a run (:func:`as_tasks`): ``path`` is Algorithm 1's log
    (``meta_train.jsonl``) or a run directory holding one (``ultra_lite.records.read_tasks``)."""
    from ultra_lite.records import read_jsonl, read_tasks

    path = Path(path)
    return as_tasks(read_tasks(path) if path.is_dir() else read_jsonl(path))


_JOB_NAME = re.compile(r"^(?P<method>.+?)__seed(?P<seed>-?\d+)$")
_K_SUFFIX = re.compile(r"^(?P<base>.*?)[\s_\-(,]+K\s*=?\s*(?P<k>\d+)\)?$", re.IGNORECASE)


def split_k_suffix(method: str) -> tuple[str, int | None]:
    """``"ultra_k4"`` / ``"ULTRA (K=4)"`` -> ``("ultra", 4)`` / ``("ULTRA", 4)``; else ``(method, None)``."""
    m = _K_SUFFIX.match(method)
    if not m or not m.group("base"):
        return method, None
    return m.group("base"), int(m.group("k"))


def load_jobs(run_dir: str | Path) -> list[dict]:
    """The runner's per-job results ``RUN/jobs/*.json`` (or ``RUN`` itself if it holds them).

    ``method`` and ``seed`` default to the file name ``<method>__seed<k>.json``; ``K`` to
    ``config["K"]`` (or ``config["num_subpolicies"]``) when present. Unreadable files are skipped.
    """
    run_dir = Path(run_dir)
    jobs_dir = run_dir / "jobs" if (run_dir / "jobs").is_dir() else run_dir
    jobs = []
    for f in sorted(jobs_dir.glob("*.json")):
        try:
            d = json.loads(f.read_text())
        except (OSError, json.JSONDecodeError):
            continue
        if not isinstance(d, dict):
            continue
        m = _JOB_NAME.match(f.stem)
        d.setdefault("method", m.group("method") if m else f.stem)
        d.setdefault("seed", int(m.group("seed")) if m else 0)
        cfg = d.get("config") or {}
        if d.get("K") is None:
            for key in ("K", "num_subpolicies", "n_subpolicies"):
                if isinstance(cfg, dict) and cfg.get(key) is not None:
                    d["K"] = cfg[key]
                    break
        base, k_name = split_k_suffix(str(d["method"]))
        if d.get("K") is None and k_name is not None:
            d["K"] = k_name
        d["method_base"] = base
        d["_file"] = str(f)
        jobs.append(d)
    return jobs


# --------------------------------------------------------------------------- scene drawing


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
    are also shown as small dots in the acting colour. Marks the start (green circle + heading)
    and the end (red square + heading).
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
        _heading_arrow(ax, poses[-1], END_COLOR, zorder=zorder + 1)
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


# --------------------------------------------------------------------------- Figure 4: sub-policies


def _grid_keys(records: Mapping) -> tuple[list[int], list[str]]:
    ks = sorted({int(k) for k, _ in records})
    ss = sorted({_scene_id(s) for _, s in records})
    return ks, ss


def plot_subpolicy_grid(records: Mapping, scenes=None, consistency: bool = True) -> Figure:
    """Each sub-policy run alone (the paper's Figure 4): rows = sub-policies, columns = scenes.

    ``records``: ``{(k, scene_id): record}``, the record of sub-policy ``k`` run alone for a
    fixed number of steps from a start in that scene. ``scenes``: optional Scene objects (or a
    mapping id -> Scene) to avoid loading them. With ``consistency`` each row is labelled with
    :func:`subpolicy_consistency`'s score.
    """
    if not records:
        raise ValueError("plot_subpolicy_grid: no records")
    ks, ss = _grid_keys(records)
    lookup: dict[str, Scene] = {}
    if isinstance(scenes, Mapping):
        lookup = {str(k): v for k, v in scenes.items()}
    elif scenes is not None:
        lookup = {s.id: s for s in scenes if isinstance(s, Scene)}
    by_key = {(int(k), _scene_id(s)): r for (k, s), r in records.items()}
    scores = subpolicy_consistency(records)["subpolicies"] if consistency else {}
    fig = _new_figure(2.6 * len(ss) + 0.6, 2.5 * len(ks) + 0.5)
    gs = fig.add_gridspec(len(ks), len(ss))
    for r, k in enumerate(ks):
        for c, sid in enumerate(ss):
            ax = fig.add_subplot(gs[r, c])
            scene = lookup.get(sid) or as_scene(sid)
            draw_scene(ax, scene, margin=0.15)
            rec = by_key.get((k, sid))
            if rec is not None:
                rec = dict(rec)
                n = max(len(rec.get("poses") or []) - 1, 0)
                rec["options"] = [k] * n
                draw_trajectory(ax, rec, color_by="option", lw=2.2)
            _style_map_axes(ax, ticks=False)
            if r == 0:
                ax.set_title(sid, fontsize=9)
            if c == 0:
                label = f"sub-policy {k}"
                if k in scores and not math.isnan(scores[k]["consistency"]):
                    label += f"\nconsistency {scores[k]['consistency']:.2f}"
                ax.set_ylabel(label, fontsize=9, color=subpolicy_color(k))
    fig.suptitle("Each sub-policy run alone from the same start in different scenes", fontsize=11)
    return fig


def _action_counts(actions: Iterable[int], num_actions: int) -> np.ndarray:
    c = np.zeros(num_actions, dtype=float)
    for a in actions:
        a = int(a)
        if 0 <= a < num_actions:
            c[a] += 1
    return c


def _jsd(p: np.ndarray, q: np.ndarray) -> float:
    """Jensen–Shannon divergence in bits (0 = identical, 1 = disjoint supports)."""
    m = 0.5 * (p + q)

    def kl(a, b):
        nz = a > 0
        return float(np.sum(a[nz] * np.log2(a[nz] / b[nz])))

    return 0.5 * kl(p, m) + 0.5 * kl(q, m)


def _net_displacement(poses: np.ndarray) -> float:
    """Straight-line distance (metres) between the first and the last position of ``poses``."""
    if len(poses) < 2:
        return 0.0
    return float(np.hypot(*(poses[-1, :2] - poses[0, :2])))


def _displacement_factor(poses: np.ndarray) -> float:
    """min(1, net displacement / :data:`DISPLACEMENT_REF_M`): 0 for a run that ends where it
    started (a LookUp at its limit, turning on the spot), 1 for one that got a metre away."""
    return min(1.0, _net_displacement(poses) / DISPLACEMENT_REF_M)


def _option_segments(rec: Mapping) -> list[tuple[int, int, int]]:
    """``(option, first step, end step)`` of each maximal run of steps of one option (option -1
    excluded) of an episode record."""
    acts = rec.get("actions") or []
    opts = _options(rec, len(acts))
    out, t = [], 0
    while t < len(opts):
        u = t
        while u < len(opts) and opts[u] == opts[t]:
            u += 1
        if opts[t] >= 0:
            out.append((opts[t], t, u))
        t = u
    return out


def subpolicy_consistency(records, num_actions: int = NUM_ACTIONS) -> dict:
    """How consistently each sub-policy behaves across scenes *and goes somewhere*, in [0, 1].

    For each sub-policy ``k`` and scene ``s``, ``P_k,s`` is the distribution of the primitive
    actions ``k`` chose in ``s`` (normalised counts over the action set), and::

        action_consistency_k = 1 - mean over scene pairs (s, s') of JSD(P_k,s || P_k,s')
        displacement_k       = mean over scenes s of min(1, d_k,s / DISPLACEMENT_REF_M)
        consistency_k        = action_consistency_k * displacement_k

    with the Jensen–Shannon divergence in bits (so the first lies in [0, 1]) and ``d_k,s`` the
    net distance in metres between where ``k``'s run in ``s`` started and ended (for episode
    records: of each of ``k``'s stretches of control, averaged weighted by their steps).
    ``action_consistency`` alone measures *what* a sub-policy does; it rates a no-op as
    perfectly consistent (pressing LookUp at its limit, or turning on the spot, is the same
    action in every scene). Weighting it by displacement gives such a sub-policy 0, and a skill
    scores high only if it is the same in every room and carries the agent at least
    ``DISPLACEMENT_REF_M`` away. Fewer than two scenes with actions give NaN for both; records
    without poses give a NaN ``displacement`` and ``consistency``.

    ``records`` is either ``{(k, scene): record}`` (each sub-policy run alone: every action of the
    record counts for ``k``) or a list of ordinary episode records, whose steps are attributed to
    ``record["options"][t]`` (steps with option -1 are ignored).

    Returns ``{"subpolicies": {k: {"distributions": {scene: array}, "counts": {scene: array},
    "consistency": float, "action_consistency": float, "displacement": float, "mean_jsd": float,
    "n_scenes": int}}, "mean_consistency": float, "action_names": [...]}``; ``mean_consistency``
    averages the non-NaN (displacement-weighted) scores.
    """
    counts: dict[int, dict[str, np.ndarray]] = defaultdict(dict)
    moved: dict[int, dict[str, list]] = defaultdict(lambda: defaultdict(list))  # k -> scene -> [(factor, steps)]
    no_poses: set[int] = set()

    def add(k, sid, acts):
        c = _action_counts(acts, num_actions)
        prev = counts[k].get(sid)
        counts[k][sid] = c if prev is None else prev + c

    def add_moves(k, sid, poses, steps):
        if len(poses) != steps + 1:
            no_poses.add(k)
        else:
            moved[k][sid].append((_displacement_factor(poses), steps))

    if isinstance(records, Mapping):
        for (k, s), rec in records.items():
            acts = rec.get("actions") or []
            add(int(k), _scene_id(s), acts)
            add_moves(int(k), _scene_id(s), _poses(rec), len(acts))
    else:
        for rec in records:
            acts = rec.get("actions") or []
            poses = _poses(rec)
            for o, a, b in _option_segments(rec):
                add(o, str(rec.get("scene")), acts[a:b])
                add_moves(o, str(rec.get("scene")), poses[a:b + 1] if len(poses) == len(acts) + 1 else poses[:0], b - a)
    out: dict[int, dict] = {}
    for k in sorted(counts):
        cs = {s: c for s, c in sorted(counts[k].items()) if c.sum() > 0}
        dists = {s: c / c.sum() for s, c in cs.items()}
        names = list(dists)
        pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1:]]
        if pairs:
            mean_jsd = float(np.mean([_jsd(dists[a], dists[b]) for a, b in pairs]))
            action_score = 1.0 - mean_jsd
        else:
            mean_jsd, action_score = float("nan"), float("nan")
        per_scene = [np.average([f for f, _ in moved[k][s]], weights=[max(n, 1) for _, n in moved[k][s]])
                     for s in names if moved[k].get(s)]
        disp = float(np.mean(per_scene)) if per_scene and k not in no_poses else float("nan")
        out[k] = {"distributions": dists, "counts": cs, "consistency": action_score * disp,
                  "action_consistency": action_score, "displacement": disp, "mean_jsd": mean_jsd,
                  "n_scenes": len(dists)}
    valid = [v["consistency"] for v in out.values() if not math.isnan(v["consistency"])]
    return {
        "subpolicies": out,
        "mean_consistency": float(np.mean(valid)) if valid else float("nan"),
        "action_names": list(ACTION_NAMES[:num_actions]),
    }


def plot_action_distributions(records_or_result, num_actions: int = NUM_ACTIONS) -> Figure:
    """Per sub-policy, its primitive-action distribution in each scene (grouped bars), titled
    with its consistency score. Accepts what :func:`subpolicy_consistency` accepts, or its result.
    """
    res = records_or_result
    if not (isinstance(res, Mapping) and "subpolicies" in res):
        res = subpolicy_consistency(records_or_result, num_actions=num_actions)
    subs = res["subpolicies"]
    if not subs:
        raise ValueError("plot_action_distributions: no sub-policy actions")
    names = res["action_names"]
    ks = sorted(subs)
    ncol = min(4, len(ks))
    nrow = math.ceil(len(ks) / ncol)
    fig = _new_figure(3.3 * ncol, 2.6 * nrow + 0.6)
    scenes_all = sorted({s for k in ks for s in subs[k]["distributions"]})
    shades = {s: i for i, s in enumerate(scenes_all)}
    for i, k in enumerate(ks):
        ax = fig.add_subplot(nrow, ncol, i + 1)
        dists = subs[k]["distributions"]
        m = max(len(dists), 1)
        width = 0.8 / m
        base = np.array(to_rgb(subpolicy_color(k)))
        for j, (s, p) in enumerate(dists.items()):
            f = 0.45 + 0.55 * (shades[s] / max(len(scenes_all) - 1, 1))
            col = tuple(1 - f * (1 - base))
            x = np.arange(len(names)) - 0.4 + width * (j + 0.5)
            ax.bar(x, p, width=width, color=col, edgecolor="black", linewidth=0.3, label=s, gid="bar")
        score = subs[k]["consistency"]
        ax.set_title(f"sub-policy {k}: consistency {score:.2f}" if not math.isnan(score)
                     else f"sub-policy {k}", fontsize=9, color=subpolicy_color(k))
        ax.set_xticks(np.arange(len(names)))
        ax.set_xticklabels([n.replace("Rotate", "Rot").replace("Move", "Mv") for n in names], fontsize=7,
                           rotation=30)
        ax.set_ylim(0, 1.0)
        ax.tick_params(axis="y", labelsize=7)
        if i % ncol == 0:
            ax.set_ylabel("fraction of steps", fontsize=8)
        if i == 0 and len(scenes_all) <= 8:
            ax.legend(fontsize=6, title="scene", title_fontsize=6)
    mc = res["mean_consistency"]
    fig.suptitle("Primitive actions of each sub-policy across scenes"
                 + (f" (mean consistency {mc:.2f})" if not math.isnan(mc) else ""), fontsize=11)
    return fig


# --------------------------------------------------------------------------- Figures 3 and 5

# Two-sided 95% Student-t quantiles t_{0.975, df} (no scipy dependency); df > 30 uses 1.96.
_T975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
         2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
         2.052, 2.048, 2.045, 2.042)


def t_quantile_975(df: int) -> float:
    """The 0.975 quantile of Student's t with ``df`` degrees of freedom (table; 1.96 past 30)."""
    if df < 1:
        return float("nan")
    return _T975[df - 1] if df <= len(_T975) else 1.96


def mean_ci95(values, axis: int = 0) -> tuple[np.ndarray, np.ndarray, int]:
    """Mean and half-width of the 95% confidence interval (Student t, ``ddof=1``) along ``axis``.

    Returns ``(mean, halfwidth, n)``; with a single value the half-width is 0.
    """
    v = np.asarray(values, dtype=float)
    n = v.shape[axis]
    mean = v.mean(axis=axis)
    if n < 2:
        return mean, np.zeros_like(mean), n
    half = t_quantile_975(n - 1) * v.std(axis=axis, ddof=1) / math.sqrt(n)
    return mean, half, n


def _method_order(methods: Iterable[str]) -> list[str]:
    ms = list(dict.fromkeys(methods))
    # ULTRA variants last so that they sit on top of the baselines.
    return sorted(ms, key=lambda m: (m.lower().startswith("ultra"), m.lower()))


def _base(job) -> str:
    """The method name without a K suffix (``"ULTRA (K=4)"`` -> ``"ULTRA"``)."""
    return str(job.get("method_base") or split_k_suffix(str(job.get("method", "?")))[0])


def _job_K(job) -> int | None:
    k = job.get("K")
    if k is None:
        k = split_k_suffix(str(job.get("method", "")))[1]
    return None if k is None else int(k)


def _jobs_for_curves(jobs: list[dict], K: int | None) -> dict[str, list[dict]]:
    groups: dict[str, list[dict]] = defaultdict(list)
    for j in jobs:
        c = j.get("curve") or {}
        if c.get("iterations") and c.get("reward"):
            groups[_base(j)].append(j)
    out = {}
    for m, js in groups.items():
        ks = {_job_K(j) for j in js} - {None}
        if K is not None:
            js = [j for j in js if _job_K(j) == K] or [j for j in js if _job_K(j) is None]
        elif any(_job_K(j) is None for j in js):
            js = [j for j in js if _job_K(j) is None]  # the main runs; K-sweep runs are Figure 5's
        elif len(ks) > 1:
            keep = 7 if 7 in ks else Counter(_job_K(j) for j in js).most_common(1)[0][0]
            js = [j for j in js if _job_K(j) == keep]
        if js:
            out[m] = js
    return out


def _align_curves(js: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    """Seeds' curves on one iteration grid: shared grid as is, else interpolated onto the union
    of their iterations within the range they all cover."""
    its = [np.asarray(j["curve"]["iterations"], dtype=float) for j in js]
    rs = [np.asarray(j["curve"]["reward"], dtype=float) for j in js]
    its_rs = [(i[: len(r)], r[: len(i)]) for i, r in zip(its, rs)]
    if all(len(i) == len(its_rs[0][0]) and np.allclose(i, its_rs[0][0]) for i, _ in its_rs):
        return its_rs[0][0], np.stack([r for _, r in its_rs])
    lo = max(i.min() for i, _ in its_rs)
    hi = min(i.max() for i, _ in its_rs)
    grid = np.unique(np.concatenate([i for i, _ in its_rs]))
    grid = grid[(grid >= lo) & (grid <= hi)]
    if len(grid) == 0:
        grid = its_rs[0][0]
    return grid, np.stack([np.interp(grid, i, r) for i, r in its_rs])


def plot_learning_curves(run_dir_or_jobs, methods: Sequence[str] | None = None, K: int | None = None,
                         labels: Mapping[str, str] | None = None, smooth: int = 1, ax=None) -> Figure:
    """Meta-testing learning curves (the paper's Figure 3): reward vs iteration, one curve per
    method, the mean across seeds with a 95% confidence band (Student t over seeds).

    ``run_dir_or_jobs``: a runner output directory (``DIR/jobs/*.json``) or a list of job dicts.
    ``methods`` selects and orders the methods; ``labels`` renames them. Methods are grouped by
    name without a K suffix (``"ULTRA (K=4)"`` counts as ``"ULTRA"`` at K=4); for a method also
    run in the K sweep the jobs without a K are drawn, or, if all have one, those at ``K``
    (default 7, else the most common K).
    ``smooth`` > 1 applies a trailing moving average of that many points to each seed first.
    """
    jobs = load_jobs(run_dir_or_jobs) if isinstance(run_dir_or_jobs, (str, Path)) else list(run_dir_or_jobs)
    groups = _jobs_for_curves(jobs, K)
    order = [m for m in (methods or _method_order(groups)) if m in groups]
    if not order:
        raise ValueError("plot_learning_curves: no job has a curve")
    if ax is None:
        fig = _new_figure(6.4, 4.0)
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    cmap = colormaps["tab10"]
    for i, m in enumerate(order):
        x, ys = _align_curves(groups[m])
        if smooth > 1:
            kern = np.ones(smooth)
            ys = np.stack([np.convolve(y, kern, mode="full")[: len(y)] / np.minimum(np.arange(1, len(y) + 1), smooth)
                           for y in ys])
        mean, half, n = mean_ci95(ys)
        col = cmap(i % 10)
        lab = (labels or {}).get(m, m) + f" (n={n})"
        ax.plot(x, mean, color=col, lw=2.0, label=lab, gid="curve")
        if n > 1:
            ax.fill_between(x, mean - half, mean + half, color=col, alpha=0.18, lw=0, gid="band")
    ax.set_xlabel("meta-testing iteration", fontsize=9)
    ax.set_ylabel("reward (mean over evaluation tasks)", fontsize=9)
    ax.set_title("Learning curves: mean ± 95% CI across seeds", fontsize=10)
    ax.grid(alpha=0.3)
    ax.tick_params(labelsize=8)
    ax.legend(fontsize=8, loc="best")
    return fig


def plot_k_sweep(run_dir_or_jobs, methods: Sequence[str] | None = None, percent: bool | None = None,
                 labels: Mapping[str, str] | None = None) -> Figure:
    """Success and SPL vs the number of sub-policies K (the paper's Figure 5), mean ± 95% CI.

    Uses the jobs that record ``K`` (``job["K"]`` or ``config["K"]``); a method is drawn when it
    has at least two K values. Solid lines: all episodes; dashed: episodes with L >= 5.
    Metrics recorded as fractions (all <= 1) are shown as percentages (``percent``, default on
    when the values are fractions or already look like percentages, i.e. <= 100).
    """
    jobs = load_jobs(run_dir_or_jobs) if isinstance(run_dir_or_jobs, (str, Path)) else list(run_dir_or_jobs)
    table: dict[str, dict[int, list[dict]]] = defaultdict(lambda: defaultdict(list))
    for j in jobs:
        k = _job_K(j)
        if k is not None and isinstance(j.get("metrics"), Mapping):
            table[_base(j)][k].append(j["metrics"])
    order = [m for m in (methods or _method_order(table)) if m in table and len(table[m]) >= 2]
    if not order:
        raise ValueError("plot_k_sweep: no method has results at two or more values of K")
    vals = [float(v) for m in order for ms in table[m].values() for mt in ms for v in mt.values()
            if isinstance(v, (int, float))]
    fractions = bool(vals) and max(vals) <= 1.0
    if percent is None:
        percent = fractions or max(vals) <= 100.0
    scale = 100.0 if (percent and fractions) else 1.0
    fig = _new_figure(9.0, 3.8)
    axes = [fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)]
    cmap = colormaps["tab10"]
    panels = (("Success", "success_all", "success_l5"), ("SPL", "spl_all", "spl_l5"))
    for ax, (title, key_all, key_l5) in zip(axes, panels):
        for i, m in enumerate(order):
            ks = sorted(table[m])
            col = cmap(i % 10)
            for key, ls, suffix, mk in ((key_all, "-", "all", "o"), (key_l5, "--", "L≥5", "s")):
                pts = [(k, [mt[key] * scale for mt in table[m][k] if mt.get(key) is not None]) for k in ks]
                pts = [(k, v) for k, v in pts if v]
                if not pts:
                    continue
                x = np.array([k for k, _ in pts], dtype=float)
                stats = [mean_ci95(v) for _, v in pts]
                y = np.array([float(s[0]) for s in stats])
                e = np.array([float(s[1]) for s in stats])
                lab = f"{(labels or {}).get(m, m)} — {suffix}" if len(order) > 1 else suffix
                ax.errorbar(x, y, yerr=e, color=col, ls=ls, marker=mk, ms=5, capsize=3, lw=1.6, label=lab,
                            gid=f"ksweep:{key}")
        ax.set_xlabel("number of sub-policies K", fontsize=9)
        ax.set_ylabel(f"{title} (%)" if percent else title, fontsize=9)
        ax.set_title(title, fontsize=10)
        ax.xaxis.get_major_locator().set_params(integer=True)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=8)
        ax.legend(fontsize=7)
    fig.suptitle("Number of sub-policies (mean ± 95% CI across seeds)", fontsize=11)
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
