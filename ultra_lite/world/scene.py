"""Scene schema: the frozen JSON description of a room (or a multi-room apartment).

A scene file (``data/scenes/<id>.json``) holds::

    {
      "schema": "ultra_lite.scene/1",
      "id": "kitchen_03", "category": "kitchen", "seed": 1203,
      "wall_height": 2.5,
      "rooms": [{"category": "kitchen", "outline": [[x, y], ...]}],
      "walls": [[[x0, y0], [x1, y1]], ...],
      "furniture": [{"id": "counter_0", "kind": "counter", "center": [x, y],
                     "size": [w, d], "z": [0.0, 0.9], "color": [r, g, b]}],
      "objects":   [{"id": "Toaster_0", "class": "Toaster", "center": [x, y],
                     "size": [w, d], "z": [0.9, 1.15], "color": [r, g, b],
                     "on": "counter_0"}]
    }

All lengths in metres; every box is axis-aligned (``size`` = extent along x and y; ``z`` = base
and top heights). ``rooms[*].outline`` is a simple rectilinear polygon whose union is the floor;
``walls`` are the segments that block motion and sight (doorways are gaps between them).
Objects with ``"on": null`` stand on the floor and block motion; objects on furniture do not add
to the furniture's footprint. Colours are 0-255 integers.

:func:`load_scene` validates all of it and raises :class:`SceneError` naming the file, the field
and what is wrong: besides every field's type and range, each outline is a simple polygon (no
edge meets another but its neighbours at their shared vertex), the scene is within the size
limit (``MAX_SIDE`` a side, ``MAX_LATTICE_POSITIONS`` lattice points), walls lie within the
rooms' extent, every footprint lies inside the room outlines and every top below the wall
height, there is at least one target object, every room has a lattice position where the
agent's body fits, and the id is a plain name (``ID_CHARACTERS``): ``load_scene`` only ever
reads ``<scenes_dir>/<id>.json``.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

SCHEMA = "ultra_lite.scene/1"
CATEGORIES = ("kitchen", "living_room", "bedroom", "bathroom")
APARTMENT = "apartment"

# SAVN's target classes per room category (reference/paper_tables.json, savn_conventions).
TARGETS = {
    "kitchen": ("Toaster", "Microwave", "Fridge", "CoffeeMaker", "GarbageCan", "Box", "Bowl"),
    "living_room": ("Pillow", "Laptop", "Television", "GarbageCan", "Box", "Bowl"),
    "bedroom": ("HousePlant", "Lamp", "Book", "AlarmClock"),
    "bathroom": ("Sink", "ToiletPaper", "SoapBottle", "LightSwitch"),
}
ALL_TARGETS = tuple(sorted({c for cs in TARGETS.values() for c in cs}))

OUTLINE_GRID = 0.25
"""Room outline vertices lie on this grid (the pose lattice's GRID), so walls fall between poses."""

MAX_SIDE = 30.0
"""Largest extent in metres of a scene's outlines along x or along y (the committed scenes reach
8.5 m). A size limit, so that a typo (a 1 km room) is refused instead of building a pose graph of
hundreds of millions of poses."""
MAX_LATTICE_POSITIONS = 10_000
"""Most lattice points (at ``OUTLINE_GRID`` spacing) in the outlines' bounding box, e.g. a 25 m
square: the pose graph tests each for a free body and has 24 poses per position (the committed
scenes have at most 1,225)."""
MAX_OUTLINE_VERTICES = 64
"""Most vertices of one room outline (the committed rooms have 4 or 6)."""
MAX_BOXES = 1000
"""Most furniture pieces and objects of a scene together (the committed scenes have at most 36)."""
ID_CHARACTERS = frozenset("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-")
"""The characters of a scene id: it names a file in the scenes directory and nothing else."""

DATA_DIR = Path(__file__).resolve().parents[2] / "data"
SCENES_DIR = DATA_DIR / "scenes"


class SceneError(ValueError):
    """A malformed scene file or an unknown scene id."""


def check_scene_id(scene_id) -> str:
    """``scene_id`` if it is a safe scene id (letters, digits, ``_`` and ``-`` only, so that it
    names a file inside the scenes directory: no ``../``, no absolute path); else SceneError."""
    if not isinstance(scene_id, str) or not scene_id or not set(scene_id) <= ID_CHARACTERS:
        raise SceneError(
            f"scene id {scene_id!r}: expected a non-empty name of letters, digits, '_' and '-' "
            f"(a file <id>.json of the scenes directory), e.g. 'kitchen_00'"
        )
    return scene_id


@dataclass(frozen=True)
class Box:
    """An axis-aligned box: furniture or an object."""

    id: str
    kind: str
    """Furniture kind (``"counter"``) or object class (``"Toaster"``)."""
    center: tuple[float, float]
    size: tuple[float, float]
    z: tuple[float, float]
    color: tuple[int, int, int]
    on: str | None = None
    """Objects only: id of the furniture it stands on, or None on the floor."""

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax)."""
        cx, cy = self.center
        w, d = self.size
        return (cx - w / 2, cy - d / 2, cx + w / 2, cy + d / 2)

    def corners(self) -> list[tuple[float, float]]:
        """Footprint corners, counter-clockwise from (xmin, ymin)."""
        x0, y0, x1, y1 = self.bounds
        return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]

    def edges(self) -> list[tuple[tuple[float, float], tuple[float, float]]]:
        c = self.corners()
        return [(c[k], c[(k + 1) % 4]) for k in range(4)]


@dataclass(frozen=True)
class Room:
    category: str
    outline: tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class Scene:
    id: str
    category: str
    """One of CATEGORIES, or "apartment" for a multi-room scene."""
    seed: int
    wall_height: float
    rooms: tuple[Room, ...]
    walls: tuple[tuple[tuple[float, float], tuple[float, float]], ...]
    furniture: tuple[Box, ...] = field(default=())
    objects: tuple[Box, ...] = field(default=())

    @property
    def target_classes(self) -> tuple[str, ...]:
        """Target classes present in the scene, sorted."""
        return tuple(sorted({o.kind for o in self.objects}))

    def instances(self, cls: str) -> list[Box]:
        return [o for o in self.objects if o.kind == cls]

    def bounds(self) -> tuple[float, float, float, float]:
        xs = [p[0] for r in self.rooms for p in r.outline]
        ys = [p[1] for r in self.rooms for p in r.outline]
        return (min(xs), min(ys), max(xs), max(ys))

    def to_dict(self) -> dict:
        d = {
            "schema": SCHEMA,
            "id": self.id,
            "category": self.category,
            "seed": self.seed,
            "wall_height": self.wall_height,
            "rooms": [{"category": r.category, "outline": [list(p) for p in r.outline]} for r in self.rooms],
            "walls": [[list(a), list(b)] for a, b in self.walls],
            "furniture": [_box_dict(b, with_on=False) for b in self.furniture],
            "objects": [_box_dict(b, with_on=True) for b in self.objects],
        }
        return d

    def to_json(self) -> str:
        """Canonical JSON text (sorted keys are *not* used: field order is the schema's)."""
        return json.dumps(self.to_dict(), indent=1) + "\n"


def _box_dict(b: Box, with_on: bool) -> dict:
    d = asdict(b)
    d["center"] = list(b.center)
    d["size"] = list(b.size)
    d["z"] = list(b.z)
    d["color"] = list(b.color)
    if with_on:
        d["class"] = d.pop("kind")
        d = {k: d[k] for k in ("id", "class", "center", "size", "z", "color", "on")}
    else:
        d.pop("on")
        d = {k: d[k] for k in ("id", "kind", "center", "size", "z", "color")}
    return d


def point_in_polygon(x, y, poly, boundary: bool = False):
    """Even-odd rule point-in-polygon test, the package's one: ``x``, ``y`` scalars (-> bool) or
    numpy arrays (broadcast; -> a bool array). ``boundary=True`` counts a point on an edge (within
    1e-9; outline edges are axis-aligned, the schema checks it) as inside, as the floor test of
    ``world.physics`` needs (doorways are shared edges)."""
    inside = on_edge = False
    n = len(poly)
    for k in range(n):
        x0, y0 = poly[k]
        x1, y1 = poly[(k + 1) % n]
        if boundary:
            on_edge = on_edge | ((min(x0, x1) - 1e-9 <= x) & (x <= max(x0, x1) + 1e-9)
                                 & (min(y0, y1) - 1e-9 <= y) & (y <= max(y0, y1) + 1e-9))
        if y0 == y1:  # a horizontal edge is never crossed
            continue
        crosses = (y0 > y) != (y1 > y)
        xc = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
        inside = inside ^ (crosses & (xc > x))
    return inside | on_edge


# --------------------------------------------------------------------------- validation


class _Checker:
    def __init__(self, source: str):
        self.source = source

    def fail(self, path: str, msg: str):
        raise SceneError(f"{self.source}: field '{path}': {msg}")

    def get(self, d: dict, key: str, path: str):
        if not isinstance(d, dict):
            self.fail(path, f"expected an object, got {type(d).__name__}")
        if key not in d:
            self.fail(f"{path}.{key}" if path else key, "missing")
        return d[key]

    def number(self, v, path: str, lo: float | None = None, hi: float | None = None) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            self.fail(path, f"expected a finite number, got {v!r}")
        if lo is not None and v < lo:
            self.fail(path, f"{v!r} is below {lo}")
        if hi is not None and v > hi:
            self.fail(path, f"{v!r} is above {hi}")
        return float(v)

    def point(self, v, path: str) -> tuple[float, float]:
        if not isinstance(v, (list, tuple)) or len(v) != 2:
            self.fail(path, f"expected [x, y], got {v!r}")
        return (self.number(v[0], f"{path}[0]"), self.number(v[1], f"{path}[1]"))

    def string(self, v, path: str) -> str:
        if not isinstance(v, str) or not v:
            self.fail(path, f"expected a non-empty string, got {v!r}")
        return v

    def color(self, v, path: str) -> tuple[int, int, int]:
        if (
            not isinstance(v, (list, tuple))
            or len(v) != 3
            or not all(isinstance(c, int) and not isinstance(c, bool) and 0 <= c <= 255 for c in v)
        ):
            self.fail(path, f"expected [r, g, b] integers in 0..255, got {v!r}")
        return (int(v[0]), int(v[1]), int(v[2]))

    def box(self, d, path: str, is_object: bool) -> Box:
        bid = self.string(self.get(d, "id", path), f"{path}.id")
        kind = self.string(self.get(d, "class" if is_object else "kind", path), f"{path}.{'class' if is_object else 'kind'}")
        center = self.point(self.get(d, "center", path), f"{path}.center")
        size = self.point(self.get(d, "size", path), f"{path}.size")
        if size[0] <= 0 or size[1] <= 0:
            self.fail(f"{path}.size", f"sizes must be positive, got {list(size)}")
        z = self.point(self.get(d, "z", path), f"{path}.z")
        if not (0 <= z[0] < z[1]):
            self.fail(f"{path}.z", f"expected 0 <= base < top, got {list(z)}")
        color = self.color(self.get(d, "color", path), f"{path}.color")
        on = None
        if is_object:
            on = self.get(d, "on", path)
            if on is not None:
                on = self.string(on, f"{path}.on")
        return Box(bid, kind, center, size, z, color, on)


def scene_from_dict(d: dict, source: str = "<scene>") -> Scene:
    """Build a :class:`Scene` from its JSON dict, validating every field."""
    ck = _Checker(source)
    if not isinstance(d, dict):
        ck.fail("", f"expected a JSON object at top level, got {type(d).__name__}")
    schema = ck.get(d, "schema", "")
    if schema != SCHEMA:
        ck.fail("schema", f"expected {SCHEMA!r}, got {schema!r}")
    sid = ck.string(ck.get(d, "id", ""), "id")
    if not set(sid) <= ID_CHARACTERS:
        ck.fail("id", f"{sid!r} has characters other than letters, digits, '_' and '-'")
    category = ck.get(d, "category", "")
    if category not in CATEGORIES + (APARTMENT,):
        ck.fail("category", f"{category!r} is not one of {CATEGORIES + (APARTMENT,)}")
    seed = ck.get(d, "seed", "")
    if isinstance(seed, bool) or not isinstance(seed, int):
        ck.fail("seed", f"expected an integer, got {seed!r}")
    wall_height = ck.number(ck.get(d, "wall_height", ""), "wall_height", lo=0.5, hi=10.0)

    rooms_raw = ck.get(d, "rooms", "")
    if not isinstance(rooms_raw, list) or not rooms_raw:
        ck.fail("rooms", "expected a non-empty list")
    rooms = []
    for k, r in enumerate(rooms_raw):
        rc = ck.get(r, "category", f"rooms[{k}]")
        if rc not in CATEGORIES:
            ck.fail(f"rooms[{k}].category", f"{rc!r} is not one of {CATEGORIES}")
        outline = ck.get(r, "outline", f"rooms[{k}]")
        if not isinstance(outline, list) or len(outline) < 4:
            ck.fail(f"rooms[{k}].outline", "expected a list of at least 4 [x, y] points")
        if len(outline) > MAX_OUTLINE_VERTICES:
            ck.fail(f"rooms[{k}].outline", f"{len(outline)} vertices, more than MAX_OUTLINE_VERTICES = {MAX_OUTLINE_VERTICES}")
        pts = tuple(ck.point(p, f"rooms[{k}].outline[{m}]") for m, p in enumerate(outline))
        for m in range(len(pts)):
            a, b = pts[m], pts[(m + 1) % len(pts)]
            if a[0] != b[0] and a[1] != b[1]:
                ck.fail(f"rooms[{k}].outline[{m}]", f"edge {list(a)} -> {list(b)} is not axis-aligned")
            if a == b:
                ck.fail(f"rooms[{k}].outline[{m}]", f"repeated vertex {list(a)}")
            if any(abs(c / OUTLINE_GRID - round(c / OUTLINE_GRID)) > 1e-6 for c in a):
                ck.fail(f"rooms[{k}].outline[{m}]", f"vertex {list(a)} is not on the {OUTLINE_GRID} m lattice")
        _check_size(ck, f"rooms[{k}].outline", pts)
        _check_simple(ck, f"rooms[{k}].outline", pts)
        rooms.append(Room(rc, pts))
    if category != APARTMENT and (len(rooms) != 1 or rooms[0].category != category):
        ck.fail("rooms", f"a {category} scene needs exactly one room of category {category!r}")
    _check_size(ck, "rooms", [p for r in rooms for p in r.outline])
    x0, y0, x1, y1 = _bbox([p for r in rooms for p in r.outline])

    walls_raw = ck.get(d, "walls", "")
    if not isinstance(walls_raw, list) or not walls_raw:
        ck.fail("walls", "expected a non-empty list of segments")
    walls = []
    for k, w in enumerate(walls_raw):
        if not isinstance(w, list) or len(w) != 2:
            ck.fail(f"walls[{k}]", f"expected [[x0, y0], [x1, y1]], got {w!r}")
        a, b = ck.point(w[0], f"walls[{k}][0]"), ck.point(w[1], f"walls[{k}][1]")
        if a == b:
            ck.fail(f"walls[{k}]", "segment has zero length")
        for e, q in enumerate((a, b)):
            if not (x0 - 1e-6 <= q[0] <= x1 + 1e-6 and y0 - 1e-6 <= q[1] <= y1 + 1e-6):
                ck.fail(f"walls[{k}][{e}]", f"end {list(q)} is outside the rooms' extent {[x0, y0, x1, y1]}")
        walls.append((a, b))

    ids: set[str] = set()
    furniture = []
    furniture_raw, objects_raw = _list(ck, d, "furniture"), _list(ck, d, "objects")
    if len(furniture_raw) + len(objects_raw) > MAX_BOXES:
        ck.fail("furniture", f"{len(furniture_raw)} pieces and {len(objects_raw)} objects, more than "
                             f"MAX_BOXES = {MAX_BOXES} together")
    if not objects_raw:
        ck.fail("objects", "empty: a scene needs at least one target object")
    for k, f in enumerate(furniture_raw):
        b = ck.box(f, f"furniture[{k}]", is_object=False)
        _check_inside(ck, f"furniture[{k}]", b, rooms, wall_height)
        if b.id in ids:
            ck.fail(f"furniture[{k}].id", f"duplicate id {b.id!r}")
        ids.add(b.id)
        furniture.append(b)
    furn_ids = {b.id for b in furniture}
    objects = []
    for k, o in enumerate(objects_raw):
        b = ck.box(o, f"objects[{k}]", is_object=True)
        if b.id in ids:
            ck.fail(f"objects[{k}].id", f"duplicate id {b.id!r}")
        if b.on is not None and b.on not in furn_ids:
            ck.fail(f"objects[{k}].on", f"{b.on!r} is not a furniture id of this scene")
        if b.on is not None:
            _check_on_host(ck, f"objects[{k}]", b, next(f for f in furniture if f.id == b.on))
        if b.kind not in ALL_TARGETS:
            ck.fail(f"objects[{k}].class", f"{b.kind!r} is not a target class ({', '.join(ALL_TARGETS)})")
        _check_inside(ck, f"objects[{k}]", b, rooms, wall_height)
        ids.add(b.id)
        objects.append(b)
    scene = Scene(sid, category, seed, wall_height, tuple(rooms), tuple(walls), tuple(furniture), tuple(objects))
    _check_free_cells(ck, scene)
    return scene


def _bbox(pts) -> tuple[float, float, float, float]:
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    return (min(xs), min(ys), max(xs), max(ys))


def _check_size(ck: _Checker, path: str, pts) -> None:
    """The size limit: MAX_SIDE a side and MAX_LATTICE_POSITIONS lattice points in the bounding box."""
    x0, y0, x1, y1 = _bbox(pts)
    w, h = x1 - x0, y1 - y0
    if max(w, h) > MAX_SIDE:
        ck.fail(path, f"extends {w:g} m x {h:g} m, more than MAX_SIDE = {MAX_SIDE:g} m a side")
    n = (round(w / OUTLINE_GRID) + 1) * (round(h / OUTLINE_GRID) + 1)
    if n > MAX_LATTICE_POSITIONS:
        ck.fail(path, f"{w:g} m x {h:g} m holds {n} lattice positions, more than "
                      f"MAX_LATTICE_POSITIONS = {MAX_LATTICE_POSITIONS}")


def _check_simple(ck: _Checker, path: str, pts) -> None:
    """A simple polygon: no two edges meet except consecutive ones at their shared vertex.

    Edges are axis-aligned (checked before), so two edges meet exactly when their bounding
    boxes do, and two consecutive ones overlap when the second doubles back along the first.
    """
    n = len(pts)
    edges = [(pts[m], pts[(m + 1) % n]) for m in range(n)]
    boxes = [(min(a[0], b[0]), min(a[1], b[1]), max(a[0], b[0]), max(a[1], b[1])) for a, b in edges]
    for m in range(n):
        (a, b), (_, c) = edges[m], edges[(m + 1) % n]
        if (b[0] - a[0]) * (c[0] - b[0]) + (b[1] - a[1]) * (c[1] - b[1]) < 0:
            ck.fail(f"{path}[{(m + 1) % n}]", f"the outline doubles back at vertex {list(b)}: not a simple polygon")
    for m in range(n):
        for q in range(m + 2, n):
            if m == 0 and q == n - 1:
                continue  # the last edge and the first share vertex 0
            p0, p1 = boxes[m], boxes[q]
            if p0[0] <= p1[2] and p1[0] <= p0[2] and p0[1] <= p1[3] and p1[1] <= p0[3]:
                ck.fail(path, f"edges {m} {[list(v) for v in edges[m]]} and {q} {[list(v) for v in edges[q]]} "
                              f"cross or touch: the outline is not a simple polygon")


def _check_inside(ck: _Checker, path: str, b: Box, rooms: list[Room], wall_height: float, tol: float = 1e-6) -> None:
    """A box stands inside the rooms: its footprint within the union of the outlines, its top
    below the ceiling.

    The footprint (shrunk by ``tol``, so a piece flush with a wall passes) is cut along every
    outline coordinate that crosses it; outline edges lie on those cuts, so each piece is wholly
    inside or wholly outside each outline, as its centre is.
    """
    if b.z[1] > wall_height + tol:
        ck.fail(f"{path}.z", f"top {b.z[1]!r} is above the wall height {wall_height!r}")
    x0, y0, x1, y1 = b.bounds
    ex, ey = min(tol, (x1 - x0) / 4), min(tol, (y1 - y0) / 4)
    x0, y0, x1, y1 = x0 + ex, y0 + ey, x1 - ex, y1 - ey
    xs = sorted({x0, x1} | {p[0] for r in rooms for p in r.outline if x0 < p[0] < x1})
    ys = sorted({y0, y1} | {p[1] for r in rooms for p in r.outline if y0 < p[1] < y1})
    for xa, xb in zip(xs, xs[1:]):
        for ya, yb in zip(ys, ys[1:]):
            cx, cy = (xa + xb) / 2, (ya + yb) / 2
            if not any(point_in_polygon(cx, cy, r.outline) for r in rooms):
                ck.fail(f"{path}.center", f"{b.id!r}: footprint {[round(v, 6) for v in b.bounds]} is not inside "
                                          f"the room outlines (at ({cx:.2f}, {cy:.2f}))")


def _check_free_cells(ck: _Checker, scene: Scene) -> None:
    """Every room has a lattice position inside it where the agent's body fits (else its pose
    graph, or the scene's, is empty and numpy fails far from the cause)."""
    from .lattice import GRID
    from .physics import World  # physics imports this module: imported here, not at the top

    world = World(scene)
    solid = [b.bounds for b in scene.furniture + tuple(o for o in scene.objects if o.on is None)]

    def free(x: float, y: float) -> bool:
        # pymunk reports no penetration for a circle centred exactly on a box's centre: a box
        # containing the point is tested here as well
        if any(bx0 < x < bx1 and by0 < y < by1 for bx0, by0, bx1, by1 in solid):
            return False
        return point_in_polygon(x, y, room.outline) and world.is_free(x, y)

    for k, room in enumerate(scene.rooms):
        x0, y0, x1, y1 = _bbox(room.outline)
        i0, i1 = math.ceil(x0 / GRID - 1e-9), math.floor(x1 / GRID + 1e-9)
        j0, j1 = math.ceil(y0 / GRID - 1e-9), math.floor(y1 / GRID + 1e-9)
        if not any(free(i * GRID, j * GRID) for i in range(i0, i1 + 1) for j in range(j0, j1 + 1)):
            ck.fail(f"rooms[{k}]", f"no lattice position in the {room.category} where the agent's body "
                                   f"(radius {world.agent_radius} m) fits clear of walls and furniture")


def _check_on_host(ck: _Checker, path: str, obj: Box, host: Box, tol: float = 1e-6) -> None:
    """An object on furniture stands on its top, within its footprint."""
    if abs(obj.z[0] - host.z[1]) > tol:
        ck.fail(f"{path}.z", f"base {obj.z[0]!r} is not the top {host.z[1]!r} of its furniture {host.id!r}")
    (ox0, oy0, ox1, oy1), (hx0, hy0, hx1, hy1) = obj.bounds, host.bounds
    if ox0 < hx0 - tol or oy0 < hy0 - tol or ox1 > hx1 + tol or oy1 > hy1 + tol:
        ck.fail(f"{path}.center", f"footprint {list(obj.bounds)} is not on its furniture {host.id!r} {list(host.bounds)}")


def _list(ck: _Checker, d: dict, key: str) -> list:
    v = ck.get(d, key, "")
    if not isinstance(v, list):
        ck.fail(key, f"expected a list, got {type(v).__name__}")
    return v


def load_scene_file(path: str | Path) -> Scene:
    """Load and validate one scene file."""
    path = Path(path)
    if not path.is_file():
        raise SceneError(f"{path}: scene file not found")
    try:
        d = json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise SceneError(f"{path}: not valid JSON (line {e.lineno}, column {e.colno}: {e.msg})") from None
    return scene_from_dict(d, source=str(path))


_CACHE: dict[str, Scene] = {}


def scene_ids(scenes_dir: Path = SCENES_DIR) -> list[str]:
    return sorted(p.stem for p in Path(scenes_dir).glob("*.json"))


def load_scene(scene_id: str, scenes_dir: Path = SCENES_DIR) -> Scene:
    """Load a committed scene by id (cached). Unknown or unsafe ids are a clear error."""
    check_scene_id(scene_id)
    key = f"{scenes_dir}/{scene_id}"
    if key not in _CACHE:
        path = Path(scenes_dir) / f"{scene_id}.json"
        if not path.is_file():
            known = scene_ids(scenes_dir)
            hint = f" (known: {known[0]} .. {known[-1]}, {len(known)} scenes)" if known else ""
            raise SceneError(f"unknown scene {scene_id!r}: no file {path}{hint}")
        scene = load_scene_file(path)
        if scene.id != scene_id:
            raise SceneError(f"{path}: field 'id': {scene.id!r} does not match the file name {scene_id!r}")
        _CACHE[key] = scene
    return _CACHE[key]
