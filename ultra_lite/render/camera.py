"""The raster camera: an egocentric pinhole camera ray cast against a 2.5D scene, in numpy.

Wolfenstein/Doom style: one ray per image column is cast in the floor plane against every wall
segment and every furniture/object box; each surface hit is a vertical slab with a base and a top
height that is projected onto the column. Pitch (the lattice *horizon*) is a vertical shear of the
image ("y-shearing"): the horizon line moves, verticals stay vertical.

Projection (exact, used by the tests)
-------------------------------------
Image ``W x H`` pixels, pixel ``(row r, column c)`` covers ``[r, r+1) x [c, c+1)``; its centre is
``(r + 0.5, c + 0.5)``. With the horizontal field of view ``fov``::

    f   = (W / 2) / tan(fov / 2)                focal length in pixels (square pixels)
    cx  = W / 2,  cy = H / 2
    u_c = (c + 0.5 - cx) / f                     column c's offset on the image plane
    ray_c = forward + u_c * right                forward = (cos th, sin th), right = (sin th, -cos th)

so the column-0 ray looks to the agent's left. A ray ``p + t * ray_c`` hits a surface at parameter
``t``, which *is* the perpendicular (fish-eye corrected) distance: the hit's depth along the
forward axis. A point at height ``z`` (metres) and perpendicular distance ``d`` projects to the
continuous row::

    y(z, d) = cy - f * (z - CAMERA_HEIGHT) / d - f * tan(horizon)

``horizon`` in degrees, positive = looking down (AI2-THOR's sign), so LookDown (+30) moves the
whole picture, and the horizon line ``y = cy - f tan(horizon)``, *up* by ``f * tan 30`` rows: the
agent sees more floor. A surface spanning heights ``[z0, z1]`` at distance ``d`` covers the rows
whose centre lies in ``[y(z1, d), y(z0, d))``, i.e. rows ``ceil(y(z1, d) - 0.5) ..
ceil(y(z0, d) - 0.5) - 1``. A floor pixel at row r lies at distance
``d = f * CAMERA_HEIGHT / (r + 0.5 - cy + f tan(horizon))``, a ceiling pixel at
``d = f * (wall_height - CAMERA_HEIGHT) / (cy - f tan(horizon) - r - 0.5)``.

Example: 64x64, fov 90 deg -> f = 32; a wall 2 m ahead, wall height 2.5, horizon 0 covers rows
16..55 (``y`` from 32 - 32 * 1.0 / 2 = 16 to 32 + 32 * 1.5 / 2 = 56): 40 rows.

Visibility
----------
Walls run from the floor to ``scene.wall_height`` (= the ceiling), so the nearest wall along a
column hides everything behind it. Every box is hit by a column ray at most twice (slab method):
the *near* face at ``t_in`` and the *far* face at ``t_out``; where the far face shows above the near
face's top (or below its bottom) it is exactly the box's top (bottom) surface, and is drawn a little
lighter. All box faces in front of the nearest wall are sorted by distance and painted far to near
over the background (ceiling, wall, baseboard, floor), so low boxes let you see what is behind them
above their tops, and objects on furniture show above the furniture. Nothing is capped: every hit
in front of the wall is drawn.

Looks: per-room-category palettes (:data:`PALETTES`: floor tones, tile size, wall, baseboard and
ceiling colours); a floor checker computed from the floor hit's world coordinates and vertical wall
stripes from the hit's coordinate along the wall, both fading with distance to avoid aliasing; a
baseboard; faces with an x-normal lit brighter than y-normal faces; box tops lighter and box
vertical edges darkened; distance shading ``shade(d) = clip(1.05 - 0.08 d, 0.4, 1)``. Box and
object colours come from the scene file. In an apartment, floor and wall colours follow the room
(``scene.rooms``) the surface belongs to.

Depth (``render_depth`` or ``Camera(depth=True)``): ``(H, W)`` float32 metres, the perpendicular
distance of each pixel's surface (the same ``t`` as above; floor/ceiling pixels by the row formulas;
box tops by the top plane). Not along the pitched optical axis.

Speed: everything is float32 and vectorized over a batch of poses (``render_batch``); the batch is
internally processed in chunks of :data:`CHUNK` poses, ordered by horizon.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..world.lattice import (
    CAMERA_HEIGHT,
    FOV_DEG,
    GRID,
    HORIZONS_DEG,
    NUM_HEADINGS,
    LatticePose,
    to_lattice,
)
from ..world.scene import Scene

__all__ = [
    "Camera",
    "Palette",
    "PALETTES",
    "DEFAULT_PALETTE",
    "MIN_SIZE",
    "MAX_SIZE",
    "CHUNK",
    "shade",
]

MIN_SIZE = 32
MAX_SIZE = 128
CHUNK = 128
"""Poses rendered together in one vectorized pass (keeps the working set in cache)."""

_BIG = np.float32(100.0)
"""Distance used for a column that hits no wall (an open side of the scene)."""
_EPS = np.float32(1e-4)
_WALL_TOL = np.float32(0.02)
"""A box face up to this far behind the nearest wall is still drawn (boxes flush to a wall)."""
_BASEBOARD = 0.08
_ROOM_CELL = 0.05


@dataclass(frozen=True)
class Palette:
    """Colours of one room category (0-255 RGB)."""

    floor: tuple[tuple[int, int, int], tuple[int, int, int]]
    """The two checker tones."""
    tile: float
    """Checker tile size in metres (not a multiple of the 0.25 m grid, so a step changes the view)."""
    wall: tuple[int, int, int]
    trim: tuple[int, int, int]
    """Baseboard colour."""
    ceiling: tuple[int, int, int]


PALETTES: dict[str, Palette] = {
    "kitchen": Palette(((214, 206, 190), (150, 142, 130)), 0.4, (226, 206, 150), (112, 92, 70), (240, 237, 226)),
    "living_room": Palette(((166, 116, 74), (128, 86, 54)), 0.3, (164, 186, 150), (84, 64, 46), (236, 232, 220)),
    "bedroom": Palette(((140, 134, 170), (112, 106, 144)), 0.6, (212, 176, 184), (104, 84, 104), (240, 234, 236)),
    "bathroom": Palette(((228, 234, 238), (140, 164, 178)), 0.3, (146, 200, 210), (80, 112, 124), (244, 246, 246)),
}
DEFAULT_PALETTE = Palette(((190, 190, 190), (150, 150, 150)), 0.4, (200, 200, 200), (100, 100, 100), (236, 236, 236))

_SIDE_X = 1.0
"""Brightness of faces whose normal points along x ..."""
_SIDE_Y = 0.8
"""... and along y (the classic ray-caster trick that makes corners readable)."""
_TOP = 1.15
_BOTTOM = 0.7
_EDGE = 0.6


def shade(d):
    """Distance shading factor (float32 array or scalar)."""
    return np.clip(np.float32(1.05) - np.float32(0.08) * d, np.float32(0.4), np.float32(1.0))


def _pack(rgb: np.ndarray) -> np.ndarray:
    """Float RGB (..., 3) in 0..255 -> little-endian uint32 R | G << 8 | B << 16 | 255 << 24."""
    c = np.clip(rgb + 0.5, 0, 255).astype(np.uint32)
    return (c[..., 0] | (c[..., 1] << 8) | (c[..., 2] << 16) | np.uint32(0xFF000000)).astype("<u4")


def _check_size(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"Camera: {name}={value!r} must be an integer between {MIN_SIZE} and {MAX_SIZE}")
    if not MIN_SIZE <= int(value) <= MAX_SIZE:
        raise ValueError(f"Camera: {name}={value!r} is outside {MIN_SIZE}..{MAX_SIZE}")
    return int(value)


class Camera:
    """Egocentric RGB (and optional depth) camera for one scene; see the module docstring.

    ``Camera(scene, width=64, height=64, fov_deg=FOV_DEG, depth=False)``. With ``depth=True``
    :meth:`render` and :meth:`render_batch` return ``(rgb, depth)``.
    """

    def __init__(self, scene: Scene, width: int = 64, height: int = 64, fov_deg: float = FOV_DEG,
                 depth: bool = False):
        self.width = W = _check_size("width", width)
        self.height = H = _check_size("height", height)
        if isinstance(fov_deg, bool) or not isinstance(fov_deg, (int, float)) or not 10 <= fov_deg <= 150:
            raise ValueError(f"Camera: fov_deg={fov_deg!r} must be a number between 10 and 150")
        self.scene = scene
        self.fov_deg = float(fov_deg)
        self.depth = bool(depth)
        f32 = np.float32
        self.f = f = (W / 2) / math.tan(math.radians(fov_deg) / 2)
        self.cx, self.cy = W / 2, H / 2
        self.camera_height = CAMERA_HEIGHT
        self.wall_height = float(scene.wall_height)

        # ---- ray directions per heading index and column
        u = (np.arange(W) + 0.5 - W / 2) / f
        th = np.arange(NUM_HEADINGS) * (math.pi / 4)
        cos, sin = np.cos(th)[:, None], np.sin(th)[:, None]
        cos[np.abs(cos) < 1e-12] = 0.0
        sin[np.abs(sin) < 1e-12] = 0.0
        dirx, diry = cos + u * sin, sin - u * cos
        self._dirx, self._diry = dirx.astype(f32), diry.astype(f32)
        tiny = 1e-12
        self._invdx = (1.0 / np.where(np.abs(dirx) < tiny, tiny, dirx)).astype(f32)
        self._invdy = (1.0 / np.where(np.abs(diry) < tiny, tiny, diry)).astype(f32)
        self._dirlen = np.hypot(dirx, diry).astype(f32)

        # ---- per-horizon vertical shift (rows): y = cy - f (z - h) / d - shift[v]
        self._shift = np.array([f * math.tan(math.radians(hd)) for hd in HORIZONS_DEG], dtype=np.float64)
        self._rows = np.arange(H, dtype=np.uint8)[None, :, None]

        # ---- walls
        walls = np.array(scene.walls, dtype=np.float64).reshape(-1, 2, 2)
        self._wax, self._way = walls[:, 0, 0].astype(f32), walls[:, 0, 1].astype(f32)
        ex, ey = walls[:, 1, 0] - walls[:, 0, 0], walls[:, 1, 1] - walls[:, 0, 1]
        self._wex, self._wey = ex.astype(f32), ey.astype(f32)
        wl = np.hypot(ex, ey)
        self._wux, self._wuy = (ex / wl).astype(f32), (ey / wl).astype(f32)
        # a wall along y has an x normal: brighter
        self._wside = (_SIDE_Y + (_SIDE_X - _SIDE_Y) * np.abs(ey / wl)).astype(f32)

        # ---- boxes (furniture then objects)
        boxes = list(scene.furniture) + list(scene.objects)
        self.boxes = boxes
        nb = len(boxes)
        bb = np.array([b.bounds for b in boxes], dtype=np.float64).reshape(nb, 4)
        self._bx0, self._by0, self._bx1, self._by1 = (bb[:, k].astype(f32) for k in range(4))
        self._bzb = np.array([b.z[0] for b in boxes], dtype=f32)
        self._bzt = np.array([b.z[1] for b in boxes], dtype=f32)
        self._bcol = np.array([b.color for b in boxes], dtype=f32).reshape(nb, 3)
        self._bbits = max(1, int(math.ceil(math.log2(max(2 * nb, 2)))))

        # ---- rooms and palettes
        self._palettes = [PALETTES.get(r.category, DEFAULT_PALETTE) for r in scene.rooms] or [DEFAULT_PALETTE]
        self._multi = len(scene.rooms) > 1
        if self._multi:
            self._tile = 0.4
            self._build_room_grid()
            ceiling = np.mean([p.ceiling for p in self._palettes], axis=0)
        else:
            self._tile = self._palettes[0].tile
            ceiling = np.array(self._palettes[0].ceiling, dtype=np.float64)
        self._wall_rgb = np.array([p.wall for p in self._palettes], dtype=f32)
        self._trim_rgb = np.array([p.trim for p in self._palettes], dtype=f32)
        self._build_floor_ceiling_tables(ceiling)

    # ------------------------------------------------------------------ precomputation
    def _build_room_grid(self):
        """Room index per 5 cm cell (for apartments); -1 outside every room -> room 0's palette."""
        x0, y0, x1, y1 = self.scene.bounds()
        nx = int(math.ceil((x1 - x0) / _ROOM_CELL)) + 1
        ny = int(math.ceil((y1 - y0) / _ROOM_CELL)) + 1
        gx = x0 + (np.arange(nx) + 0.5) * _ROOM_CELL
        gy = y0 + (np.arange(ny) + 0.5) * _ROOM_CELL
        grid = np.zeros((ny, nx), dtype=np.int32)
        X, Y = np.meshgrid(gx, gy)
        for k, room in reversed(list(enumerate(self.scene.rooms))):
            grid[_points_in_polygon(X, Y, room.outline)] = k
        self._room_grid = grid
        self._room_origin = (np.float32(x0), np.float32(y0))

    def _room_lookup(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        g = self._room_grid
        ix = np.clip(((x - self._room_origin[0]) * np.float32(1 / _ROOM_CELL)).astype(np.int32), 0, g.shape[1] - 1)
        iy = np.clip(((y - self._room_origin[1]) * np.float32(1 / _ROOM_CELL)).astype(np.int32), 0, g.shape[0] - 1)
        return g[iy, ix]

    def _build_floor_ceiling_tables(self, ceiling_rgb):
        H, f, h = self.height, self.f, self.camera_height
        r = np.arange(H) + 0.5
        nv = len(HORIZONS_DEG)
        fdist = np.full((nv, H), np.inf)
        cdist = np.full((nv, H), np.inf)
        for v in range(nv):
            off = r - self.cy + self._shift[v]
            with np.errstate(divide="ignore"):
                fdist[v] = np.where(off > 0, f * h / np.where(off > 0, off, 1), np.inf)
                coff = -off
                cdist[v] = np.where(coff > 0, f * (self.wall_height - h) / np.where(coff > 0, coff, 1), np.inf)
        fd = np.minimum(fdist, 1e3)
        # checker contrast fades as a pixel's floor footprint approaches the tile size
        footprint = np.maximum(fd * fd / (f * h), fd / f)
        contrast = np.clip(1.0 - (footprint / self._tile - 0.2) / 0.4, 0.0, 1.0)
        sh = shade(fd.astype(np.float32)).astype(np.float64)
        tab = np.zeros((len(self._palettes), nv, H, 2, 3))
        for k, p in enumerate(self._palettes):
            a, b = np.array(p.floor[0], float), np.array(p.floor[1], float)
            mean = (a + b) / 2
            for par, tone in enumerate((a, b)):
                tab[k, :, :, par] = sh[..., None] * (mean + contrast[..., None] * (tone - mean))
        self._floor_tab = _pack(tab).reshape(-1)
        self._floor_room_stride = nv * H * 2
        self._fdist = fdist.astype(np.float32)
        self._cdist = cdist.astype(np.float32)
        cd = np.minimum(cdist, 1e3).astype(np.float32)
        self._ceil_tab = _pack(shade(cd)[..., None].astype(np.float64) * np.asarray(ceiling_rgb, float))  # (nv, H)
        self._floor_row0 = [int(np.argmax(np.isfinite(fdist[v]))) if np.isfinite(fdist[v]).any() else H
                            for v in range(nv)]

    # ------------------------------------------------------------------ public API
    @property
    def shape(self) -> tuple[int, int, int]:
        return (self.height, self.width, 3)

    def render(self, pose, depth: bool | None = None):
        """Render one pose (a :class:`LatticePose` or ``(x, y, heading, horizon)``) -> uint8 (H, W, 3).

        With depth (argument, or the camera's ``depth`` flag) returns ``(rgb, depth)``.
        """
        p = to_lattice(pose)
        out = self.render_batch(np.array([tuple(p)], dtype=np.int64), depth=depth)
        if isinstance(out, tuple):
            return out[0][0], out[1][0]
        return out[0]

    def render_depth(self, pose) -> np.ndarray:
        """Depth of one pose: (H, W) float32 perpendicular distances in metres."""
        return self.render(pose, depth=True)[1]

    def render_depth_batch(self, poses) -> np.ndarray:
        return self.render_batch(poses, depth=True)[1]

    def render_batch(self, poses, depth: bool | None = None, out: np.ndarray | None = None):
        """Render lattice poses ``(N, 4)`` int ``(i, j, h, v)`` -> uint8 ``(N, H, W, 3)``.

        ``out``: optional preallocated uint8 (N, H, W, 3) array to write into. With depth (argument
        or flag) returns ``(rgb, depth)`` with depth float32 (N, H, W).
        """
        want_depth = self.depth if depth is None else bool(depth)
        poses = self._check_poses(poses)
        n = len(poses)
        H, W = self.height, self.width
        if out is None:
            out = np.empty((n, H, W, 3), dtype=np.uint8)
        elif out.shape != (n, H, W, 3) or out.dtype != np.uint8:
            raise ValueError(f"render_batch: out must be uint8 {(n, H, W, 3)}, got {out.dtype} {out.shape}")
        dep = np.empty((n, H, W), dtype=np.float32) if want_depth else None
        if n:
            order = np.argsort(poses[:, 3], kind="stable")
            sp = poses[order]
            identity = bool(np.all(np.diff(order) == 1))
            for s in range(0, n, CHUNK):
                idx = order[s:s + CHUNK]
                img, d = self._render_chunk(sp[s:s + CHUNK], want_depth)
                rgb = img.view(np.uint8).reshape(len(idx), H, W, 4)[..., :3]
                if n <= CHUNK and identity:
                    out[...] = rgb
                    if want_depth:
                        dep[...] = d
                else:
                    out[idx] = rgb
                    if want_depth:
                        dep[idx] = d
        return (out, dep) if want_depth else out

    def _check_poses(self, poses) -> np.ndarray:
        if isinstance(poses, LatticePose):
            poses = [tuple(poses)]
        arr = np.asarray(poses)
        if arr.ndim == 1 and arr.shape == (4,):
            arr = arr[None]
        if arr.ndim != 2 or arr.shape[1] != 4:
            raise ValueError(f"render_batch: poses must be an (N, 4) integer array (i, j, h, v), got shape {arr.shape}")
        if arr.size and not np.issubdtype(arr.dtype, np.integer):
            if not np.all(arr == np.round(arr)):
                raise ValueError("render_batch: poses must be integer lattice indices (i, j, h, v)")
        arr = arr.astype(np.int64)
        if arr.size:
            if arr[:, 2].min() < 0 or arr[:, 2].max() >= NUM_HEADINGS:
                bad = arr[(arr[:, 2] < 0) | (arr[:, 2] >= NUM_HEADINGS)][0]
                raise ValueError(f"render_batch: heading index h={bad[2]} (pose {tuple(bad)}) is outside 0..7")
            nv = len(HORIZONS_DEG)
            if arr[:, 3].min() < 0 or arr[:, 3].max() >= nv:
                bad = arr[(arr[:, 3] < 0) | (arr[:, 3] >= nv)][0]
                raise ValueError(f"render_batch: horizon index v={bad[3]} (pose {tuple(bad)}) is outside 0..{nv - 1}")
        return arr

    # ------------------------------------------------------------------ the ray caster
    def _render_chunk(self, poses: np.ndarray, want_depth: bool):
        f32 = np.float32
        N = len(poses)
        H, W = self.height, self.width
        f, cy, ch = f32(self.f), self.cy, f32(self.camera_height)
        px = (poses[:, 0] * GRID).astype(f32)
        py = (poses[:, 1] * GRID).astype(f32)
        hh, vv = poses[:, 2], poses[:, 3]
        dx, dy = self._dirx[hh], self._diry[hh]  # (N, W)
        c0 = (cy - self._shift[vv]).astype(f32)[:, None]  # (N, 1): horizon row
        rows = self._rows

        # ---- nearest wall per column
        apx = self._wax[None, :] - px[:, None]  # (N, S)
        apy = self._way[None, :] - py[:, None]
        tnum = (apx * self._wey - apy * self._wex)[:, None, :]
        dx3, dy3 = dx[:, :, None], dy[:, :, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / (dx3 * self._wey - dy3 * self._wex)  # (N, W, S)
            t = tnum * inv
            s = (apx[:, None, :] * dy3 - apy[:, None, :] * dx3) * inv
            ok = (t > _EPS) & (s >= f32(-1e-5)) & (s <= f32(1 + 1e-5))
        t = np.where(ok, t, _BIG)
        wi = np.argmin(t, axis=-1)  # (N, W)
        tw = np.take_along_axis(t, wi[..., None], axis=-1)[..., 0]  # (N, W)

        # wall colour per column
        hx, hy = px[:, None] + tw * dx, py[:, None] + tw * dy
        along = hx * self._wux[wi] + hy * self._wuy[wi]
        foot = tw * self._dirlen[hh] / f
        stripe_c = np.clip(f32(1.5) - foot * f32(6.0), 0, 1)  # fade stripes when a column spans > ~0.1 m
        stripe = f32(1.0) + f32(0.07) * stripe_c * np.where((along * f32(1 / 0.4)) % 1 < 0.5, f32(1), f32(-1))
        wfac = self._wside[wi] * shade(tw) * stripe
        if self._multi:
            back = tw - f32(0.05)
            room = self._room_lookup(px[:, None] + back * dx, py[:, None] + back * dy)
            wall_rgb, trim_rgb = self._wall_rgb[room], self._trim_rgb[room]
        else:
            wall_rgb, trim_rgb = self._wall_rgb[0], self._trim_rgb[0]
        wall_col = _pack(wall_rgb * wfac[..., None])  # (N, W)
        trim_col = _pack(trim_rgb * (self._wside[wi] * shade(tw))[..., None])
        fy = f / tw
        top_w = _row(c0 - (f32(self.wall_height) - ch) * fy, H)
        bot_w = _row(c0 + ch * fy, H)
        base_w = _row(c0 + (ch - f32(_BASEBOARD)) * fy, H)

        # ---- background: ceiling / wall / baseboard / floor
        ceil = self._ceil_tab[vv][:, :, None]  # (N, H, 1)
        img = np.where(rows < top_w[:, None, :], ceil, wall_col[:, None, :])
        np.copyto(img, trim_col[:, None, :], where=(rows - base_w[:, None, :]) < (bot_w - base_w)[:, None, :])
        dep = None
        if want_depth:
            dep = np.where(rows < top_w[:, None, :], self._cdist[vv][:, :, None], tw[:, None, :])
        self._draw_floor(img, dep, px, py, dx, dy, vv, bot_w)

        # ---- boxes
        if len(self.boxes):
            self._draw_boxes(img, dep, px, py, dx, dy, hh, vv, c0, tw)
        return img, dep

    def _draw_floor(self, img, dep, px, py, dx, dy, vv, bot_w):
        """Floor checker from the floor hit's world coordinates, per horizon group (vv is sorted)."""
        f32 = np.float32
        H = self.height
        N = len(vv)
        bounds = np.flatnonzero(np.diff(vv)) + 1
        starts = np.concatenate([[0], bounds]).astype(int)
        ends = np.concatenate([bounds, [N]]).astype(int)
        inv_tile = f32(1.0 / self._tile)
        off = f32(4096.0)
        for a, b in zip(starts, ends, strict=True):
            v = int(vv[a])
            r0 = self._floor_row0[v]
            if r0 >= H:
                continue
            d = self._fdist[v, r0:][None, :, None]  # (1, Hf, 1)
            sl = slice(a, b)
            if self._multi:
                x = d * dx[sl, None, :] + px[sl, None, None]
                y = d * dy[sl, None, :] + py[sl, None, None]
                ix = (x * inv_tile + off).astype(np.int32)
                iy = (y * inv_tile + off).astype(np.int32)
                room = self._room_lookup(x, y)
                idx = room * self._floor_room_stride + ((ix + iy) & 1)
            else:
                ix = (d * (dx[sl, None, :] * inv_tile) + (px[sl] * inv_tile + off)[:, None, None]).astype(np.int32)
                iy = (d * (dy[sl, None, :] * inv_tile) + (py[sl] * inv_tile + off)[:, None, None]).astype(np.int32)
                idx = (ix + iy) & 1
            idx += (v * H + np.arange(r0, H, dtype=np.int32))[None, :, None] * 2
            col = np.take(self._floor_tab, idx)
            mask = self._rows[:, r0:] >= bot_w[sl, None, :]
            np.copyto(img[sl, r0:], col, where=mask)
            if dep is not None:
                np.copyto(dep[sl, r0:], np.broadcast_to(d, mask.shape), where=mask)

    def _draw_boxes(self, img, dep, px, py, dx, dy, hh, vv, c0, tw):
        f32 = np.float32
        H = self.height
        B = len(self.boxes)
        f, ch = f32(self.f), f32(self.camera_height)
        idx_x, idx_y = self._invdx[hh][:, :, None], self._invdy[hh][:, :, None]  # (N, W, 1)
        tx0 = (self._bx0[None, :] - px[:, None])[:, None, :] * idx_x  # (N, W, B)
        tx1 = (self._bx1[None, :] - px[:, None])[:, None, :] * idx_x
        ty0 = (self._by0[None, :] - py[:, None])[:, None, :] * idx_y
        ty1 = (self._by1[None, :] - py[:, None])[:, None, :] * idx_y
        txn, txf = np.minimum(tx0, tx1), np.maximum(tx0, tx1)
        tyn, tyf = np.minimum(ty0, ty1), np.maximum(ty0, ty1)
        tin, tout = np.maximum(txn, tyn), np.minimum(txf, tyf)
        lim = (tw + _WALL_TOL)[:, :, None]
        hit = (tin < tout) & (tout > _EPS)
        near_ok = hit & (tin > _EPS) & (tin < lim)
        far_ok = hit & (tout < lim)
        tc = np.concatenate([tin, tout], axis=-1)  # (N, W, 2B): candidates near 0..B-1, far B..2B-1
        okc = np.concatenate([near_ok, far_ok], axis=-1)
        counts = okc.sum(axis=-1)
        k = int(counts.max()) if counts.size else 0
        if k == 0:
            return
        bits = self._bbits
        inf_bits = np.int32(0x7F800000)
        low = np.int32((1 << bits) - 1)
        key = np.where(okc, tc, np.float32(np.inf)).view(np.int32) & ~low
        key |= np.arange(2 * B, dtype=np.int32)
        key.sort(axis=-1)
        key = key[..., :k]  # (N, W, k) nearest first
        valid = key < inf_bits
        ci = key & low
        t = np.take_along_axis(tc, ci, axis=-1)
        t = np.where(valid, t, _BIG)
        far = ci >= B
        b = np.where(far, ci - B, ci)
        zb, zt = self._bzb[b], self._bzt[b]
        # face brightness: near faces by orientation (+ dark vertical edges), far faces are tops/bottoms
        xface = np.take_along_axis(txn > tyn, b, axis=-1)
        hxk = px[:, None, None] + t * dx[:, :, None]
        hyk = py[:, None, None] + t * dy[:, :, None]
        edge_dist = np.where(
            xface,
            np.minimum(hyk - self._by0[b], self._by1[b] - hyk),
            np.minimum(hxk - self._bx0[b], self._bx1[b] - hxk),
        )
        edge = edge_dist < t * (f32(0.7) / f)
        fac = np.where(xface, f32(_SIDE_X), f32(_SIDE_Y)) * np.where(edge, f32(_EDGE), f32(1.0))
        fac = np.where(far, np.where(zt <= ch, f32(_TOP), f32(_BOTTOM)), fac) * shade(t)
        col = _pack(self._bcol[b] * fac[..., None])  # (N, W, k)
        fy = f / t
        top = _row(c0[:, :, None] - (zt - ch) * fy, H)
        bot = _row(c0[:, :, None] - (zb - ch) * fy, H)
        span = np.where(valid, bot - top, np.uint8(0)).astype(np.uint8)
        # transpose to (N, k, W) so each rank is a contiguous (N, W) slab
        top, span, col = (np.ascontiguousarray(a.transpose(0, 2, 1)) for a in (top, span, col))
        if dep is not None:
            tlo = np.where(far, np.take_along_axis(tin, b, axis=-1), t).transpose(0, 2, 1)
            thi = t.transpose(0, 2, 1)
            zp = np.where(far, np.where(zt <= ch, zt, zb), zt).transpose(0, 2, 1)
            farT = far.transpose(0, 2, 1)
            roff = (np.arange(H, dtype=np.float32)[None, :] + f32(0.5) - c0)[:, :, None]  # (N, H, 1)
        rows = self._rows
        for j in range(k - 1, -1, -1):
            cover = (rows - top[:, j, None, :]) < span[:, j, None, :]
            np.copyto(img, col[:, j, None, :], where=cover)
            if dep is not None:
                dj = np.broadcast_to(thi[:, j, None, :], cover.shape)
                if farT[:, j].any():
                    with np.errstate(divide="ignore", invalid="ignore"):
                        plane = f * (ch - zp[:, j, None, :]) / roff
                    plane = np.clip(np.nan_to_num(plane, nan=0.0, posinf=0.0, neginf=0.0),
                                    tlo[:, j, None, :], thi[:, j, None, :])
                    dj = np.where(farT[:, j, None, :], plane, dj)
                np.copyto(dep, dj, where=cover)


def _row(y, H: int) -> np.ndarray:
    """First row whose centre is at or below the continuous row coordinate y, clipped to 0..H, uint8."""
    return np.clip(np.ceil(y - np.float32(0.5)), 0, H).astype(np.uint8)


def _points_in_polygon(X: np.ndarray, Y: np.ndarray, poly) -> np.ndarray:
    """Vectorized even-odd point-in-polygon (same rule as ``scene.point_in_polygon``)."""
    inside = np.zeros(np.shape(X), dtype=bool)
    n = len(poly)
    for k in range(n):
        x0, y0 = poly[k]
        x1, y1 = poly[(k + 1) % n]
        if y0 == y1:
            continue
        crosses = (y0 > Y) != (y1 > Y)
        xc = x0 + (Y - y0) * (x1 - x0) / (y1 - y0)
        inside ^= crosses & (xc > X)
    return inside

