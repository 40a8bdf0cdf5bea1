"""The reachable pose graph of a scene and exact shortest paths on it (docs/design.md, "The world").

Built once per scene from the pymunk world:

1. every grid point (i, j) inside the scene's bounds where the agent's body is free;
2. MoveAhead edges between 8-neighbours where :meth:`World.can_move` allows the step (a
   diagonal step must clear both corners it passes);
3. the largest connected component of those positions (moves are symmetric, so this is what the
   agent can reach from any start inside it), times 8 headings and 3 horizons.

Pose index layout: ``index = position * 24 + h * 3 + v``, positions sorted by (i, j). Arrays are
plain numpy so that an env step is a table look-up: ``next_pose[idx, action]``.

Distances count actions (MoveAhead, rotations, looks); Done is not counted. The number of poses
on a shortest path, start included (SAVN's L), is ``distance + 1``.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from .lattice import (
    GRID,
    HEADING_STEPS,
    HORIZONS_DEG,
    NUM_ACTIONS,
    NUM_HEADINGS,
    Action,
    LatticePose,
    PoseError,
    from_lattice,
    to_lattice,
)
from .physics import AGENT_RADIUS, World, points_on_floor
from .scene import Scene, load_scene

NUM_HORIZONS = len(HORIZONS_DEG)
POSES_PER_POSITION = NUM_HEADINGS * NUM_HORIZONS


def free_positions(world: World) -> np.ndarray:
    """(F, 2) int32 grid cells (i, j), sorted, where the agent's body is free."""
    x0, y0, x1, y1 = world.scene.bounds()
    i_range = range(int(np.ceil(x0 / GRID - 1e-9)), int(np.floor(x1 / GRID + 1e-9)) + 1)
    j_range = range(int(np.ceil(y0 / GRID - 1e-9)), int(np.floor(y1 / GRID + 1e-9)) + 1)
    gi, gj = np.meshgrid(np.array(i_range), np.array(j_range), indexing="ij")
    on_floor = points_on_floor(world.scene, gi * GRID, gj * GRID)
    cells = [
        (int(i), int(j)) for i, j in zip(gi[on_floor], gj[on_floor]) if not world.blockers(i * GRID, j * GRID)
    ]
    return np.array(cells, dtype=np.int32).reshape(-1, 2)


def move_table(world: World, cells: np.ndarray) -> np.ndarray:
    """(F, 8) int32: index into ``cells`` reached by MoveAhead at each heading, -1 if blocked."""
    lookup = {(int(i), int(j)): k for k, (i, j) in enumerate(cells)}
    moves = np.full((len(cells), NUM_HEADINGS), -1, dtype=np.int32)
    for k, (i, j) in enumerate(cells):
        # Moves are symmetric: test the 4 "forward" headings and fill in the reverse edge.
        for h in range(NUM_HEADINGS // 2):
            di, dj = HEADING_STEPS[h]
            m = lookup.get((int(i) + di, int(j) + dj))
            if m is None:
                continue
            # The destination is a free cell already; only the sweep remains to test.
            if world.sweep_clear(i * GRID, j * GRID, (i + di) * GRID, (j + dj) * GRID):
                moves[k, h] = m
                moves[m, h + NUM_HEADINGS // 2] = k
    return moves


def largest_component(moves: np.ndarray) -> np.ndarray:
    """(F,) bool mask of the largest connected component of the move graph (ties: lowest index)."""
    label = np.full(len(moves), -1, dtype=np.int64)
    sizes = []
    for seed in range(len(moves)):
        if label[seed] >= 0:
            continue
        comp = len(sizes)
        label[seed] = comp
        queue, size = deque([seed]), 0
        while queue:
            u = queue.popleft()
            size += 1
            for w in moves[u]:
                if w >= 0 and label[w] < 0:
                    label[w] = comp
                    queue.append(w)
        sizes.append(size)
    if not sizes:
        return np.zeros(0, dtype=bool)
    return label == int(np.argmax(sizes))


class PoseGraph:
    """The reachable poses of one scene and their transitions.

    Attributes (P = number of poses = ``num_positions * 24``):

    ============== ================ ===========================================================
    ``poses``      (P, 4) int32     lattice pose (i, j, h, v) of each index
    ``positions``  (N, 2) int32     grid cell (i, j) of each reachable position, sorted
    ``next_pose``  (P, 6) int32     index after each Action (collisions and Done: same index)
    ``collided``   (P, 6) bool      True where MoveAhead was blocked
    ``free_cells`` (F, 2) int32     every free grid cell, reachable or not
    ============== ================ ===========================================================
    """

    def __init__(self, scene: Scene, agent_radius: float = AGENT_RADIUS):
        self.scene = scene
        self.world = World(scene, agent_radius)
        self.free_cells = free_positions(self.world)
        moves_all = move_table(self.world, self.free_cells)
        keep = largest_component(moves_all)
        # Renumber the kept positions 0..N-1.
        renumber = np.full(len(self.free_cells) + 1, -1, dtype=np.int32)
        renumber[np.nonzero(keep)[0]] = np.arange(int(keep.sum()), dtype=np.int32)
        self.positions = self.free_cells[keep]
        moves = renumber[moves_all[keep]]  # -1 stays -1 via the extra slot
        self._cell_index = {(int(i), int(j)): k for k, (i, j) in enumerate(self.positions)}
        self.poses, self.next_pose, self.collided = _transitions(self.positions, moves)
        self._reverse: tuple[np.ndarray, np.ndarray] | None = None
        self._pred: np.ndarray | None = None
        self._at_horizon: dict[int, np.ndarray] = {}

    # ----------------------------------------------------------------------- lookup
    @property
    def num_positions(self) -> int:
        return len(self.positions)

    @property
    def num_poses(self) -> int:
        return len(self.poses)

    def index(self, pose) -> int:
        """Index of a pose given as LatticePose or ``(x, y, heading, horizon)``.

        Raises PoseError naming the pose when it is off the lattice, inside furniture or a wall,
        off the floor, or not reachable.
        """
        p = to_lattice(pose)
        if not (0 <= p.h < NUM_HEADINGS and 0 <= p.v < NUM_HORIZONS):
            raise PoseError(f"pose {p!r}: heading index h must be in 0..7 and horizon index v in 0..2")
        k = self._cell_index.get((p.i, p.j))
        if k is None:
            raise PoseError(
                f"pose {from_lattice(p)!r} in scene {self.scene.id!r}: {self._why_unreachable(p)}"
            )
        return k * POSES_PER_POSITION + p.h * NUM_HORIZONS + p.v

    def _why_unreachable(self, p: LatticePose) -> str:
        x, y = p.i * GRID, p.j * GRID
        if not self.world.on_floor(x, y):
            return f"position ({x}, {y}) is not on the floor"
        blockers = self.world.blockers(x, y)
        if blockers:
            return f"position ({x}, {y}) is inside or too close to {', '.join(blockers)}"
        return f"position ({x}, {y}) is free but not reachable from the scene's main area"

    def poses_at_horizon(self, v: int) -> np.ndarray:
        """Read-only sorted indices of the poses whose horizon index is ``v`` (cached: every random
        start or target of an episode draws from one of these)."""
        if v not in self._at_horizon:
            idx = np.flatnonzero(self.poses[:, 3] == v)
            idx.setflags(write=False)
            self._at_horizon[v] = idx
        return self._at_horizon[v]

    def pose(self, idx: int) -> LatticePose:
        return LatticePose(*(int(c) for c in self.poses[idx]))

    def pose_tuple(self, idx: int) -> tuple[float, float, int, int]:
        """The public ``(x, y, heading, horizon)`` form of pose ``idx``."""
        return from_lattice(self.pose(idx))

    # ----------------------------------------------------------------------- search
    def bfs_from(self, idx: int) -> np.ndarray:
        """(P,) int32 fewest actions from pose ``idx`` to every pose (-1 if unreachable)."""
        dist = np.full(self.num_poses, -1, dtype=np.int32)
        dist[idx] = 0
        frontier, d = np.array([idx]), 0
        while len(frontier):
            d += 1
            nxt = self.next_pose[frontier].ravel()
            dist[nxt[dist[nxt] < 0]] = d
            frontier = np.flatnonzero(dist == d)  # sorted and unique, without np.unique's hashing
        return dist

    def distance_to(self, targets, max_steps: int | None = None) -> np.ndarray:
        """(P,) int32 fewest actions from each pose to any target pose (-1 if none reachable).

        ``targets``: a (P,) bool mask or a list/array of pose indices. Multi-source breadth-first
        search on the reversed graph. ``max_steps``: stop after that many levels, so that poses
        farther than it read -1 too (the hand-crafted generator needs only the poses within its
        current distance).
        """
        if max_steps is not None and max_steps < 0:
            raise ValueError(f"max_steps must be at least 0, got {max_steps!r}")
        return self._search_back(self._as_mask(targets), max_level=max_steps)[:-1]

    def steps_to(self, start: int, targets) -> int:
        """Fewest actions from pose ``start`` to any target pose (-1 if none is reachable): the
        entry ``start`` of :meth:`distance_to`, found by the same search stopped at the level that
        reaches ``start`` (about half the work for a random pair: an image-goal reset needs only its L)."""
        if not 0 <= int(start) < self.num_poses:
            raise ValueError(f"start pose index must be in 0..{self.num_poses - 1}, got {start!r}")
        return int(self._search_back(self._as_mask(targets), stop_at=int(start))[start])

    def _search_back(self, mask: np.ndarray, stop_at: int | None = None, max_level: int | None = None) -> np.ndarray:
        """(P + 1,) int32 levels of the breadth-first search from ``mask`` on the reversed graph
        (the last slot is padding); with ``stop_at``, stopped once that pose has its level; with
        ``max_level``, stopped after that level."""
        pred = self._predecessors()
        # One extra slot, the padding of ``pred``'s rows, marked as reached so it never joins a frontier.
        dist = np.full(self.num_poses + 1, -1, dtype=np.int32)
        dist[-1] = 0
        frontier = np.nonzero(mask)[0]
        dist[frontier] = 0
        d = 0
        while len(frontier) and (stop_at is None or dist[stop_at] < 0) and (max_level is None or d < max_level):
            d += 1
            prev = pred[frontier].ravel()
            dist[prev[dist[prev] < 0]] = d
            # The new frontier, sorted and unique. np.unique's hashing was 70% of the search and the
            # search 75% of an image-goal A2C update with random targets (cProfile of
            # pretrain_image_goal, 2026-12-16); one pass over dist is cheaper at these graph sizes.
            frontier = np.flatnonzero(dist == d)
        return dist

    def shortest_path(self, start_idx: int, goal) -> list[int]:
        """Pose indices of one shortest path from ``start_idx`` to the goal, start included.

        ``goal``: a pose index, a list of indices, or a (P,) bool mask. Ties are broken by the
        lowest action number, so the path is deterministic. Raises ValueError when no goal pose
        is reachable.
        """
        if isinstance(goal, (int, np.integer)):
            goal = [int(goal)]
        dist = self.distance_to(goal)
        if dist[start_idx] < 0:
            raise ValueError(f"scene {self.scene.id!r}: no goal pose is reachable from pose {start_idx}")
        path = [int(start_idx)]
        while dist[path[-1]] > 0:
            here = path[-1]
            nxt = self.next_pose[here]
            step = int(np.nonzero(dist[nxt] == dist[here] - 1)[0][0])
            path.append(int(nxt[step]))
        return path

    def _as_mask(self, targets) -> np.ndarray:
        arr = np.asarray(targets)
        if arr.dtype == bool:
            if arr.shape != (self.num_poses,):
                raise ValueError(f"target mask has shape {arr.shape}, expected ({self.num_poses},)")
            return arr
        idx = arr.astype(np.int64).ravel()
        if idx.size and (idx.min() < 0 or idx.max() >= self.num_poses):
            raise ValueError(f"target pose indices must be in 0..{self.num_poses - 1}, got {targets!r}")
        mask = np.zeros(self.num_poses, dtype=bool)
        mask[idx] = True
        return mask

    def _predecessors(self) -> np.ndarray:
        """(P, max in-degree) int64: row v lists the poses with an action to v, padded with P."""
        if self._pred is None:
            indptr, src = self._reverse_edges()
            counts = np.diff(indptr)
            pred = np.full((self.num_poses, max(1, int(counts.max(initial=0)))), self.num_poses, dtype=np.int64)
            col = np.arange(len(src)) - np.repeat(indptr[:-1], counts)
            pred[np.repeat(np.arange(self.num_poses), counts), col] = src
            self._pred = pred
        return self._pred

    def _reverse_edges(self) -> tuple[np.ndarray, np.ndarray]:
        """CSR of predecessors: ``src[indptr[v]:indptr[v+1]]`` are the poses with an action to v."""
        if self._reverse is None:
            src = np.repeat(np.arange(self.num_poses, dtype=np.int64), NUM_ACTIONS)
            dst = self.next_pose.ravel().astype(np.int64)
            real = src != dst
            src, dst = src[real], dst[real]
            order = np.argsort(dst, kind="stable")
            indptr = np.searchsorted(dst[order], np.arange(self.num_poses + 1))
            self._reverse = (indptr, src[order])
        return self._reverse


def _transitions(positions: np.ndarray, moves: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pose table and transition tables from positions (N, 2) and position moves (N, 8)."""
    n = len(positions)
    k, h, v = np.meshgrid(np.arange(n), np.arange(NUM_HEADINGS), np.arange(NUM_HORIZONS), indexing="ij")
    k, h, v = k.ravel(), h.ravel(), v.ravel()
    poses = np.stack([positions[k, 0], positions[k, 1], h, v], axis=1).astype(np.int32)
    here = (k * POSES_PER_POSITION + h * NUM_HORIZONS + v).astype(np.int32)

    def at(kk, hh, vv):
        return (kk * POSES_PER_POSITION + hh * NUM_HORIZONS + vv).astype(np.int32)

    target = moves[k, h] if n else np.zeros(0, dtype=np.int32)
    blocked = target < 0
    nxt = np.empty((len(here), NUM_ACTIONS), dtype=np.int32)
    nxt[:, Action.MoveAhead] = np.where(blocked, here, at(np.maximum(target, 0), h, v))
    nxt[:, Action.RotateLeft] = at(k, (h + 1) % NUM_HEADINGS, v)
    nxt[:, Action.RotateRight] = at(k, (h - 1) % NUM_HEADINGS, v)
    nxt[:, Action.LookUp] = at(k, h, np.maximum(v - 1, 0))
    nxt[:, Action.LookDown] = at(k, h, np.minimum(v + 1, NUM_HORIZONS - 1))
    nxt[:, Action.Done] = here
    collided = np.zeros((len(here), NUM_ACTIONS), dtype=bool)
    collided[:, Action.MoveAhead] = blocked
    return poses, nxt, collided


_GRAPHS: dict[str, PoseGraph] = {}


def pose_graph(scene: Scene | str) -> PoseGraph:
    """The pose graph of a scene (or scene id), built on first use and cached by scene id.

    A different Scene object with the same id but other contents replaces the cached graph.
    """
    if isinstance(scene, str):
        scene = load_scene(scene)
    cached = _GRAPHS.get(scene.id)
    if cached is None or not (cached.scene is scene or cached.scene == scene):
        cached = PoseGraph(scene)
        _GRAPHS[scene.id] = cached
    return cached
