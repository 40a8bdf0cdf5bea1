"""The seeded procedural room generator that made ``data/scenes/`` (docs/design.md, "The world").

``generate_scene(category, index)`` builds one room from the seed :func:`scene_seed` gives; the
same call always returns the same scene, so the committed JSON files are reproducible::

    python -m ultra_lite.world.scene_generator          # write data/scenes/*.json and data/splits.json
    python -m ultra_lite.world.scene_generator --check  # verify the committed files byte for byte

A room is a rectangle or an L (a rectangle minus a corner), 2.5-7 m a side, every vertex on the
0.25 m lattice, with a wall along every outline edge. Furniture typical of the category stands
mostly against the walls (some pieces beside or in front of another); target objects of the
category (``TARGETS``) stand on furniture or on the floor. An attempt is kept only when

* the reachable positions are within ``REACHABLE_RANGE`` and at least ``MIN_CONNECTED`` of the
  free positions are in the reachable component (furniture does not cut the room in two);
* there are at least 3 target classes, some on furniture and some on the floor;
* every target instance is visible (:mod:`.visibility`) from at least one reachable pose, within
  ``ACCEPT_VISIBILITY`` = 1.0 m (stricter than the success test's 1.5 m, so a scene accepted here
  is also fine for the env; 1.0 m is the value the committed scenes were generated with);

otherwise the generator draws again from the same random stream. Apartments join one room of each
category, in a 2x2 block, by doorways 0.9 m wide.

All geometry is computed in integer centimetres and converted to metres only when the Scene is
built, so the files do not depend on floating-point rounding. Randomness comes from one
``numpy.random.default_rng(seed)`` per scene, never the global generator.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .graph import PoseGraph
from .lattice import GRID
from .scene import APARTMENT, CATEGORIES, SCENES_DIR, Box, Room, Scene, point_in_polygon
from .visibility import visibility_table

SCENES_PER_CATEGORY = 30
NUM_APARTMENTS = 10
WALL_HEIGHT = 2.5
REACHABLE_RANGE = (60, 800)
"""Allowed number of reachable lattice positions of a single room."""
APARTMENT_REACHABLE_MIN_PER_ROOM = 30
MIN_CONNECTED = 0.9
"""Share of the free positions that must be reachable."""
MAX_ATTEMPTS = 200
ACCEPT_VISIBILITY = 1.0
"""Visibility distance (m) of the acceptance test: every target must be seen this close from some pose."""
DOOR_WIDTH_CM = 90

_GRID_CM = round(GRID * 100)  # 25
_STEP_CM = 5  # furniture and objects snap to 5 cm

# Fixed colour per target class (RGB 0-255): the camera and the map draw instances in these.
CLASS_COLORS: dict[str, tuple[int, int, int]] = {
    "AlarmClock": (255, 64, 64),
    "Book": (64, 96, 255),
    "Bowl": (255, 160, 32),
    "Box": (168, 144, 8),
    "CoffeeMaker": (40, 40, 40),
    "Fridge": (152, 232, 248),
    "GarbageCan": (60, 140, 60),
    "HousePlant": (32, 200, 64),
    "Lamp": (255, 240, 96),
    "Laptop": (144, 128, 184),
    "LightSwitch": (248, 248, 152),
    "Microwave": (72, 96, 128),
    "Pillow": (240, 128, 200),
    "Sink": (88, 216, 248),
    "SoapBottle": (160, 64, 220),
    "Television": (8, 16, 48),
    "Toaster": (200, 60, 20),
    "ToiletPaper": (248, 144, 232),
}
"""A fixed colour per target class (every class of ``ALL_TARGETS``), chosen (commit e8f5b91) so that
each class keeps :data:`MIN_COLOR_DISTANCE` from everything else its room categories show."""

MIN_COLOR_DISTANCE = 70.0
"""Least Euclidean RGB distance (0-255 levels) between a target class's colour and every furniture
colour, wall, floor tone, baseboard and ceiling colour of each category it appears in, and every
other target class of that category (``tests/test_world_scene_generator.py`` checks it over
:data:`FURNITURE`, :data:`OBJECTS` and the camera's palettes). Floors count as the segment between
their two checker tones (the camera blends them with distance); a class is also compared lit as a
box top (x1.15, clipped at 255) against the backgrounds and lit furniture tops, which is what made
the earlier white ToiletPaper and LightSwitch one colour with the toilet."""

FURNITURE_COLORS: dict[str, tuple[int, int, int]] = {
    "counter": (150, 110, 80),
    "cabinet": (120, 80, 50),
    "table": (170, 130, 90),
    "sofa": (90, 60, 120),
    "tv_stand": (70, 50, 40),
    "coffee_table": (140, 100, 60),
    "shelves": (110, 90, 70),
    "armchair": (120, 70, 70),
    "bed": (80, 110, 150),
    "nightstand": (130, 95, 65),
    "desk": (100, 80, 60),
    "wardrobe": (90, 70, 55),
    "tub": (200, 210, 215),
    "vanity": (160, 150, 140),
    "toilet": (230, 230, 225),
}
"""A fixed colour per furniture kind."""


@dataclass(frozen=True)
class FurnitureSpec:
    """A furniture kind and how it is placed. Lengths in cm, ranges inclusive, step 5 cm."""

    kind: str
    width: tuple[int, int]
    """Extent along the wall it stands against (or along x when free-standing)."""
    depth: tuple[int, int]
    """Extent away from the wall."""
    height: int
    place: str
    """``"wall"``, ``"beside:<kind>"`` (against the same wall, next to it) or ``"front:<kind>"``."""
    count: tuple[int, int]


@dataclass(frozen=True)
class ObjectSpec:
    """A target class and where instances may go. Lengths in cm."""

    cls: str
    width: tuple[int, int]
    depth: tuple[int, int]
    height: tuple[int, int]
    hosts: tuple[str, ...] = ()
    """Furniture kinds it may stand on."""
    floor: str | None = None
    """``"wall"`` (on the floor against a wall), ``"beside:<kind>"``, ``"switch"`` (on a wall at
    light-switch height) or None."""
    host_share: float = 1.0
    """Probability of standing on a host when both a host and the floor are possible."""
    max_count: int = 1


FURNITURE: dict[str, tuple[FurnitureSpec, ...]] = {
    "kitchen": (
        FurnitureSpec("counter", (120, 240), (60, 60), 90, "wall", (1, 2)),
        FurnitureSpec("cabinet", (60, 100), (60, 60), 210, "wall", (0, 1)),
        FurnitureSpec("table", (80, 140), (80, 100), 75, "free", (0, 1)),
    ),
    "living_room": (
        FurnitureSpec("sofa", (160, 240), (85, 85), 80, "wall", (1, 1)),
        FurnitureSpec("tv_stand", (100, 180), (45, 45), 50, "wall", (1, 1)),
        FurnitureSpec("coffee_table", (80, 120), (50, 70), 45, "front:sofa", (0, 1)),
        FurnitureSpec("shelves", (80, 140), (35, 35), 190, "wall", (0, 2)),
        FurnitureSpec("armchair", (75, 85), (80, 80), 80, "wall", (0, 1)),
    ),
    "bedroom": (
        FurnitureSpec("bed", (120, 180), (190, 210), 55, "wall", (1, 1)),
        FurnitureSpec("nightstand", (45, 45), (40, 40), 55, "beside:bed", (1, 2)),
        FurnitureSpec("desk", (100, 140), (60, 60), 75, "wall", (0, 1)),
        FurnitureSpec("wardrobe", (100, 180), (60, 60), 200, "wall", (0, 1)),
    ),
    "bathroom": (
        FurnitureSpec("vanity", (80, 120), (50, 50), 85, "wall", (1, 1)),
        FurnitureSpec("toilet", (40, 40), (65, 65), 75, "wall", (1, 1)),
        FurnitureSpec("tub", (150, 170), (70, 80), 55, "wall", (0, 1)),
    ),
}

OBJECTS: dict[str, tuple[ObjectSpec, ...]] = {
    "kitchen": (
        ObjectSpec("Toaster", (30, 30), (20, 20), (20, 20), hosts=("counter",)),
        ObjectSpec("Microwave", (50, 50), (35, 35), (30, 30), hosts=("counter",)),
        ObjectSpec("Fridge", (70, 80), (70, 70), (180, 180), floor="wall"),
        ObjectSpec("CoffeeMaker", (25, 25), (30, 30), (35, 35), hosts=("counter",)),
        ObjectSpec("GarbageCan", (35, 35), (35, 35), (60, 60), floor="wall"),
        ObjectSpec(
            "Box", (30, 45), (30, 40), (25, 40), hosts=("table",), floor="wall", host_share=0.3, max_count=2
        ),
        ObjectSpec("Bowl", (20, 20), (20, 20), (8, 8), hosts=("counter", "table"), max_count=2),
    ),
    "living_room": (
        ObjectSpec("Pillow", (45, 45), (15, 15), (35, 35), hosts=("sofa", "armchair"), max_count=2),
        ObjectSpec("Laptop", (35, 35), (25, 25), (3, 3), hosts=("coffee_table", "tv_stand", "sofa")),
        ObjectSpec("Television", (90, 120), (12, 12), (60, 60), hosts=("tv_stand",)),
        ObjectSpec("GarbageCan", (35, 35), (35, 35), (60, 60), floor="wall"),
        ObjectSpec("Box", (30, 45), (30, 40), (25, 40), floor="wall", max_count=2),
        ObjectSpec("Bowl", (20, 20), (20, 20), (8, 8), hosts=("coffee_table", "tv_stand")),
    ),
    "bedroom": (
        ObjectSpec("HousePlant", (35, 45), (35, 45), (60, 100), floor="wall"),
        ObjectSpec(
            "Lamp", (25, 30), (25, 30), (45, 150), hosts=("nightstand", "desk"), floor="wall", host_share=0.7
        ),
        ObjectSpec("Book", (20, 20), (15, 15), (4, 4), hosts=("nightstand", "desk", "bed"), max_count=2),
        ObjectSpec("AlarmClock", (15, 15), (8, 8), (10, 10), hosts=("nightstand", "desk")),
    ),
    "bathroom": (
        ObjectSpec("Sink", (45, 55), (35, 40), (15, 15), hosts=("vanity",)),
        ObjectSpec(
            "ToiletPaper",
            (12, 12),
            (12, 12),
            (12, 12),
            hosts=("toilet",),
            floor="beside:toilet",
            host_share=0.3,
        ),
        ObjectSpec("SoapBottle", (8, 8), (8, 8), (20, 20), hosts=("vanity", "tub"), max_count=2),
        ObjectSpec("LightSwitch", (8, 8), (2, 2), (12, 12), floor="switch"),
    ),
}

ROOM_SIDES_CM = {
    "kitchen": (300, 600),
    "living_room": (400, 700),
    "bedroom": (300, 550),
    "bathroom": (250, 400),
}
"""Side length range (cm) of a single room of each category; within the 2.5-7 m of docs/design.md, "The world"."""
L_SHARE = 0.45
"""Share of single rooms that are L-shaped."""
SWITCH_Z_CM = (120, 132)

Rect = tuple[int, int, int, int]
"""(xmin, ymin, xmax, ymax) in cm."""


def scene_seed(category: str, index: int) -> int:
    """The seed of scene ``<category>_<index>``: 1000 * (category number + 1) + index."""
    order = CATEGORIES + (APARTMENT,)
    if category not in order:
        raise ValueError(f"category={category!r} is not one of {order}")
    return 1000 * (order.index(category) + 1) + int(index)


def scene_id(category: str, index: int) -> str:
    return f"{category}_{index:02d}"


# --------------------------------------------------------------------------- geometry helpers


def _overlap(a: Rect, b: Rect, gap: int = 0) -> bool:
    """Whether the interiors of a and b, each grown by ``gap``, intersect."""
    return a[0] < b[2] + gap and b[0] < a[2] + gap and a[1] < b[3] + gap and b[1] < a[3] + gap


def _rect_inside(r: Rect, outline: list[tuple[int, int]]) -> bool:
    """Whether rectangle r lies in the rectilinear polygon (no edge cuts its interior)."""
    cx, cy = (r[0] + r[2]) / 2, (r[1] + r[3]) / 2
    if not point_in_polygon(cx, cy, outline):
        return False
    n = len(outline)
    for k in range(n):
        (x0, y0), (x1, y1) = outline[k], outline[(k + 1) % n]
        if y0 == y1 and r[1] < y0 < r[3] and min(x0, x1) < r[2] and max(x0, x1) > r[0]:
            return False
        if x0 == x1 and r[0] < x0 < r[2] and min(y0, y1) < r[3] and max(y0, y1) > r[1]:
            return False
    return True


@dataclass(frozen=True)
class _Edge:
    """An outline edge a -> b (counter-clockwise, so the room is on the left)."""

    a: tuple[int, int]
    u: tuple[int, int]
    """Unit direction along the edge."""
    length: int

    @property
    def n(self) -> tuple[int, int]:
        """Inward unit normal."""
        return (-self.u[1], self.u[0])

    def rect(self, s0: int, s1: int, t0: int, t1: int) -> Rect:
        """The box of points a + s u + t n for s in [s0, s1], t in [t0, t1]."""
        (ax, ay), (ux, uy), (nx, ny) = self.a, self.u, self.n
        xs = [ax + s * ux + t * nx for s in (s0, s1) for t in (t0, t1)]
        ys = [ay + s * uy + t * ny for s in (s0, s1) for t in (t0, t1)]
        return (min(xs), min(ys), max(xs), max(ys))


def _edges(outline: list[tuple[int, int]]) -> list[_Edge]:
    out = []
    for k, a in enumerate(outline):
        b = outline[(k + 1) % len(outline)]
        length = abs(b[0] - a[0]) + abs(b[1] - a[1])
        u = ((b[0] - a[0]) // length, (b[1] - a[1]) // length)
        out.append(_Edge(a, u, length))
    return out


def _rect_outline(x0: int, y0: int, x1: int, y1: int) -> list[tuple[int, int]]:
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


def _l_outline(w: int, d: int, nw: int, nd: int, corner: int) -> list[tuple[int, int]]:
    """A w x d rectangle without an nw x nd notch at a corner (0..3 = BL, BR, TR, TL), CCW."""
    return [
        [(nw, 0), (w, 0), (w, d), (0, d), (0, nd), (nw, nd)],
        [(0, 0), (w - nw, 0), (w - nw, nd), (w, nd), (w, d), (0, d)],
        [(0, 0), (w, 0), (w, d - nd), (w - nw, d - nd), (w - nw, d), (0, d)],
        [(0, 0), (w, 0), (w, d), (nw, d), (nw, d - nd), (0, d - nd)],
    ][corner]


def _walls(outlines: list[list[tuple[int, int]]], doors: list[tuple[str, int, int, int]]) -> list:
    """Wall segments (cm) along every outline edge, shared edges once, doorways left open.

    ``doors``: (axis, line, start, end): axis ``"h"`` is the line y = line, x in [start, end];
    ``"v"`` is x = line. Returns segments sorted: horizontal lines by y, then vertical by x.
    """
    lines: dict[tuple[str, int], list[tuple[int, int]]] = {}
    for outline in outlines:
        for k, (x0, y0) in enumerate(outline):
            x1, y1 = outline[(k + 1) % len(outline)]
            key, span = (
                (("h", y0), (min(x0, x1), max(x0, x1)))
                if y0 == y1
                else (("v", x0), (min(y0, y1), max(y0, y1)))
            )
            lines.setdefault(key, []).append(span)
    segments = []
    for axis, line in sorted(lines, key=lambda k: (k[0] != "h", k[1])):
        spans = _union(lines[(axis, line)])
        for d_axis, d_line, d0, d1 in doors:
            if (d_axis, d_line) == (axis, line):
                spans = [piece for s in spans for piece in _subtract(s, (d0, d1))]
        for s0, s1 in spans:
            segments.append(((s0, line), (s1, line)) if axis == "h" else ((line, s0), (line, s1)))
    return segments


def _union(spans: list[tuple[int, int]]) -> list[tuple[int, int]]:
    out: list[list[int]] = []
    for s0, s1 in sorted(spans):
        if out and s0 <= out[-1][1]:
            out[-1][1] = max(out[-1][1], s1)
        else:
            out.append([s0, s1])
    return [(a, b) for a, b in out]


def _subtract(span: tuple[int, int], hole: tuple[int, int]) -> list[tuple[int, int]]:
    (a, b), (h0, h1) = span, hole
    if h1 <= a or h0 >= b:
        return [span]
    return [p for p in ((a, h0), (h1, b)) if p[1] > p[0]]


def _snap(rng: np.random.Generator, lo: int, hi: int, step: int = _STEP_CM) -> int:
    """A random multiple of ``step`` in [lo, hi]; ``lo`` itself when no multiple lies there."""
    lo_k, hi_k = -(-lo // step), hi // step
    return int(rng.integers(lo_k, hi_k + 1)) * step if hi_k >= lo_k else lo


# --------------------------------------------------------------------------- furnishing a room


@dataclass
class _Item:
    kind: str
    rect: Rect
    z: tuple[int, int]
    on: int | None = None
    """Index of the host furniture (objects only)."""
    edge: int | None = None
    """Index of the outline edge it stands against (None when not against a wall)."""
    s: tuple[int, int] = (0, 0)
    """Span along that edge, cm from its start."""
    t: tuple[int, int] = (0, 0)
    """Span away from the wall (inward), cm."""


@dataclass
class _Room:
    """A room being furnished: its outline and what is in it (cm)."""

    category: str
    outline: list[tuple[int, int]]
    keepout: list[Rect] = field(default_factory=list)
    furniture: list[_Item] = field(default_factory=list)
    objects: list[_Item] = field(default_factory=list)

    def __post_init__(self):
        self.edges = _edges(self.outline)

    def fits(self, r: Rect, gap: int = 0) -> bool:
        """Inside the room, clear of doorways, furniture and floor objects."""
        if not _rect_inside(r, self.outline):
            return False
        blocked = (
            self.keepout + [f.rect for f in self.furniture] + [o.rect for o in self.objects if o.on is None]
        )
        return not any(_overlap(r, b, gap) for b in blocked)


def _place_on_wall(
    rng, room: _Room, w: int, d: int, tries: int = 40
) -> tuple[Rect, int, tuple, tuple] | None:
    """A w x d box flush against a random wall; returns (rect, edge, s-span, t-span) or None."""
    choices = [k for k, e in enumerate(room.edges) if e.length >= w]
    if not choices:
        return None
    for _ in range(tries):
        k = choices[int(rng.integers(len(choices)))]
        s0 = _snap(rng, 0, room.edges[k].length - w)
        r = room.edges[k].rect(s0, s0 + w, 0, d)
        if room.fits(r):
            return r, k, (s0, s0 + w), (0, d)
    return None


def _place_relative(rng, room: _Room, anchor: _Item, w: int, d: int, how: str) -> tuple | None:
    """Beside the anchor against the same wall (a nightstand) or in front of it (a coffee table).

    Returns (rect, edge, s-span, t-span) as :func:`_place_on_wall`, or None.
    """
    edge = room.edges[anchor.edge]
    if how == "beside":
        gap = 5
        options = [(anchor.s[0] - gap - w, anchor.s[0] - gap), (anchor.s[1] + gap, anchor.s[1] + gap + w)]
        for o in rng.permutation(2):
            s0, s1 = options[int(o)]
            if s0 >= 0 and s1 <= edge.length and room.fits(r := edge.rect(s0, s1, 0, d)):
                return r, anchor.edge, (s0, s1), (0, d)
        return None
    # In front: centred on the anchor (half-width snapped to 5 cm), 40-50 cm out, 30 cm to spare.
    s0 = (anchor.s[0] + anchor.s[1]) // 2 - (w // 2) // _STEP_CM * _STEP_CM
    t0 = anchor.t[1] + _snap(rng, 40, 50)
    r = edge.rect(s0, s0 + w, t0, t0 + d)
    return (r, None, (s0, s0 + w), (t0, t0 + d)) if room.fits(r, gap=30) else None


def _place_free(rng, room: _Room, w: int, d: int, tries: int = 40) -> Rect | None:
    """A free-standing box with 60 cm of floor around it (so the agent can walk round)."""
    xs = [p[0] for p in room.outline]
    ys = [p[1] for p in room.outline]
    clear = 60
    for _ in range(tries):
        x0 = _snap(rng, min(xs) + clear, max(xs) - clear - w)
        y0 = _snap(rng, min(ys) + clear, max(ys) - clear - d)
        r = (x0, y0, x0 + w, y0 + d)
        grown = (x0 - clear, y0 - clear, x0 + w + clear, y0 + d + clear)
        if _rect_inside(grown, room.outline) and room.fits(r, gap=clear):
            return r
    return None


def _add_furniture(rng, room: _Room) -> None:
    for spec in FURNITURE[room.category]:
        count = int(rng.integers(spec.count[0], spec.count[1] + 1))
        for _ in range(count):
            w = _snap(rng, *spec.width)
            d = _snap(rng, *spec.depth)
            placed = _place_furniture(rng, room, spec, w, d)
            if placed is None:
                continue
            r, edge, s, t = placed
            room.furniture.append(_Item(spec.kind, r, (0, spec.height), edge=edge, s=s, t=t))


def _place_furniture(rng, room: _Room, spec: FurnitureSpec, w: int, d: int):
    if spec.place == "wall":
        return _place_on_wall(rng, room, w, d)
    if spec.place == "free":
        r = _place_free(rng, room, w, d)
        return None if r is None else (r, None, (0, 0), (0, 0))
    how, anchor_kind = spec.place.split(":")
    anchors = [f for f in room.furniture if f.kind == anchor_kind and f.edge is not None]
    for k in rng.permutation(len(anchors)):
        placed = _place_relative(rng, room, anchors[int(k)], w, d, how)
        if placed is not None:
            return placed
    return None


def _choose_classes(rng, category: str) -> list[ObjectSpec]:
    """A random subset of the category's classes, at least 3, with a floor and a host class."""
    specs = OBJECTS[category]
    while True:
        n = int(rng.integers(3, len(specs) + 1))
        chosen = [specs[int(k)] for k in rng.permutation(len(specs))[:n]]
        if any(s.floor for s in chosen) and any(s.hosts for s in chosen):
            return chosen


def _add_objects(rng, room: _Room) -> None:
    for spec in _choose_classes(rng, room.category):
        for _ in range(int(rng.integers(1, spec.max_count + 1))):
            w = _snap(rng, *spec.width)
            d = _snap(rng, *spec.depth)
            h = _snap(rng, *spec.height)
            hosts = [k for k, f in enumerate(room.furniture) if f.kind in spec.hosts]
            on_host = bool(hosts) and (spec.floor is None or rng.random() < spec.host_share)
            item = _place_on_host(rng, room, hosts, spec.cls, w, d, h) if on_host else None
            if item is None and spec.floor is not None:
                item = _place_on_floor(rng, room, spec, w, d, h)
            if item is not None:
                room.objects.append(item)


def _place_on_host(rng, room: _Room, hosts: list[int], cls: str, w: int, d: int, h: int, tries: int = 20):
    """On top of a random host, fully on it, clear of what already stands there."""
    margin = 3
    for _ in range(tries):
        k = hosts[int(rng.integers(len(hosts)))]
        fx0, fy0, fx1, fy1 = room.furniture[k].rect
        # Lay the object's long side along the host's long side.
        ow, od = (w, d) if (fx1 - fx0) >= (fy1 - fy0) else (d, w)
        if fx1 - fx0 < ow + 2 * margin or fy1 - fy0 < od + 2 * margin:
            continue
        x0 = int(rng.integers(fx0 + margin, fx1 - margin - ow + 1))
        y0 = int(rng.integers(fy0 + margin, fy1 - margin - od + 1))
        r = (x0, y0, x0 + ow, y0 + od)
        if any(o.on == k and _overlap(r, o.rect, margin) for o in room.objects):
            continue
        top = room.furniture[k].z[1]
        return _Item(cls, r, (top, top + h), on=k)
    return None


def _place_on_floor(rng, room: _Room, spec: ObjectSpec, w: int, d: int, h: int):
    """On the floor (``on`` null) against a wall, beside its anchor if it has one, or a switch."""
    if spec.floor == "switch":
        placed = _place_on_wall(rng, room, w, d)
        return None if placed is None else _Item(spec.cls, placed[0], SWITCH_Z_CM)
    if spec.floor.startswith("beside:"):
        anchors = [f for f in room.furniture if f.kind == spec.floor.split(":")[1] and f.edge is not None]
        for k in rng.permutation(len(anchors)):
            placed = _place_relative(rng, room, anchors[int(k)], w, d, "beside")
            if placed is not None:
                return _Item(spec.cls, placed[0], (0, h))
    placed = _place_on_wall(rng, room, w, d)
    return None if placed is None else _Item(spec.cls, placed[0], (0, h))


# --------------------------------------------------------------------------- outlines


def _room_outline(rng, category: str) -> list[tuple[int, int]]:
    lo, hi = ROOM_SIDES_CM[category]
    w = _snap(rng, lo, hi, _GRID_CM)
    d = _snap(rng, lo, hi, _GRID_CM)
    if min(w, d) >= 350 and rng.random() < L_SHARE:
        nw = _snap(rng, 100, w - 200, _GRID_CM)
        nd = _snap(rng, 100, d - 200, _GRID_CM)
        return _l_outline(w, d, nw, nd, int(rng.integers(4)))
    return _rect_outline(0, 0, w, d)


def _door_keepout(axis: str, line: int, d0: int, d1: int) -> Rect:
    """The floor on both sides of a doorway that furniture must leave clear."""
    along, depth = 20, 90
    if axis == "h":
        return (d0 - along, line - depth, d1 + along, line + depth)
    return (line - depth, d0 - along, line + depth, d1 + along)


def _apartment_plan(rng) -> tuple[list[tuple[str, list]], list[tuple[str, int, int, int]]]:
    """Four rectangular rooms in a 2x2 block, and the doorways joining them.

    Left column width a, right b; the left column splits at y = c1, the right at y = c2. Doors:
    bottom-top in each column, and one or two between the columns.
    """
    g = _GRID_CM
    a, b = _snap(rng, 300, 500, g), _snap(rng, 300, 500, g)
    height = _snap(rng, 600, 900, g)
    c1, c2 = _snap(rng, 300, height - 300, g), _snap(rng, 300, height - 300, g)
    rects = [(0, 0, a, c1), (0, c1, a, height), (a, 0, a + b, c2), (a, c2, a + b, height)]
    cats = [CATEGORIES[int(k)] for k in rng.permutation(len(CATEGORIES))]
    rooms = [(cat, _rect_outline(*r)) for cat, r in zip(cats, rects)]

    def door(axis, line, lo, hi):
        d0 = _snap(rng, lo + 50, hi - 50 - DOOR_WIDTH_CM, g)
        return (axis, line, d0, d0 + DOOR_WIDTH_CM)

    doors = [door("h", c1, 0, a), door("h", c2, a, a + b)]
    cross = [(0, min(c1, c2)), (max(c1, c2), height)]
    first = int(rng.integers(2))
    doors.append(door("v", a, *cross[first]))
    if rng.random() < 0.5:
        doors.append(door("v", a, *cross[1 - first]))
    return rooms, doors


# --------------------------------------------------------------------------- building and checking


def _to_scene(sid: str, category: str, seed: int, rooms: list[_Room], doors: list) -> Scene:
    """Convert the cm layout to a Scene (metres), naming boxes ``<kind>_<n>`` per kind."""
    counts: dict[str, int] = {}

    def new_id(kind: str) -> str:
        counts[kind] = counts.get(kind, 0) + 1
        return f"{kind}_{counts[kind] - 1}"

    def box(item: _Item, color, on: str | None) -> Box:
        x0, y0, x1, y1 = item.rect
        return Box(
            new_id(item.kind),
            item.kind,
            ((x0 + x1) / 200, (y0 + y1) / 200),
            ((x1 - x0) / 100, (y1 - y0) / 100),
            (item.z[0] / 100, item.z[1] / 100),
            color,
            on,
        )

    furniture, objects = [], []
    for room in rooms:
        boxes = [box(f, FURNITURE_COLORS[f.kind], None) for f in room.furniture]
        furniture += boxes
        objects += [
            box(o, CLASS_COLORS[o.kind], None if o.on is None else boxes[o.on].id) for o in room.objects
        ]
    walls = tuple(
        ((a[0] / 100, a[1] / 100), (b[0] / 100, b[1] / 100))
        for a, b in _walls([r.outline for r in rooms], doors)
    )
    return Scene(
        sid,
        category,
        seed,
        WALL_HEIGHT,
        tuple(Room(r.category, tuple((x / 100, y / 100) for x, y in r.outline)) for r in rooms),
        walls,
        tuple(furniture),
        tuple(objects),
    )


def _layout_ok(rooms: list[_Room]) -> bool:
    """Cheap checks before the pose graph: classes, and objects both on furniture and floor."""
    for room in rooms:
        objs = room.objects
        if len({o.kind for o in objs}) < 3:
            return False
        if not any(o.on is None for o in objs) or not any(o.on is not None for o in objs):
            return False
    return True


def scene_problems(scene: Scene, graph: PoseGraph | None = None) -> list[str]:
    """What makes a scene unacceptable to the generator (empty when it is fine)."""
    graph = graph or PoseGraph(scene)
    problems = []
    n = graph.num_positions
    if scene.category == APARTMENT:
        for room in scene.rooms:
            xs, ys = [p[0] for p in room.outline], [p[1] for p in room.outline]
            x, y = graph.positions[:, 0] * GRID, graph.positions[:, 1] * GRID
            inside = (x > min(xs)) & (x < max(xs)) & (y > min(ys)) & (y < max(ys))
            if inside.sum() < APARTMENT_REACHABLE_MIN_PER_ROOM:
                problems.append(f"{room.category}: {int(inside.sum())} reachable positions")
    elif not REACHABLE_RANGE[0] <= n <= REACHABLE_RANGE[1]:
        problems.append(f"{n} reachable positions, outside {REACHABLE_RANGE}")
    if n < MIN_CONNECTED * len(graph.free_cells):
        problems.append(f"only {n} of {len(graph.free_cells)} free positions are connected")
    if not problems:
        objects = list(scene.objects)
        seen = visibility_table(scene, graph.positions * GRID, objects, ACCEPT_VISIBILITY).any(axis=(0, 1, 2))
        problems += [f"{o.id} is visible from no reachable pose" for o, s in zip(objects, seen) if not s]
    return problems


def _attempt(rng, category: str) -> tuple[list[_Room], list]:
    if category == APARTMENT:
        plan, doors = _apartment_plan(rng)
        keepout = [_door_keepout(*d) for d in doors]
        rooms = [_Room(cat, outline, keepout=list(keepout)) for cat, outline in plan]
    else:
        rooms, doors = [_Room(category, _room_outline(rng, category))], []
    for room in rooms:
        _add_furniture(rng, room)
        _add_objects(rng, room)
    return rooms, doors


def _generate(category: str, index: int) -> Scene:
    seed = scene_seed(category, index)
    rng = np.random.default_rng(seed)
    sid = scene_id(category, index)
    for _ in range(MAX_ATTEMPTS):
        rooms, doors = _attempt(rng, category)
        if not _layout_ok(rooms):
            continue
        scene = _to_scene(sid, category, seed, rooms, doors)
        if not scene_problems(scene):
            return scene
    raise RuntimeError(f"{sid}: no acceptable layout in {MAX_ATTEMPTS} attempts (seed {seed})")


def generate_scene(category: str, index: int) -> Scene:
    """The single room ``<category>_<index>`` (category one of CATEGORIES), deterministic."""
    if category not in CATEGORIES:
        raise ValueError(f"category={category!r} is not one of {CATEGORIES}")
    return _generate(category, index)


def generate_apartment(index: int) -> Scene:
    """The apartment ``apartment_<index>``: one room of each category joined by doorways."""
    return _generate(APARTMENT, index)


def all_scene_specs() -> list[tuple[str, int]]:
    """(category, index) of every committed scene, in file-name order."""
    specs = [(c, k) for c in CATEGORIES for k in range(SCENES_PER_CATEGORY)]
    return specs + [(APARTMENT, k) for k in range(NUM_APARTMENTS)]


def generate(category: str, index: int) -> Scene:
    return generate_apartment(index) if category == APARTMENT else generate_scene(category, index)


def write_all(out_dir: Path = SCENES_DIR) -> list[Path]:
    """Write every scene's JSON to ``out_dir``; returns the paths written."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for category, index in all_scene_specs():
        path = out_dir / f"{scene_id(category, index)}.json"
        path.write_text(generate(category, index).to_json())
        paths.append(path)
    return paths


def check_all(out_dir: Path = SCENES_DIR) -> list[str]:
    """Ids whose committed file differs from what the generator makes (or is missing)."""
    bad = []
    for category, index in all_scene_specs():
        path = Path(out_dir) / f"{scene_id(category, index)}.json"
        if not path.is_file() or path.read_text() != generate(category, index).to_json():
            bad.append(scene_id(category, index))
    return bad


def main(argv: list[str] | None = None) -> int:
    from .splits import SPLITS_PATH, make_splits, splits_json

    parser = argparse.ArgumentParser(
        prog="python -m ultra_lite.world.scene_generator", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--check", action="store_true", help="verify the committed files instead of writing")
    parser.add_argument("--out", type=Path, default=SCENES_DIR, help="scene directory")
    args = parser.parse_args(argv)
    splits_path = args.out.parent / SPLITS_PATH.name
    if args.check:
        bad = check_all(args.out)
        if not splits_path.is_file() or splits_path.read_text() != splits_json(make_splits()):
            bad.append(str(splits_path))
        print(
            "all scene files match the generator"
            if not bad
            else f"differ from the generator: {', '.join(bad)}"
        )
        return 1 if bad else 0
    paths = write_all(args.out)
    splits_path.write_text(splits_json(make_splits()))
    print(f"wrote {len(paths)} scenes to {args.out} and {splits_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
