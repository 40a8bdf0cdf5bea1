"""The top-down map: a pure-numpy raster of a scene (the envs' ``render_mode="rgb_array"``).

``draw_topdown(scene, size=256, pose=None, path=None, options=None, highlight=None)`` returns a
uint8 ``(size, size, 3)`` image, north (+y) up, east (+x) right:

* floors in their room category's colour (the camera's palettes, lightened) with faint lines on the
  0.25 m lattice when cells are at least 6 px wide, the outside dark;
* furniture boxes and objects in their scene colours; objects with a dark outline;
* walls as thick dark lines;
* ``highlight``: object ids (any iterable of str) drawn with a gold ring (e.g. the target's instances);
* ``path``: a polyline through the poses' positions, each step coloured by ``options`` (an option /
  sub-policy index per step, colour ``OPTION_COLORS[k % len(OPTION_COLORS)]``) or blue without;
* ``pose``: the agent as a disc (radius 0.2 m) with a heading tick and a faint 90-degree view wedge
  reaching the visibility distance (1.5 m).

Coordinates: :func:`world_to_pixel` gives the :class:`WorldToPixel` transform used for everything:
continuous pixel coordinates ``(col, row)`` where pixel ``(r, c)`` covers ``[c, c+1) x [r, r+1)``.
Shapes are antialiased by their signed distance to the pixel centres.

``path`` accepts a list of :class:`~ultra_lite.world.lattice.LatticePose`, a list of ``(x, y)`` or
``(x, y, heading, horizon)`` tuples in metres, a float ``(N, 2 or 4)`` array in metres, or an
integer ``(N, 4)`` array of lattice poses ``(i, j, h, v)``. ``options`` has one entry per step
(``len(path) - 1``) or one per pose (the last is then unused).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ..world.lattice import GRID, VISIBILITY_DISTANCE, LatticePose
from ..world.scene import Scene, point_in_polygon
from .camera import DEFAULT_PALETTE, PALETTES

__all__ = ["draw_topdown", "world_to_pixel", "WorldToPixel", "OPTION_COLORS", "AGENT_RADIUS"]

AGENT_RADIUS = 0.2

OPTION_COLORS: tuple[tuple[int, int, int], ...] = (
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
)
"""Fixed palette for option / sub-policy indices (matplotlib's tab10), index k -> k % 10."""

_BACKGROUND = (38, 40, 46)
_WALL = (30, 30, 34)
_OUTLINE = (25, 25, 25)
_HIGHLIGHT = (255, 200, 0)
_PATH = (30, 110, 230)
_AGENT = (230, 60, 40)


@dataclass(frozen=True)
class WorldToPixel:
    """World metres -> continuous pixel coordinates.

    ``col = (x - x0) * scale``, ``row = (y0 - y) * scale``.
    """

    scale: float
    """Pixels per metre."""
    x0: float
    y0: float
    size: int

    def __call__(self, x, y):
        x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
        return (x - self.x0) * self.scale, (self.y0 - y) * self.scale

    def inverse(self, col, row):
        """Continuous pixel coordinates -> world metres (pixel centres are at ``c + 0.5, r + 0.5``)."""
        col, row = np.asarray(col, dtype=np.float64), np.asarray(row, dtype=np.float64)
        return self.x0 + col / self.scale, self.y0 - row / self.scale

    def pixel(self, x, y) -> tuple[int, int]:
        """The ``(row, col)`` integer pixel containing world point ``(x, y)``."""
        c, r = self(x, y)
        return int(math.floor(float(r))), int(math.floor(float(c)))


def world_to_pixel(scene: Scene, size: int = 256, margin: float = 0.04) -> WorldToPixel:
    """The transform that fits ``scene.bounds()`` (plus ``margin`` of the image on each side) in a
    ``size x size`` image, centred, aspect kept."""
    size = _check_size(size)
    xmin, ymin, xmax, ymax = scene.bounds()
    w, h = max(xmax - xmin, 1e-6), max(ymax - ymin, 1e-6)
    usable = size * (1 - 2 * margin)
    scale = usable / max(w, h)
    x0 = (xmin + xmax) / 2 - size / (2 * scale)
    y0 = (ymin + ymax) / 2 + size / (2 * scale)
    return WorldToPixel(scale, x0, y0, size)


def _check_size(size) -> int:
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or not 16 <= int(size) <= 4096:
        raise ValueError(f"draw_topdown: size={size!r} must be an integer between 16 and 4096")
    return int(size)


class _Canvas:
    def __init__(self, size: int, color):
        self.size = size
        self.img = np.empty((size, size, 3), dtype=np.float32)
        self.img[:] = color
        c = np.arange(size, dtype=np.float32) + 0.5
        self.cc, self.rr = c[None, :], c[:, None]

    def window(self, c0, r0, c1, r1):
        """Slices of the pixel window covering [c0, c1] x [r0, r1] (may be empty)."""
        s = self.size
        a, b = max(0, int(math.floor(c0)) - 1), min(s, int(math.ceil(c1)) + 2)
        c, d = max(0, int(math.floor(r0)) - 1), min(s, int(math.ceil(r1)) + 2)
        return slice(c, d), slice(a, b)

    def blend(self, win, alpha, color):
        if alpha.size == 0:
            return
        a = alpha[..., None].astype(np.float32)
        region = self.img[win]
        region += a * (np.asarray(color, dtype=np.float32) - region)

    def rect(self, c0, r0, c1, r1, color, grow=0.0, alpha=1.0):
        """Fill an axis-aligned rectangle given in pixel coordinates (grown by ``grow`` px)."""
        c0, r0, c1, r1 = min(c0, c1) - grow, min(r0, r1) - grow, max(c0, c1) + grow, max(r0, r1) + grow
        win = self.window(c0, r0, c1, r1)
        cc, rr = self.cc[:, win[1]], self.rr[win[0], :]
        dx = np.maximum(c0 - cc, cc - c1)
        dy = np.maximum(r0 - rr, rr - r1)
        d = np.maximum(dx, dy)  # signed distance (Chebyshev inside, good enough for AA)
        self.blend(win, alpha * np.clip(0.5 - d, 0, 1), color)

    def ring_rect(self, c0, r0, c1, r1, color, gap, width):
        c0, r0, c1, r1 = min(c0, c1), min(r0, r1), max(c0, c1), max(r0, r1)
        g = gap + width
        win = self.window(c0 - g, r0 - g, c1 + g, r1 + g)
        cc, rr = self.cc[:, win[1]], self.rr[win[0], :]
        dx = np.maximum(np.maximum(c0 - cc, cc - c1), 0)
        dy = np.maximum(np.maximum(r0 - rr, rr - r1), 0)
        d = np.hypot(dx, dy)  # outside distance to the rectangle
        mid = gap + width / 2
        self.blend(win, np.clip(width / 2 + 0.5 - np.abs(d - mid), 0, 1), color)

    def segment(self, a, b, color, width, alpha=1.0):
        (ac, ar), (bc, br) = a, b
        hw = width / 2
        win = self.window(min(ac, bc) - hw, min(ar, br) - hw, max(ac, bc) + hw, max(ar, br) + hw)
        cc, rr = self.cc[:, win[1]], self.rr[win[0], :]
        ec, er = bc - ac, br - ar
        ll = ec * ec + er * er
        if ll < 1e-12:
            d = np.hypot(cc - ac, rr - ar)
        else:
            s = np.clip(((cc - ac) * ec + (rr - ar) * er) / ll, 0, 1)
            d = np.hypot(cc - (ac + s * ec), rr - (ar + s * er))
        self.blend(win, alpha * np.clip(hw + 0.5 - d, 0, 1), color)

    def disc(self, c, r, radius, color, alpha=1.0):
        win = self.window(c - radius, r - radius, c + radius, r + radius)
        cc, rr = self.cc[:, win[1]], self.rr[win[0], :]
        d = np.hypot(cc - c, rr - r)
        self.blend(win, alpha * np.clip(radius + 0.5 - d, 0, 1), color)

    def wedge(self, c, r, radius, angle, half, color, alpha):
        """A circular sector (angle in image convention: radians CCW from +col with rows up)."""
        win = self.window(c - radius, r - radius, c + radius, r + radius)
        cc, rr = self.cc[:, win[1]], self.rr[win[0], :]
        vx, vy = cc - c, r - rr
        dist = np.hypot(vx, vy)
        ang = np.abs((np.arctan2(vy, vx) - angle + math.pi) % (2 * math.pi) - math.pi)
        inside = np.clip(radius + 0.5 - dist, 0, 1) * (ang <= half)
        self.blend(win, alpha * inside, color)


def _lighten(rgb, k=0.25):
    return tuple(int(round(c + (255 - c) * k)) for c in rgb)


def _darken(rgb, k=0.45):
    return tuple(int(round(c * (1 - k))) for c in rgb)


def _path_xy(path) -> np.ndarray:
    """Path in any accepted form -> (N, 2) float metres."""
    if path is None:
        return np.zeros((0, 2))
    if isinstance(path, np.ndarray):
        if path.ndim != 2 or path.shape[1] not in (2, 4):
            raise ValueError(f"draw_topdown: path array must be (N, 2) or (N, 4), got shape {path.shape}")
        if np.issubdtype(path.dtype, np.integer):
            if path.shape[1] != 4:
                raise ValueError(
                    "draw_topdown: an integer path array must be lattice poses (N, 4) (i, j, h, v)"
                )
            return path[:, :2].astype(np.float64) * GRID
        return path[:, :2].astype(np.float64)
    pts = []
    for k, p in enumerate(path):
        if isinstance(p, LatticePose):
            pts.append((p.i * GRID, p.j * GRID))
            continue
        try:
            x, y = float(p[0]), float(p[1])
        except (TypeError, ValueError, IndexError):
            raise ValueError(
                f"draw_topdown: path[{k}]={p!r} is not a LatticePose nor an (x, y, ...) tuple"
            ) from None
        pts.append((x, y))
    return np.array(pts, dtype=np.float64).reshape(-1, 2)


def _pose_xyh(pose) -> tuple[float, float, float]:
    """(x, y, heading radians) of a LatticePose or an (x, y, heading[, horizon]) tuple in metres/degrees."""
    if isinstance(pose, LatticePose):
        return pose.i * GRID, pose.j * GRID, pose.h * math.pi / 4
    try:
        x, y, hd = float(pose[0]), float(pose[1]), float(pose[2])
    except (TypeError, ValueError, IndexError):
        raise ValueError(
            f"draw_topdown: pose={pose!r} is not a LatticePose nor an (x, y, heading, horizon) tuple"
        ) from None
    return x, y, math.radians(hd)


def _static_layer(scene: Scene, size: int) -> np.ndarray:
    """Floors, lattice lines, furniture, objects and walls as float32 (size, size, 3)."""
    tf = world_to_pixel(scene, size)
    cv = _Canvas(size, _BACKGROUND)
    sc = tf.scale
    # floors (pixel-centre membership; the walls cover the boundaries)
    X, Y = tf.inverse(cv.cc, cv.rr)
    X, Y = np.broadcast_to(X, (size, size)), np.broadcast_to(Y, (size, size))
    floor_any = np.zeros((size, size), dtype=bool)
    for room in scene.rooms:
        pal = PALETTES.get(room.category, DEFAULT_PALETTE)
        tone = _lighten(tuple((a + b) // 2 for a, b in zip(*pal.floor, strict=True)), 0.3)
        m = point_in_polygon(X, Y, room.outline) & ~floor_any
        cv.img[m] = tone
        floor_any |= m
    if GRID * sc >= 6:
        gx = np.abs(((X / GRID) + 0.5) % 1 - 0.5) * GRID * sc
        gy = np.abs(((Y / GRID) + 0.5) % 1 - 0.5) * GRID * sc
        line = np.clip(1.0 - np.minimum(gx, gy), 0, 1) * floor_any
        cv.blend((slice(None), slice(None)), 0.10 * line, (0, 0, 0))

    # furniture, then objects (floor objects first, then those on furniture)
    for b in scene.furniture:
        x0, y0, x1, y1 = b.bounds
        c0, r0 = tf(x0, y1)
        c1, r1 = tf(x1, y0)
        cv.rect(c0, r0, c1, r1, _darken(b.color, 0.35))
        inset = max(1.0, 0.03 * sc)
        cv.rect(c0 + inset, r0 + inset, c1 - inset, r1 - inset, b.color)
    objs = sorted(scene.objects, key=lambda o: o.on is not None)
    outline = max(1.0, 0.02 * sc)
    for o in objs:
        x0, y0, x1, y1 = o.bounds
        c0, r0 = tf(x0, y1)
        c1, r1 = tf(x1, y0)
        cv.rect(c0, r0, c1, r1, _OUTLINE, grow=outline)
        cv.rect(c0, r0, c1, r1, o.color)

    # walls
    ww = max(2.0, 0.07 * sc)
    for (ax, ay), (bx, by) in scene.walls:
        cv.segment(tf(ax, ay), tf(bx, by), _WALL, ww)

    return cv.img


@functools.lru_cache(maxsize=16)
def _static_layer_cached(scene: Scene, size: int) -> np.ndarray:
    img = _static_layer(scene, size)
    img.setflags(write=False)
    return img


def draw_topdown(
    scene: Scene, size: int = 256, pose=None, path=None, options=None, highlight=None
) -> np.ndarray:
    """Draw the scene from above -> uint8 ``(size, size, 3)``; see the module docstring."""
    size = _check_size(size)
    tf = world_to_pixel(scene, size)
    cv = _Canvas(size, _BACKGROUND)
    sc = tf.scale
    try:  # the static layer is cached per (scene, size) up to 512 px (at most 16 of them)
        cv.img[...] = _static_layer_cached(scene, size) if size <= 512 else _static_layer(scene, size)
    except TypeError:  # a scene built with lists is not hashable: draw it every time
        cv.img[...] = _static_layer(scene, size)

    # highlighted objects
    if highlight is not None:
        if isinstance(highlight, str):
            highlight = {highlight}
        ids = set(highlight)
        known = {o.id for o in scene.objects} | {f.id for f in scene.furniture}
        unknown = sorted(ids - known)
        if unknown:
            raise ValueError(
                f"draw_topdown: highlight id {unknown[0]!r} is not an object of scene {scene.id!r}"
            )
        for o in list(scene.objects) + list(scene.furniture):
            if o.id in ids:
                x0, y0, x1, y1 = o.bounds
                c0, r0 = tf(x0, y1)
                c1, r1 = tf(x1, y0)
                cv.ring_rect(c0, r0, c1, r1, _HIGHLIGHT, gap=max(1.5, 0.04 * sc), width=max(2.0, 0.04 * sc))

    # path
    pts = _path_xy(path)
    if len(pts):
        cols, rows = tf(pts[:, 0], pts[:, 1])
        pw = max(2.0, 0.045 * sc)
        opts = None
        if options is not None:
            opts = [int(o) for o in options]
            if len(opts) not in (len(pts) - 1, len(pts)) and len(pts) > 1:
                raise ValueError(
                    f"draw_topdown: options has {len(opts)} entries; expected {len(pts) - 1} (one per step) "
                    f"or {len(pts)} (one per pose)"
                )
        for k in range(len(pts) - 1):
            color = OPTION_COLORS[opts[k] % len(OPTION_COLORS)] if opts else _PATH
            cv.segment((cols[k], rows[k]), (cols[k + 1], rows[k + 1]), color, pw)
        for k in range(len(pts)):
            color = OPTION_COLORS[opts[min(k, len(opts) - 1)] % len(OPTION_COLORS)] if opts else _PATH
            cv.disc(cols[k], rows[k], pw * 0.9, _darken(color, 0.3))
        cv.disc(cols[0], rows[0], pw * 1.6, (255, 255, 255))
        cv.disc(
            cols[0], rows[0], pw * 1.1, _PATH if not opts else OPTION_COLORS[opts[0] % len(OPTION_COLORS)]
        )

    # agent
    if pose is not None:
        x, y, th = _pose_xyh(pose)
        c, r = tf(x, y)
        rad = AGENT_RADIUS * sc
        cv.wedge(c, r, VISIBILITY_DISTANCE * sc, th, math.pi / 4, (255, 255, 210), 0.35)
        cv.disc(c, r, rad + max(1.0, 0.02 * sc), (255, 255, 255))
        cv.disc(c, r, rad, _AGENT)
        tip = (c + math.cos(th) * rad * 1.6, r - math.sin(th) * rad * 1.6)
        cv.segment((c, r), tip, (255, 255, 255), max(2.0, 0.05 * sc))

    return np.clip(cv.img + 0.5, 0, 255).astype(np.uint8)
