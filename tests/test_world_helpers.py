"""Small hand-made scenes shared by the world tests (no tests of its own)."""

from __future__ import annotations

from ultra_lite.world.scene import Box, Room, Scene


def rect_scene(
    w: float,
    d: float,
    furniture: tuple[Box, ...] = (),
    objects: tuple[Box, ...] = (),
    extra_walls: tuple = (),
    sid: str = "hand_made",
) -> Scene:
    """A w x d rectangular kitchen with walls along its outline (and any extra walls)."""
    outline = ((0.0, 0.0), (w, 0.0), (w, d), (0.0, d))
    walls = tuple((outline[k], outline[(k + 1) % 4]) for k in range(4)) + tuple(extra_walls)
    return Scene(sid, "kitchen", 0, 2.5, (Room("kitchen", outline),), walls, furniture, objects)


def box(bid: str, kind: str, x0: float, y0: float, x1: float, y1: float, z=(0.0, 0.9), on=None) -> Box:
    return Box(bid, kind, ((x0 + x1) / 2, (y0 + y1) / 2), (x1 - x0, y1 - y0), z, (100, 100, 100), on)
