"""What every figure module of ``viz`` shares: the colours, pose and record helpers, and the
pyplot-free :class:`NotebookFigure` with :func:`save_figure`.

The figures are split by concern: :mod:`.loaders` (records, tasks and jobs from files),
:mod:`.scene_drawing` (the top-down scene, trajectories, the curriculum, the egocentric strip),
:mod:`.subpolicies` (Figure 4 and the sub-policy statistics) and :mod:`.plots` (Figures 3 and 5);
statistics come from :mod:`ultra_lite.stats`. Every ``plot_*`` function returns a
:class:`NotebookFigure` built without pyplot (a notebook shows it exactly once, as the cell's
value, and it is safe from threads). Artists that carry data have a ``gid`` (``"trajectory"``,
``"task"``, ``"curve"``, ...) so tests and notebooks can find them.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure

from ultra_lite.world.lattice import Action, LatticePose, from_lattice
from ultra_lite.world.scene import Scene, load_scene

ACTION_NAMES = tuple(a.name for a in Action)

# Colour-blind-safe colours (Okabe & Ito 2008, "Color Universal Design"): sub-policies 0..6 take
# the palette's seven hues (K = 7 is the kit's main setting), 7..9 three of Paul Tol's "muted"
# hues, and past 10 the list cycles. Starts (black), ends (white, outlined) and a path no
# sub-policy chose (option -1: a flat policy, the master's Done, a shortest-path walk; dark grey)
# are achromatic, so no marker shares a sub-policy's hue; the viewer draws generator tasks in a
# grey ramp (``viewer.TASK_LIGHT``/``TASK_DARK``), lighter and thinner than any trajectory.
SUBPOLICY_COLORS = (
    "#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00", "#F0E442",
    "#332288", "#882255", "#999933",
)  # fmt: skip
NO_OPTION_COLOR = "#505050"

FLOOR_COLORS = {
    "kitchen": "#f3ecdc",
    "living_room": "#efe6d8",
    "bedroom": "#eae4f0",
    "bathroom": "#e3eef2",
}
WALL_COLOR = "#2b2b2b"
TARGET_COLOR = "#ffc400"
START_COLOR = "#000000"
END_COLOR = "#FFFFFF"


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
