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
import numbers
import reprlib
from collections.abc import Mapping
from enum import IntEnum
from typing import NamedTuple

GRID = 0.25
"""Grid step in metres (SAVN's ``grid_size``)."""
NUM_HEADINGS = 8
HEADING_STEP_DEG = 45
HORIZONS_DEG = (-30, 0, 30)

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


POSE_FIELDS = ("x", "y", "heading", "horizon")
_REPR = reprlib.Repr()
_REPR.maxlist = _REPR.maxtuple = 8
_REPR.maxstring, _REPR.maxlong, _REPR.maxother = 40, 40, 120


def _brief(obj) -> str:
    """A short one-line repr for error messages (a huge integer or array is cut, not printed)."""
    if isinstance(obj, numbers.Real) and not isinstance(obj, (bool, numbers.Integral)):
        try:
            return repr(float(obj))  # np.float64(nan) -> nan
        except (OverflowError, ValueError):
            pass
    try:
        text = _REPR.repr(obj)
    except ValueError:  # an int past Python's digit limit for str()
        text = f"<{type(obj).__name__} too large to print>"
    return " ".join(text.split())


def _number(value, field: str, pose) -> float:
    """One pose field as a finite float; bools, strings, NaN and infinities are refused by name."""
    if isinstance(value, bool) or type(value).__name__ == "bool_" or not isinstance(value, numbers.Real):
        raise PoseError(f"pose {_brief(pose)}: {field}={_brief(value)} is not a number")
    try:
        v = float(value)
    except OverflowError:
        v = math.inf
    if not math.isfinite(v):
        raise PoseError(f"pose {_brief(pose)}: {field}={_brief(value)} is not a finite number")
    return v


def _on_grid(value: float, step: float, field: str, pose) -> int:
    k = round(value / step)
    if abs(k * step - value) > 1e-6:
        raise PoseError(f"pose {_brief(pose)}: {field}={value!r} is not a multiple of {step}")
    return int(k)


def to_lattice(pose) -> LatticePose:
    """Convert ``(x, y, heading, horizon)`` in metres/degrees to a :class:`LatticePose`.

    ``pose`` is a tuple, list or 1-D array of four real numbers. Raises :class:`PoseError`
    naming the field and its value when one is not a finite number (checked first, for every
    field) or is off the lattice, and naming the pose when it is not four numbers.
    """
    if isinstance(pose, LatticePose):
        return pose
    expected = "expected a tuple (x, y, heading, horizon) of four numbers"
    shape = getattr(pose, "shape", None)
    if isinstance(pose, (str, bytes, Mapping)) or (shape is not None and len(shape) != 1):
        what = f"an array of shape {tuple(shape)}" if shape else type(pose).__name__
        raise PoseError(f"pose {_brief(pose)}: {expected}, got {what}")
    try:
        fields = tuple(pose)
    except TypeError:
        raise PoseError(f"pose {_brief(pose)}: {expected}, got {type(pose).__name__}") from None
    if len(fields) != len(POSE_FIELDS):
        raise PoseError(f"pose {_brief(pose)}: {expected}, got {len(fields)}")
    x, y, heading, horizon = (_number(v, f, pose) for v, f in zip(fields, POSE_FIELDS))
    i = _on_grid(x, GRID, "x", pose)
    j = _on_grid(y, GRID, "y", pose)
    h = _on_grid(heading, HEADING_STEP_DEG, "heading", pose) % NUM_HEADINGS
    if horizon not in HORIZONS_DEG:
        raise PoseError(f"pose {_brief(pose)}: horizon={horizon!r} is not one of {HORIZONS_DEG}")
    v = HORIZONS_DEG.index(int(horizon))
    return LatticePose(i, j, h, v)


def from_lattice(p: LatticePose) -> tuple[float, float, int, int]:
    """Convert a :class:`LatticePose` to the public ``(x, y, heading, horizon)`` tuple."""
    return (p.i * GRID, p.j * GRID, p.h * HEADING_STEP_DEG, HORIZONS_DEG[p.v])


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
