"""The pose lattice and the action set, shared by every layer.

Conventions (also in ``environment.md``):

* Positions lie on a square grid of ``GRID = 0.25`` m: ``x = i * GRID``, ``y = j * GRID``.
* Headings are 8 multiples of 45 degrees, measured counter-clockwise from the +x axis
  (0 = east, 90 = north). ``RotateLeft`` adds 45 degrees, ``RotateRight`` subtracts 45.
* Horizons are camera pitches in {-30, 0, +30} degrees; positive looks *down*
  (AI2-THOR's sign). ``LookDown`` adds 30, ``LookUp`` subtracts 30. Episodes start at 0.
* ``MoveAhead`` moves to the neighbouring grid point in the heading's direction; at a diagonal
  heading that is the diagonal neighbour (0.354 m), as on AI2-THOR's 45-degree grid.

A pose is given to and reported by the public API as a tuple ``(x, y, heading, horizon)`` in
metres and degrees; internally it is the integer tuple ``(i, j, h, v)`` with ``h = heading/45``
and ``v = horizon/30 + 1`` (so ``v`` is 0, 1, 2).
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import NamedTuple

GRID = 0.25
"""Grid step in metres (SAVN's ``grid_size``)."""
NUM_HEADINGS = 8
HEADING_STEP_DEG = 45
HORIZONS_DEG = (-30, 0, 30)
HORIZON_STEP_DEG = 30

# MoveAhead displacement on the grid for each heading index h (0 = east, counter-clockwise).
HEADING_STEPS = ((1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1))


class Action(IntEnum):
    """The paper's six primitive actions (Section 4.1)."""

    MoveAhead = 0
    RotateLeft = 1
    RotateRight = 2
    LookUp = 3
    LookDown = 4
    Done = 5


NUM_ACTIONS = len(Action)


class LatticePose(NamedTuple):
    """A pose on the lattice as integers: grid cell (i, j), heading index h, horizon index v."""

    i: int
    j: int
    h: int
    v: int


class PoseError(ValueError):
    """A pose that is not on the lattice (or not reachable in a scene)."""


def _on_grid(value: float, step: float, field: str, pose) -> int:
    k = round(value / step)
    if not math.isfinite(value) or abs(k * step - value) > 1e-6:
        raise PoseError(f"pose {pose!r}: {field}={value!r} is not a multiple of {step}")
    return int(k)


def to_lattice(pose) -> LatticePose:
    """Convert ``(x, y, heading, horizon)`` in metres/degrees to a :class:`LatticePose`.

    Raises :class:`PoseError` naming the field when the pose is off the lattice.
    """
    if isinstance(pose, LatticePose):
        return pose
    try:
        x, y, heading, horizon = (float(c) for c in pose)
    except (TypeError, ValueError):
        raise PoseError(
            f"pose {pose!r}: expected a tuple (x, y, heading, horizon) of four numbers"
        ) from None
    i = _on_grid(x, GRID, "x", pose)
    j = _on_grid(y, GRID, "y", pose)
    h = _on_grid(heading, HEADING_STEP_DEG, "heading", pose) % NUM_HEADINGS
    if horizon not in HORIZONS_DEG:
        raise PoseError(f"pose {pose!r}: horizon={horizon!r} is not one of {HORIZONS_DEG}")
    v = HORIZONS_DEG.index(int(horizon))
    return LatticePose(i, j, h, v)


def from_lattice(p: LatticePose) -> tuple[float, float, int, int]:
    """Convert a :class:`LatticePose` to the public ``(x, y, heading, horizon)`` tuple."""
    return (p.i * GRID, p.j * GRID, p.h * HEADING_STEP_DEG, HORIZONS_DEG[p.v])


def heading_rad(h: int) -> float:
    """Heading index to radians (counter-clockwise from +x)."""
    return h * math.pi / 4.0


def apply_action_kinematics(p: LatticePose, action: int) -> LatticePose:
    """The pose an action *would* lead to, ignoring collisions (Done leaves it unchanged).

    Horizons saturate at -30/+30 (as in AI2-THOR a LookUp at the top does nothing).
    """
    a = Action(action)
    if a == Action.MoveAhead:
        di, dj = HEADING_STEPS[p.h]
        return LatticePose(p.i + di, p.j + dj, p.h, p.v)
    if a == Action.RotateLeft:
        return LatticePose(p.i, p.j, (p.h + 1) % NUM_HEADINGS, p.v)
    if a == Action.RotateRight:
        return LatticePose(p.i, p.j, (p.h - 1) % NUM_HEADINGS, p.v)
    if a == Action.LookUp:
        return LatticePose(p.i, p.j, p.h, max(p.v - 1, 0))
    if a == Action.LookDown:
        return LatticePose(p.i, p.j, p.h, min(p.v + 1, len(HORIZONS_DEG) - 1))
    return p


# --------------------------------------------------------------------------- camera constants
# Shared by the raster camera (render/) and the visibility test (world/): what the agent sees
# and what counts as "the target is visible" must agree.
CAMERA_HEIGHT = 1.5
"""Camera height above the floor in metres (AI2-THOR's agent camera is at about 1.5 m)."""
FOV_DEG = 90.0
"""Horizontal and vertical field of view of the square egocentric camera, degrees."""
VISIBILITY_DISTANCE = 1.5
"""Default distance in metres within which a target instance counts as visible: AI2-THOR's
``maxVisibleDistance`` of 1.5 m, which SAVN (and so ULTRA) did not override. Before it was 1.0 m;
AI2-THOR's own source notes the change from 1.0 to 1.5 "to account for objects randomly spawned
far away on tables/countertops". environment.md, "Goals and success"."""
