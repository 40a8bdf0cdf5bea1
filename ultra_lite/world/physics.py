"""The pymunk world of a scene: what blocks the agent's body (docs/design.md, "The world").

Walls are static segments, furniture and floor-standing objects static boxes; the agent is a
kinematic circle of radius ``agent_radius`` (0.2 m). A position is free when the circle placed
there overlaps nothing (touching is allowed: a contact counts only when it penetrates by more
than ``TOUCH_EPS``, so that the 0.05 m furniture grid and the 0.25 m pose lattice never sit on a
floating-point tie) and its centre lies on the floor (the union of the room outlines).

A move is legal when the destination is free and the circle swept along the way penetrates
nothing: a shape query of a kinematic *capsule* (a pymunk Segment of the agent's radius from start
to destination, exactly the swept area). Not ``Space.segment_query`` with a radius: Chipmunk
walks its spatial index with the thin segment, so it misses a box whose bounding box lies within
the radius but off the segment (a diagonal step clipping a furniture corner).
"""

from __future__ import annotations

import numpy as np
import pymunk

from .lattice import GRID
from .scene import Scene, point_in_polygon

AGENT_RADIUS = 0.2
"""Radius of the agent's body in metres (docs/design.md, "The world")."""
TOUCH_EPS = 1e-6
"""Penetration in metres below which a contact is a touch, not a collision."""

_AGENT_CATEGORY = 0b1
# The agent's shapes see the scenery but never themselves or each other.
_AGENT_FILTER = pymunk.ShapeFilter(
    categories=_AGENT_CATEGORY, mask=pymunk.ShapeFilter.ALL_MASKS() ^ _AGENT_CATEGORY
)


def points_on_floor(scene: Scene, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Whether points lie on the floor: inside or on the boundary of some room outline.

    ``x``, ``y``: arrays of one shape; returns a bool array of that shape. The boundary counts
    as floor so that doorways (shared edges between rooms) are floor; outer boundaries are
    walls, which the body test rules out anyway.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    out = np.zeros(np.broadcast(x, y).shape, dtype=bool)
    for room in scene.rooms:
        out |= point_in_polygon(x, y, room.outline, boundary=True)
    return out


class World:
    """A scene's static geometry in a pymunk space, plus the agent's kinematic circle.

    Attributes: ``scene``, ``space`` (pymunk.Space), ``agent_body``, ``agent_shape``,
    ``agent_radius``, and ``shape_owner`` mapping each static shape to the id of what it stands
    for (``"wall[3]"``, ``"bed_0"``, ``"GarbageCan_1"``), for error messages.
    """

    def __init__(self, scene: Scene, agent_radius: float = AGENT_RADIUS):
        self.scene = scene
        self.agent_radius = float(agent_radius)
        self.space = pymunk.Space()
        self.shape_owner: dict[pymunk.Shape, str] = {}
        static = self.space.static_body
        for k, (a, b) in enumerate(scene.walls):
            self._add(pymunk.Segment(static, a, b, 0.0), f"wall[{k}]")
        for box in scene.furniture + tuple(o for o in scene.objects if o.on is None):
            self._add(pymunk.Poly(static, box.corners()), box.id)
        self.agent_body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.agent_shape = pymunk.Circle(self.agent_body, self.agent_radius)
        self.agent_shape.filter = _AGENT_FILTER
        # The swept capsule of a move; its body stays at the origin, its endpoints are set per query.
        self._sweep_body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self._sweep_shape = pymunk.Segment(self._sweep_body, (0.0, 0.0), (GRID, 0.0), self.agent_radius)
        self._sweep_shape.filter = _AGENT_FILTER
        self.space.add(self.agent_body, self.agent_shape, self._sweep_body, self._sweep_shape)

    def _add(self, shape: pymunk.Shape, owner: str) -> None:
        self.space.add(shape)
        self.shape_owner[shape] = owner

    def on_floor(self, x: float, y: float) -> bool:
        """Whether (x, y) is inside or on the boundary of a room outline."""
        return any(point_in_polygon(x, y, room.outline, boundary=True) for room in self.scene.rooms)

    def blockers(self, x: float, y: float) -> list[str]:
        """Ids of what the agent's circle at (x, y) penetrates (walls as ``wall[k]``), sorted."""
        self.agent_body.position = (float(x), float(y))
        return self._penetrated(self.agent_shape)

    def _penetrated(self, shape: pymunk.Shape) -> list[str]:
        hits = self.space.shape_query(shape)
        return sorted(
            {
                self.shape_owner[h.shape]
                for h in hits
                if any(p.distance < -TOUCH_EPS for p in h.contact_point_set.points)
            }
        )

    def is_free(self, x: float, y: float) -> bool:
        """True when the agent's circle fits at (x, y) and (x, y) is on the floor."""
        return self.on_floor(x, y) and not self.blockers(x, y)

    def can_move(self, x0: float, y0: float, x1: float, y1: float) -> bool:
        """True when the circle can slide from (x0, y0) to (x1, y1) without hitting anything.

        The destination must be free and the capsule swept by the circle must penetrate nothing.
        """
        return self.is_free(x1, y1) and self.sweep_clear(x0, y0, x1, y1)

    def sweep_clear(self, x0: float, y0: float, x1: float, y1: float) -> bool:
        """True when the circle swept from (x0, y0) to (x1, y1) penetrates nothing."""
        self._sweep_shape.unsafe_set_endpoints((float(x0), float(y0)), (float(x1), float(y1)))
        return not self._penetrated(self._sweep_shape)
