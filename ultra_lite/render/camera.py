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
lighter. All box faces in front of the nearest wall are sorted by distance and the nearest face
covering a pixel wins over the background (ceiling, wall, baseboard, floor), so low boxes let you
see what is behind them above their tops, and objects on furniture show above the furniture. Every
face in front of the wall is drawn (up to 60 per column, far more than any scene has).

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

Speed: everything is float32 and vectorized over a batch of poses (``render_batch``, processed in
chunks of :data:`CHUNK` poses; poses that differ only in horizon share their ray casting). Internal
``np.take`` calls use ``mode="clip"`` (indices are in range by construction), which numpy does not
buffer. Rays are cast against all walls and boxes at once with the segment /
box axis outermost, so every numpy kernel runs over long contiguous ``(N, W)`` planes. Per column the
box faces in front of the wall are sorted by distance (a packed ``int32`` key: distance bits with the
face index in the low bits). The column is then cut into constant-label row *segments* at the
projected face and background boundaries (a small sort of at most ``4 + 2k`` row numbers, ``k`` the
number of visible faces); each segment's label (nearest covering face, else ceiling / wall /
baseboard / floor) is found at the column level, written at its first row and carried down the
column by a running maximum. A pixel's colour is then one table look-up: segments with a constant
colour point into a per-batch table of column colours, floor and ceiling pixels into a per-camera
table indexed by horizon, row and checker parity. The parity itself is tabulated: on the lattice
the camera position's offset in tiles takes only a few fractional values (``GRID / tile`` is a
small fraction), so the checker of a frame is two bit-table look-ups (shared between cameras).
Large per-pixel buffers come from a scratch pool per thread (a few MB at 64x64): two cameras may
render at once in two threads, but one camera must not be shared between threads.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from fractions import Fraction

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
from ..world.scene import ALL_TARGETS, Scene, point_in_polygon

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
CHUNK = 64
"""Poses rendered together in one vectorized pass (keeps the working set in cache)."""

_BIG = np.float32(100.0)
"""Distance used for a column that hits no wall (an open side of the scene)."""
_EPS = np.float32(1e-4)
_WALL_TOL = np.float32(0.02)
"""A box face up to this far behind the nearest wall is still drawn (boxes flush to a wall)."""
_MAX_FACES = 60
"""At most this many box faces per column are drawn (the nearest; segment codes keep 7 bits)."""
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
    "kitchen": Palette(
        ((214, 206, 190), (150, 142, 130)), 0.4, (226, 206, 150), (112, 92, 70), (240, 237, 226)
    ),
    "living_room": Palette(
        ((166, 116, 74), (128, 86, 54)), 0.3, (164, 186, 150), (84, 64, 46), (236, 232, 220)
    ),
    "bedroom": Palette(
        ((140, 134, 170), (112, 106, 144)), 0.6, (212, 176, 184), (104, 84, 104), (240, 234, 236)
    ),
    "bathroom": Palette(
        ((228, 234, 238), (140, 164, 178)), 0.3, (146, 200, 210), (80, 112, 124), (244, 246, 246)
    ),
}
DEFAULT_PALETTE = Palette(
    ((190, 190, 190), (150, 150, 150)), 0.4, (200, 200, 200), (100, 100, 100), (236, 236, 236)
)

_SIDE_X = 1.0
"""Brightness of faces whose normal points along x ..."""
_SIDE_Y = 0.8
"""... and along y (the classic ray-caster trick that makes corners readable)."""
_TOP = 1.15
_BOTTOM = 0.7
_EDGE = 0.6


def shade(d):
    """Distance shading factor (float32 array or scalar)."""
    s = np.float32(1.05) - np.float32(0.08) * d  # np.minimum/maximum: np.clip's wrapper is slow
    return np.minimum(np.maximum(s, np.float32(0.4)), np.float32(1.0))


def _pack(rgb: np.ndarray) -> np.ndarray:
    """Float RGB (..., 3) in 0..255 -> uint32 ``R | G << 8 | B << 16`` (top byte 0)."""
    c = np.clip(rgb + 0.5, 0, 255).astype(np.uint32)
    return c[..., 0] | (c[..., 1] << 8) | (c[..., 2] << 16)


def _pack_scaled(rgb: np.ndarray, idx, fac: np.ndarray) -> np.ndarray:
    """``_pack(rgb[idx] * fac[..., None])`` without a trailing colour axis (which numpy loops over
    slowly): ``rgb`` (K, 3) float32 table, ``idx`` int array or None (then ``rgb`` is one colour)."""
    out = None
    for ch in range(3):
        c = rgb[..., ch] if idx is None else rgb[:, ch][idx]
        v = c * fac
        v += np.float32(0.5)
        np.maximum(v, np.float32(0), out=v)
        np.minimum(v, np.float32(255), out=v)
        u = v.astype(np.uint32)
        if ch:
            u <<= 8 * ch
            out |= u
        else:
            out = u
    return out


def _unpack_into(col: np.ndarray, out: np.ndarray, tmp: np.ndarray) -> None:
    """Packed uint32 colours (top byte 0), C-contiguous, size ``P`` a multiple of 4 -> ``out``, a
    C-contiguous uint8 array of ``P * 3`` bytes; ``tmp``: uint32 scratch of shape ``(2, P // 4)``.

    Four pixels make three little-endian words, so this is a few vector ops instead of a slow
    strided 4-to-3 byte copy.
    """
    P = col.size
    q = col.reshape(-1, 4)
    flat = out.reshape(-1)
    direct = flat.size % 4 == 0
    w = flat.view("<u4").reshape(-1, 3) if direct else np.empty((P // 4, 3), dtype="<u4")
    a, b = tmp[0, : len(q)], tmp[1, : len(q)]
    p1, p2 = q[:, 1], q[:, 2]
    np.left_shift(p1, 24, out=a)
    np.bitwise_or(q[:, 0], a, out=w[:, 0])
    np.right_shift(p1, 8, out=a)
    np.left_shift(p2, 16, out=b)
    np.bitwise_or(a, b, out=w[:, 1])
    np.right_shift(p2, 16, out=a)
    np.left_shift(q[:, 3], 8, out=b)
    np.bitwise_or(a, b, out=w[:, 2])
    if not direct:
        flat[:] = w.view(np.uint8).reshape(-1)[: flat.size]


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

    def __init__(
        self, scene: Scene, width: int = 64, height: int = 64, fov_deg: float = FOV_DEG, depth: bool = False
    ):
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

        # ---- walls, as (S, 1, 1) columns so they broadcast against (N, W) planes
        walls = np.array(scene.walls, dtype=np.float64).reshape(-1, 2, 2)
        ex, ey = walls[:, 1, 0] - walls[:, 0, 0], walls[:, 1, 1] - walls[:, 0, 1]
        wl = np.hypot(ex, ey)
        col3 = lambda a: np.asarray(a, dtype=f32).reshape(-1, 1, 1)  # noqa: E731
        self._wax, self._way, self._wex, self._wey = (
            col3(walls[:, 0, 0]),
            col3(walls[:, 0, 1]),
            col3(ex),
            col3(ey),
        )
        self._wux, self._wuy = (ex / wl).astype(f32), (ey / wl).astype(f32)
        # a wall along y has an x normal: brighter
        self._wside = (_SIDE_Y + (_SIDE_X - _SIDE_Y) * np.abs(ey / wl)).astype(f32)
        self._wbits = max(1, int(math.ceil(math.log2(max(len(walls), 2)))))

        # ---- boxes (furniture then objects)
        boxes = list(scene.furniture) + list(scene.objects)
        self.boxes = boxes
        nb = len(boxes)
        self.box_class = np.array(
            [-1] * len(scene.furniture) + [ALL_TARGETS.index(o.kind) for o in scene.objects], dtype=np.int16
        )
        """(n_boxes,) int16: each box's index into ``ALL_TARGETS`` (-1 for furniture)."""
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
        self._nw_cache: dict[int, np.ndarray] = {}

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
            grid[point_in_polygon(X, Y, room.outline)] = k
        self._room_grid = grid
        self._room_origin = (np.float32(x0), np.float32(y0))

    def _room_lookup(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Room index of every point ``(x, y)`` (float32 arrays of one shape) from the 5 cm grid;
        points off the grid take the nearest edge cell. In place where it can be, and one flat
        ``take``: this runs on every floor pixel of an apartment's frames."""
        g = self._room_grid
        ny, nx = g.shape
        scale = np.float32(1 / _ROOM_CELL)
        ix = np.subtract(x, self._room_origin[0], dtype=np.float32)
        ix *= scale
        iy = np.subtract(y, self._room_origin[1], dtype=np.float32)
        iy *= scale
        # clip in float (exact for the grid's few thousand cells), then truncate to int32
        np.clip(ix, 0, nx - 1, out=ix)
        np.clip(iy, 0, ny - 1, out=iy)
        flat = iy.astype(np.int32)
        flat *= np.int32(nx)
        flat += ix.astype(np.int32)
        return np.take(g.reshape(-1), flat)

    def _build_floor_ceiling_tables(self, ceiling_rgb):
        """Static colour table (room, horizon, row, checker parity) and the per-(horizon, heading)
        floor coordinate tables.

        Row r of horizon v is floor if it is below the horizon line, else ceiling (whose two parity
        entries are equal), so one table serves both.
        """
        H, W, f, h = self.height, self.width, self.f, self.camera_height
        r = np.arange(H) + 0.5
        nv = len(HORIZONS_DEG)
        off = r[None, :] - self.cy + self._shift[:, None]  # (nv, H): > 0 below the horizon
        below = off > 0
        with np.errstate(divide="ignore"):
            fdist = np.where(below, f * h / np.where(below, off, 1), np.inf)
            cdist = np.where(~below, f * (self.wall_height - h) / np.where(~below, -off, 1), np.inf)
        fd = np.minimum(fdist, 1e3)
        cd = np.minimum(cdist, 1e3)
        # checker contrast fades as a pixel's floor footprint approaches the tile size
        footprint = np.maximum(fd * fd / (f * h), fd / f)
        contrast = np.clip(1.0 - (footprint / self._tile - 0.2) / 0.4, 0.0, 1.0)
        fsh = shade(fd.astype(np.float32)).astype(np.float64)[..., None]
        csh = shade(cd.astype(np.float32)).astype(np.float64)[..., None]
        ceil_rgb = csh * np.asarray(ceiling_rgb, dtype=np.float64)  # (nv, H, 3)
        tab = np.zeros((len(self._palettes), nv, H, 2, 3))
        for k, p in enumerate(self._palettes):
            a, b = np.array(p.floor[0], float), np.array(p.floor[1], float)
            mean = (a + b) / 2
            for par, tone in enumerate((a, b)):
                floor_rgb = fsh * (mean + contrast[..., None] * (tone - mean))
                tab[k, :, :, par] = np.where(below[..., None], floor_rgb, ceil_rgb)
        self._static = _pack(tab).reshape(-1)
        self._room_stride = nv * H * 2
        # floor hit coordinates relative to the camera, in tiles (metres for apartments), per
        # (row, horizon * 8 + heading, column); 0 on ceiling rows
        d = np.where(below, fd, 0.0)  # (nv, H)
        scale = 1.0 if self._multi else 1.0 / self._tile
        fx = d[:, None, :, None] * self._dirx.astype(np.float64)[None, :, None, :] * scale  # (nv, 8, H, W)
        fy = d[:, None, :, None] * self._diry.astype(np.float64)[None, :, None, :] * scale
        self._parity = None if self._multi else _parity_tables(self, fx, fy)
        if self._parity is None:
            self._ftx = np.ascontiguousarray(
                fx.reshape(nv * NUM_HEADINGS, H, W).transpose(1, 0, 2), dtype=np.float32
            )
            self._fty = np.ascontiguousarray(
                fy.reshape(nv * NUM_HEADINGS, H, W).transpose(1, 0, 2), dtype=np.float32
            )
        base = (2 * (np.arange(nv)[:, None] * H + np.arange(H)[None, :])).astype(np.int32)  # (nv, H)
        self._fbase = np.ascontiguousarray(np.broadcast_to(base.T[:, :, None], (H, nv, W)))
        self._roff = (np.arange(H, dtype=np.float32) + np.float32(0.5))[:, None]  # (H, 1)
        self._fdist = fdist.astype(np.float32)
        self._cdist = cdist.astype(np.float32)

    def _nwidx(self, n: int) -> np.ndarray:
        a = self._nw_cache.get(n)
        if a is None:
            a = self._nw_cache[n] = np.arange(n * self.width, dtype=np.int32)
        return a

    def _workspace(self, n: int) -> dict:
        """Per-pixel buffers for a chunk of ``n`` poses: views of the process-wide scratch pool
        (:func:`_scratch`), because large fresh temporaries are slow (every new megabyte costs page
        faults) and one pool serves every camera of the process."""
        H, W = self.height, self.width
        P = n * H * W
        P4 = -(-P // 4) * 4
        shape = (H, n, W)
        return {
            "ids": _scratch("ids", np.int32, shape),
            "fa": _scratch("fa", np.float32, shape),
            "ia": _scratch("ia", np.int32, shape),
            "ib": _scratch("ib", np.int32, shape),
            "col": _scratch("col", np.uint32, shape),
            "u8a": _scratch("u8a", np.uint8, shape),
            "u8b": _scratch("u8b", np.uint8, shape),
            "colT": _scratch("colT", np.uint32, (P4,)),
            "tmp": _scratch("tmp", np.uint32, (2, P4 // 4)),
        }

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

    def render_batch(self, poses, depth: bool | None = None, out: np.ndarray | None = None, labels: bool = False):
        """Render lattice poses ``(N, 4)`` int ``(i, j, h, v)`` -> uint8 ``(N, H, W, 3)``.

        ``out``: optional preallocated C-contiguous uint8 (N, H, W, 3) array to write into. With
        depth (argument or flag) returns ``(rgb, depth)`` with depth float32 (N, H, W). With
        ``labels=True`` returns ``(rgb, instance, depth)`` from the same pass: ``instance`` (N, H, W)
        int16 is the index into :attr:`boxes` of the box face each pixel shows (-1: wall, floor,
        ceiling or baseboard); :attr:`box_class` maps it to a target class.
        """
        want_depth = self.depth if depth is None else bool(depth)
        poses = self._check_poses(poses)
        n = len(poses)
        H, W = self.height, self.width
        if out is None:
            out = np.empty((n, H, W, 3), dtype=np.uint8)
        elif out.shape != (n, H, W, 3) or out.dtype != np.uint8 or not out.flags.c_contiguous:
            raise ValueError(
                f"render_batch: out must be C-contiguous uint8 {(n, H, W, 3)}, got {out.dtype} {out.shape}"
            )
        dep = np.empty((n, H, W), dtype=np.float32) if (want_depth or labels) else None
        lab = np.empty((n, H, W), dtype=np.int16) if labels else None
        for s in range(0, n, CHUNK):
            self._render_chunk(
                poses[s : s + CHUNK],
                out[s : s + CHUNK],
                None if dep is None else dep[s : s + CHUNK],
                None if lab is None else lab[s : s + CHUNK],
            )
        if labels:
            return out, lab, dep
        return (out, dep) if want_depth else out

    def render_labels(self, poses) -> tuple[np.ndarray, np.ndarray]:
        """Per-pixel labels of lattice poses ``(N, 4)``: ``(instance (N, H, W) int16, depth (N, H, W)
        float32)``, the same pixels as :meth:`render_batch`'s RGB. ``instance`` indexes :attr:`boxes`
        (furniture, then objects; -1 for walls, floor, ceiling and baseboard); ``depth`` is in metres
        (perpendicular distance, as :meth:`render_depth`)."""
        _, lab, dep = self.render_batch(poses, labels=True)
        return lab, dep

    def _check_poses(self, poses) -> np.ndarray:
        if isinstance(poses, LatticePose):
            poses = [tuple(poses)]
        arr = np.asarray(poses)
        if arr.ndim == 1 and arr.shape == (4,):
            arr = arr[None]
        if arr.ndim != 2 or arr.shape[1] != 4:
            raise ValueError(
                f"render_batch: poses must be an (N, 4) integer array (i, j, h, v), got shape {arr.shape}"
            )
        if arr.size and not np.issubdtype(arr.dtype, np.integer):
            if not np.all(arr == np.round(arr)):
                raise ValueError("render_batch: poses must be integer lattice indices (i, j, h, v)")
        arr = arr.astype(np.int64)
        if arr.size:
            if arr[:, 2].min() < 0 or arr[:, 2].max() >= NUM_HEADINGS:
                bad = arr[(arr[:, 2] < 0) | (arr[:, 2] >= NUM_HEADINGS)][0]
                raise ValueError(
                    f"render_batch: heading index h={bad[2]} (pose {tuple(bad)}) is outside 0..7"
                )
            nv = len(HORIZONS_DEG)
            if arr[:, 3].min() < 0 or arr[:, 3].max() >= nv:
                bad = arr[(arr[:, 3] < 0) | (arr[:, 3] >= nv)][0]
                raise ValueError(
                    f"render_batch: horizon index v={bad[3]} (pose {tuple(bad)}) is outside 0..{nv - 1}"
                )
        return arr

    # ------------------------------------------------------------------ the ray caster
    def _render_chunk(self, poses: np.ndarray, out: np.ndarray, dep_out, lab_out=None):
        f32 = np.float32
        N = len(poses)
        H, W = self.height, self.width
        NW = N * W
        f, ch = f32(self.f), f32(self.camera_height)
        nw = self._nwidx(N).reshape(N, W)
        vv = poses[:, 3]
        C0 = np.repeat((self.cy - self._shift[vv]).astype(f32), W).reshape(N, W)  # horizon row

        # ---- ray casting depends on (i, j, h) only: poses differing in horizon share it
        key = ((poses[:, 0] + 2**20) << 25) | ((poses[:, 1] + 2**20) << 3) | poses[:, 2]
        _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
        dedup = len(first) < N
        rays = self._cast(poses[first] if dedup else poses)
        k = len(rays.pop("k")) if "k" in rays else 0
        if dedup:
            rays = {name: (a[:, inverse] if a.ndim == 3 else a[inverse]) for name, a in rays.items()}
        tw = rays["tw"]

        # ---- rows of the wall, its baseboard and the box faces, per pose
        fy = f / tw
        top_w = _row(C0 - (f32(self.wall_height) - ch) * fy, H)
        bot_w = _row(C0 + ch * fy, H)
        base_w = _row(C0 + (ch - f32(_BASEBOARD)) * fy, H)
        faces = {}
        if k:
            fy = f / rays["t"]
            top = _row(C0 - (rays["zt"] - ch) * fy, H)
            bot = _row(C0 - (rays["zb"] - ch) * fy, H)
            valid = rays["valid"]
            top = np.where(valid, top, np.uint8(H))
            bot = np.where(valid, bot, np.uint8(H))
            faces = {
                "top": top,
                "bot": bot,
                "span": bot - top,
                "depth": rays["depth"],
                "zplane": rays["zplane"],
                "box": rays["box"],
            }

        # ---- colour table for this chunk: static | wall | baseboard | faces
        S0 = len(self._static)
        table = np.empty(S0 + NW * (2 + k), dtype=np.uint32)
        table[:S0] = self._static
        table[S0 : S0 + NW] = rays["wall"].reshape(-1)
        table[S0 + NW : S0 + 2 * NW] = rays["trim"].reshape(-1)
        if k:
            table[S0 + 2 * NW :] = rays["col"].reshape(-1)

        # ---- segments: start rows of every run of constant label, sorted per column
        M = 4 + 2 * k
        starts = np.empty((N, W, M), dtype=np.uint8)
        starts[..., 0] = 0
        starts[..., 1] = top_w
        starts[..., 2] = base_w
        starts[..., 3] = bot_w
        if k:
            starts[..., 4 : 4 + k] = faces["top"].transpose(1, 2, 0)
            starts[..., 4 + k :] = faces["bot"].transpose(1, 2, 0)
        starts.sort(axis=-1)
        b = np.ascontiguousarray(starts.transpose(2, 0, 1))  # (M, N, W)
        length = np.empty_like(b)
        np.subtract(b[1:], b[:-1], out=length[:-1])
        np.subtract(np.uint8(H), b[-1], out=length[-1])
        # label at each segment start: 0 = textured (ceiling / floor), else a table index
        val = np.where(b < top_w, 0, np.where(b < base_w, S0 + nw, np.where(b < bot_w, S0 + NW + nw, 0)))
        want_d = dep_out is not None
        want_l = lab_out is not None
        if want_l:
            segl = np.full(b.shape, -1, dtype=np.int16)  # box index per segment, -1: background
        if want_d:
            segd = np.where((b < top_w) | (b >= bot_w), f32(np.nan), tw)
            segz = np.where(b < top_w, f32(self.wall_height), f32(0.0))
        if k:
            # nearest face covering each segment start: score = max over covering faces of k - j
            # (uint8 arithmetic only; ``(b - top) < span`` is ``top <= b < bot`` with wrap-around)
            score = np.zeros(b.shape, dtype=np.uint8)
            tmp = np.empty(b.shape, dtype=np.uint8)
            for j in range(k):
                np.subtract(b, faces["top"][j], out=tmp)
                cov = np.less(tmp, faces["span"][j], out=tmp.view(bool))
                np.multiply(cov.view(np.uint8), np.uint8(k - j), out=tmp)
                np.maximum(score, tmp, out=score)
            anyf = score > 0
            winc = (np.int32(k) - score) % np.int32(k)
            val = np.where(anyf, (S0 + 2 * NW) + winc * NW + nw, val)
            if want_l:
                segl = np.where(anyf, np.take(faces["box"], winc * NW + nw, mode="clip"), segl)
            if want_d:
                g = winc * NW + nw
                segd = np.where(anyf, np.take(faces["depth"], g, mode="clip"), segd)
                segz = np.where(anyf, np.take(faces["zplane"], g, mode="clip"), segz)
        enc = val.astype(np.int32) | (np.arange(M, dtype=np.int32) << 24)[:, None, None]
        # ---- per pixel: write each segment's code at its first row, carry it down the column
        ws = self._workspace(N)
        ids = ws["ids"]
        ids.fill(0)
        nz = length > 0
        ids.reshape(-1)[(b.astype(np.int32) * NW + nw)[nz]] = enc[nz]
        if N * W <= 256:  # few poses: one accumulate call beats H small calls
            np.maximum.accumulate(ids, axis=0, out=ids)
        else:
            for r in range(1, H):
                np.maximum(ids[r], ids[r - 1], out=ids[r])
        idx = self._floor_texture(poses, ws)  # (H, N, W) static-table indices, in ws["ia"]
        low24 = ws["ib"]
        np.bitwise_and(ids, np.int32(0xFFFFFF), out=low24)
        np.maximum(idx, low24, out=idx)
        col = np.take(table, idx, out=ws["col"], mode="clip")  # (H, N, W)
        colT = ws["colT"]
        np.copyto(colT[: N * H * W].reshape(N, H, W), col.transpose(1, 0, 2))
        _unpack_into(colT, out, ws["tmp"])
        if want_l:
            g = (ids >> 24) * NW + nw
            lab_out[...] = np.take(segl.reshape(-1), g, mode="clip").transpose(1, 0, 2)
        if want_d:
            g = (ids >> 24) * NW + nw
            dconst = np.take(segd.reshape(-1), g, mode="clip")
            zp = np.take(segz.reshape(-1), g, mode="clip")
            with np.errstate(divide="ignore", invalid="ignore"):
                plane = f * (ch - zp) / (self._roff[:, :, None] - C0)
            plane = np.clip(np.nan_to_num(plane, nan=_BIG, posinf=_BIG, neginf=_BIG), 0, _BIG)
            dep_out[...] = np.where(np.isnan(dconst), plane, dconst).transpose(1, 0, 2)

    def _cast(self, poses: np.ndarray) -> dict:
        """Column rays of ``(U, 4)`` poses against walls and boxes -> per-ray arrays.

        ``tw`` (U, W) nearest wall distance; ``wall``, ``trim`` (U, W) packed colours; and, when some
        box face is visible, ``(k, U, W)`` arrays of the nearest faces: ``t``, ``zb``, ``zt``, ``col``,
        ``valid``, ``depth``, ``zplane`` plus a ``k`` marker of shape ``(k,)``.
        """
        f32 = np.float32
        N = len(poses)
        W = self.width
        NW = N * W
        f = f32(self.f)
        nw = self._nwidx(N).reshape(N, W)
        hh = poses[:, 2]
        PX = np.repeat((poses[:, 0] * GRID).astype(f32), W).reshape(N, W)
        PY = np.repeat((poses[:, 1] * GRID).astype(f32), W).reshape(N, W)
        DX, DY = self._dirx[hh], self._diry[hh]  # (N, W)

        # ---- nearest wall per column: rays vs all segments, (S, N, W)
        apx, apy = self._wax - PX, self._way - PY
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / (DX * self._wey - DY * self._wex)
            t = (apx * self._wey - apy * self._wex) * inv
            s = (apx * DY - apy * DX) * inv
            ok = (t > _EPS) & (s >= f32(-1e-5)) & (s <= f32(1 + 1e-5))
        t = np.where(ok, t, _BIG)
        low = np.int32((1 << self._wbits) - 1)
        key = (t.view(np.int32) & ~low) | np.arange(len(t), dtype=np.int32)[:, None, None]
        wi = key.min(axis=0) & low  # (N, W)
        tw = np.take(t, wi * NW + nw, mode="clip")

        # wall and baseboard colours per column
        hx, hy = PX + tw * DX, PY + tw * DY
        along = hx * self._wux[wi] + hy * self._wuy[wi]
        foot = tw * self._dirlen[hh] / f
        stripe_c = np.minimum(
            np.maximum(f32(1.5) - foot * f32(6.0), f32(0)), f32(1)
        )  # fade beyond ~0.1 m/column
        stripe = f32(1.0) + f32(0.06) * stripe_c * np.where((along * f32(1 / 0.4)) % 1 < 0.5, f32(1), f32(-1))
        side = self._wside[wi] * shade(tw)
        if self._multi:
            back = tw - f32(0.05)
            room = self._room_lookup(PX + back * DX, PY + back * DY)
        else:
            room = None
        wall_rgb = self._wall_rgb if self._multi else self._wall_rgb[0]
        trim_rgb = self._trim_rgb if self._multi else self._trim_rgb[0]
        rays = {
            "tw": tw,
            "wall": _pack_scaled(wall_rgb, room, side * stripe),
            "trim": _pack_scaled(trim_rgb, room, side),
        }
        rays.update(self._box_faces(PX, PY, DX, DY, hh, tw, nw))
        return rays

    def _floor_texture(self, poses, ws) -> np.ndarray:
        """(H, N, W) int32 static-table index of the floor (checker) / ceiling at every pixel, in
        ``ws["ia"]`` (clobbers ``ws["ib"]``, ``ws["fa"]`` and the uint8 scratch)."""
        f32 = np.float32
        N, W = len(poses), self.width
        hh, vv = poses[:, 2], poses[:, 3]
        vh = vv * NUM_HEADINGS + hh
        off = f32(4096.0)
        inv_tile = f32(1.0 / self._tile)
        fa, ia, ib = ws["fa"], ws["ia"], ws["ib"]
        PX = np.repeat((poses[:, 0] * GRID).astype(f32), W).reshape(N, W)
        PY = np.repeat((poses[:, 1] * GRID).astype(f32), W).reshape(N, W)
        if self._multi:
            X = np.take(self._ftx, vh, axis=1, mode="clip") + PX
            Y = np.take(self._fty, vh, axis=1, mode="clip") + PY
            np.copyto(ia, X * inv_tile + off, casting="unsafe")
            np.copyto(ib, Y * inv_tile + off, casting="unsafe")
            ia += ib
            ia &= 1
            ia |= np.take(self._fbase, vv, axis=1, mode="clip")
            ia += self._room_lookup(X, Y) * np.int32(self._room_stride)
            return ia
        if self._parity is not None:
            bits, q, p = self._parity
            i, j = poses[:, 0], poses[:, 1]
            ia8, ib8 = ws["u8a"], ws["u8b"]
            np.take(bits[0], vh * q + (i * p) % q, axis=1, out=ia8, mode="clip")
            np.take(bits[1], vh * q + (j * p) % q, axis=1, out=ib8, mode="clip")
            ia8 ^= ib8
            ia8 ^= np.repeat((((i * p) // q + (j * p) // q) & 1).astype(np.uint8), self.width).reshape(
                -1, self.width
            )
            np.take(self._fbase, vv, axis=1, out=ia, mode="clip")
            ia |= ia8
            return ia
        np.take(self._ftx, vh, axis=1, out=fa, mode="clip")
        fa += PX * inv_tile + off
        np.copyto(ia, fa, casting="unsafe")  # truncation = floor (all positive)
        np.take(self._fty, vh, axis=1, out=fa, mode="clip")
        fa += PY * inv_tile + off
        np.copyto(ib, fa, casting="unsafe")
        ia += ib
        ia &= 1
        np.take(self._fbase, vv, axis=1, out=ib, mode="clip")
        ia |= ib
        return ia

    def _box_faces(self, PX, PY, DX, DY, hh, tw, nw) -> dict:
        """Visible box faces per column, nearest first -> dict of ``(k, N, W)`` arrays (empty if none).

        Slab method per (box, column): the near face at ``t_in`` and the far face at ``t_out``
        (whose visible part is the box's top, or bottom, surface); faces more than ``_WALL_TOL``
        behind the nearest wall are dropped.
        """
        B = len(self.boxes)
        if B == 0:
            return {}
        f32 = np.float32
        N, W = PX.shape
        NW = N * W
        f, ch = f32(self.f), f32(self.camera_height)
        bx0, by0, bx1, by1 = self._bx0, self._by0, self._bx1, self._by1
        bzb, bzt, bcol = self._bzb, self._bzt, self._bcol
        IDX, IDY = self._invdx[hh], self._invdy[hh]
        c = lambda a: a[:, None, None]  # noqa: E731
        tx0 = (c(bx0) - PX) * IDX  # (B, N, W)
        tx1 = (c(bx1) - PX) * IDX
        ty0 = (c(by0) - PY) * IDY
        ty1 = (c(by1) - PY) * IDY
        txn, txf = np.minimum(tx0, tx1), np.maximum(tx0, tx1)
        tyn, tyf = np.minimum(ty0, ty1), np.maximum(ty0, ty1)
        tin, tout = np.maximum(txn, tyn), np.minimum(txf, tyf)
        lim = tw + _WALL_TOL
        hit = (tin < tout) & (tout > _EPS)
        tc = np.concatenate([tin, tout])  # (2B, N, W): near faces 0..B-1, far faces B..2B-1
        okc = np.concatenate([hit & (tin > _EPS) & (tin < lim), hit & (tout < lim)])
        k = min(int(okc.sum(axis=0).max()), _MAX_FACES)
        if k == 0:
            return {}
        low = np.int32((1 << self._bbits) - 1)
        key = np.where(okc, tc, f32(np.inf)).view(np.int32) & ~low
        key |= np.arange(2 * B, dtype=np.int32)[:, None, None]
        key = np.ascontiguousarray(key.reshape(2 * B, NW).T)  # (NW, 2B)
        key.sort(axis=-1)
        key = np.ascontiguousarray(key[:, :k].T).reshape(k, N, W)  # nearest first
        valid = key < np.int32(0x7F800000)
        ci = key & low
        t = np.where(valid, np.take(tc, ci * NW + nw, mode="clip"), _BIG)
        far = ci >= B
        b = np.where(far, ci - B, ci)
        zb, zt = bzb[b], bzt[b]
        # near faces: brightness by orientation, darkened near the box's vertical edges
        xface = np.take(txn > tyn, b * NW + nw, mode="clip")
        hxk, hyk = PX + t * DX, PY + t * DY
        edge_dist = np.where(
            xface,
            np.minimum(hyk - by0[b], by1[b] - hyk),
            np.minimum(hxk - bx0[b], bx1[b] - hxk),
        )
        fac = np.where(xface, f32(_SIDE_X), f32(_SIDE_Y))
        fac = np.where(edge_dist < t * (f32(0.7) / f), fac * f32(_EDGE), fac)
        # far faces show as the top (or, above eye level, the bottom) surface
        fac = np.where(far, np.where(zt <= ch, f32(_TOP), f32(_BOTTOM)), fac) * shade(t)
        return {
            "k": np.zeros(k, dtype=np.int8),
            "t": t,
            "zb": zb,
            "zt": zt,
            "valid": valid,
            "col": _pack_scaled(bcol, b, fac),
            # depth: near faces at t; tops/bottoms by their plane (NaN marks "plane")
            "depth": np.where(far, f32(np.nan), t),
            "zplane": np.where(zt <= ch, zt, zb),
            "box": b.astype(np.int16),
        }


_PARITY_CACHE: dict = {}
_SCRATCH = threading.local()


def _scratch(name: str, dtype, shape) -> np.ndarray:
    """A C-contiguous ``shape`` view of the named scratch buffer of this thread (grown on demand).

    Shared by all cameras of the thread; so two cameras may render at once, each in its own
    thread (``perception.features``: a scene's first use on two cores), but one camera must not
    be shared between threads. The contents are garbage on entry.
    """
    size = int(np.prod(shape))
    buffers = getattr(_SCRATCH, "buffers", None)
    if buffers is None:
        buffers = _SCRATCH.buffers = {}
    buf = buffers.get(name)
    if buf is None or buf.dtype != dtype or buf.size < size:
        buf = buffers[name] = np.empty(max(size, 1), dtype=dtype)
    return buf[:size].reshape(shape)


def _parity_tables(cam: Camera, fx: np.ndarray, fy: np.ndarray):
    """Checker parity bits of the floor, tabulated over the lattice's position phases.

    On the lattice ``x = i * GRID``, so ``x / tile = i * p / q`` for the fraction ``GRID / tile = p /
    q``: the checker index ``floor(fx + x / tile)`` is ``floor(fx + ((i p) mod q) / q) + (i p) div
    q``. The first term is tabulated per (row, horizon * 8 + heading, phase, column) as a bit, so a
    frame's floor is two table look-ups and two XORs. ``fx, fy``: (nv, 8, H, W) float64 floor hit
    offsets in tiles. Returns ``(bits (2, H, nv * 8 * q, W) uint8, q, p)`` shared between cameras of
    the same geometry, or None when ``GRID / tile`` is not a small fraction.
    """
    frac = Fraction(GRID / cam._tile).limit_denominator(64)
    if abs(float(frac) - GRID / cam._tile) > 1e-9:
        return None
    p, q = frac.numerator, frac.denominator
    key = (cam.width, cam.height, cam.fov_deg, cam._tile, cam.camera_height)
    hit = _PARITY_CACHE.get(key)
    if hit is None:
        nv, nh, H, W = fx.shape
        ph = (np.arange(q) / q)[None, None, :, None, None]
        bits = np.empty((2, H, nv * nh * q, W), dtype=np.uint8)
        for a, t in enumerate((fx, fy)):
            b = (np.floor(t[:, :, None] + ph).astype(np.int64) & 1).astype(np.uint8)  # (nv, 8, q, H, W)
            bits[a] = b.reshape(nv * nh * q, H, W).transpose(1, 0, 2)
        if len(_PARITY_CACHE) >= 8:
            _PARITY_CACHE.pop(next(iter(_PARITY_CACHE)))
        hit = _PARITY_CACHE[key] = (bits, q, p)
    return hit


def _row(y, H: int) -> np.ndarray:
    """First row whose centre is at or below the continuous row coordinate y, clipped to 0..H, uint8."""
    r = np.ceil(y - np.float32(0.5))
    return np.minimum(np.maximum(r, np.float32(0)), np.float32(H)).astype(np.uint8)
