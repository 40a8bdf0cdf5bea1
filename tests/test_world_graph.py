"""The pymunk world and the pose graph on small hand-made scenes, against brute force."""

from __future__ import annotations

import numpy as np
import pytest
from test_world_helpers import box, rect_scene

from ultra_lite.world.graph import PoseGraph, pose_graph
from ultra_lite.world.lattice import GRID, Action, LatticePose, PoseError, apply_action_kinematics, to_lattice
from ultra_lite.world.physics import World
from ultra_lite.world.scene import load_scene

# A 2 m x 1.5 m room with one counter against the bottom wall. Its corner (0.98, 0.77) sits
# 0.15 m from the middle of the diagonal step (0.75, 0.75) -> (1.0, 1.0), whose ends are free.
COUNTER = box("counter_0", "counter", 0.98, 0.0, 1.5, 0.77)
SCENE = rect_scene(2.0, 1.5, furniture=(COUNTER,))


@pytest.fixture(scope="module")
def graph() -> PoseGraph:
    return PoseGraph(SCENE)


def test_free_positions_respect_walls_and_furniture():
    world = World(SCENE)
    assert world.is_free(0.25, 0.25)  # 0.25 m from two walls
    assert not world.is_free(0.0, 0.75)  # on a wall
    assert not world.is_free(1.25, 0.95)  # 0.18 m from the counter
    assert not world.is_free(3.0, 0.75)  # off the floor
    assert world.blockers(1.25, 0.5) == ["counter_0"]
    assert world.blockers(0.1, 0.1) == ["wall[0]", "wall[3]"]


def test_moves_blocked_through_walls_furniture_and_corners():
    world = World(SCENE)
    assert world.can_move(0.25, 0.75, 0.5, 0.75)
    assert not world.can_move(0.25, 0.75, 0.0, 0.75)  # into the wall
    assert not world.can_move(0.75, 0.5, 1.0, 0.5)  # into the counter
    assert world.is_free(0.75, 0.75) and world.is_free(1.0, 1.0)
    assert not world.can_move(0.75, 0.75, 1.0, 1.0)  # clips the counter's corner on the way
    assert world.can_move(0.75, 0.75, 0.75, 1.0)


@pytest.mark.parametrize(
    "pose",
    [
        (0.25, 0.75, 180, 0),  # facing the west wall
        (0.25, 0.25, 225, 0),  # facing the south-west corner
        (0.75, 0.5, 0, 0),  # facing the counter
        (0.75, 0.75, 45, 30),  # diagonal past the counter's corner
    ],
)
def test_move_ahead_into_an_obstacle_stays_and_reports_collision(graph, pose):
    idx = graph.index(pose)
    assert graph.next_pose[idx, Action.MoveAhead] == idx
    assert graph.collided[idx, Action.MoveAhead]
    assert not graph.collided[idx, [a for a in Action if a != Action.MoveAhead]].any()


def test_transitions_match_kinematics_and_physics(graph):
    """Every entry of next_pose against apply_action_kinematics + World.can_move."""
    world = World(SCENE)
    for idx in range(graph.num_poses):
        p = graph.pose(idx)
        for a in Action:
            q = apply_action_kinematics(p, a)
            if a == Action.MoveAhead and not world.can_move(p.i * GRID, p.j * GRID, q.i * GRID, q.j * GRID):
                q = p
            assert graph.pose(graph.next_pose[idx, a]) == q, (p, a)


def _brute_distances(next_pose: np.ndarray, start: int) -> np.ndarray:
    """Bellman-Ford relaxation with unit edges, in plain Python."""
    big = 10**9
    dist = [big] * len(next_pose)
    dist[start] = 0
    changed = True
    while changed:
        changed = False
        for u in range(len(next_pose)):
            if dist[u] == big:
                continue
            for v in next_pose[u]:
                if dist[u] + 1 < dist[v]:
                    dist[v] = dist[u] + 1
                    changed = True
    return np.array([d if d < big else -1 for d in dist])


def test_bfs_matches_brute_force(graph):
    nxt = graph.next_pose.tolist()
    for start in (0, graph.num_poses // 2, graph.num_poses - 1):
        assert np.array_equal(graph.bfs_from(start), _brute_distances(nxt, start))


def test_distance_to_matches_forward_searches(graph):
    targets = [graph.index((1.75, 1.25, 90, 0)), graph.index((0.25, 0.25, 0, 30))]
    dist = graph.distance_to(targets)
    mask = np.zeros(graph.num_poses, dtype=bool)
    mask[targets] = True
    assert np.array_equal(dist, graph.distance_to(mask))
    rng = np.random.default_rng(0)
    for start in rng.choice(graph.num_poses, size=40, replace=False):
        forward = graph.bfs_from(int(start))
        assert dist[start] == min(forward[t] for t in targets)


def test_steps_to_is_the_full_searchs_entry(graph):
    """The search stopped at the start's level gives the full search's distance, for every start."""
    targets = [graph.index((1.75, 1.25, 90, 0)), graph.index((1.75, 1.25, 90, 30))]
    dist = graph.distance_to(targets)
    assert [graph.steps_to(p, targets) for p in range(graph.num_poses)] == dist.tolist()
    assert graph.steps_to(targets[0], targets) == 0
    with pytest.raises(ValueError, match="start pose index"):
        graph.steps_to(graph.num_poses, targets)


def test_distance_to_stopped_at_max_steps_keeps_the_near_poses(graph):
    """The search stopped after ``max_steps`` levels: the full distance up to it, -1 beyond."""
    targets = [graph.index((1.75, 1.25, 90, 0))]
    full = graph.distance_to(targets)
    for m in (0, 1, 3, 7, int(full.max()), int(full.max()) + 5):
        near = graph.distance_to(targets, max_steps=m)
        assert np.array_equal(near, np.where(full <= m, full, -1)), m
    with pytest.raises(ValueError, match="max_steps"):
        graph.distance_to(targets, max_steps=-1)


def test_poses_at_horizon_are_cached_and_read_only(graph):
    level = graph.poses_at_horizon(1)
    assert np.array_equal(level, np.flatnonzero(graph.poses[:, 3] == 1)) and graph.poses_at_horizon(1) is level
    with pytest.raises(ValueError):
        level[0] = 0


def test_shortest_path_is_a_valid_shortest_walk(graph):
    start, goal = graph.index((0.25, 0.25, 0, 0)), graph.index((1.75, 1.25, 270, 30))
    path = graph.shortest_path(start, goal)
    assert path[0] == start and path[-1] == goal
    assert len(path) == graph.bfs_from(start)[goal] + 1
    for u, v in zip(path, path[1:]):
        assert v in graph.next_pose[u] and v != u
    assert graph.shortest_path(goal, goal) == [goal]


def test_graph_is_strongly_connected(graph):
    assert (graph.bfs_from(0) >= 0).all() and (graph.distance_to([0]) >= 0).all()
    assert graph.num_poses == graph.num_positions * 24


def test_unreachable_pocket_is_dropped_and_named():
    # A partition at x = 1 cuts a 3 m x 1 m room into a 1 m and a 2 m part; the small one goes.
    scene = rect_scene(3.0, 1.0, extra_walls=(((1.0, 0.0), (1.0, 1.0)),), sid="two_parts")
    graph = PoseGraph(scene)
    assert graph.num_positions == 7 * 3
    assert (graph.positions[:, 0] * GRID > 1.0).all()
    with pytest.raises(PoseError, match=r"\(0\.5, 0\.5\).*free but not reachable"):
        graph.index((0.5, 0.5, 0, 0))


@pytest.mark.parametrize(
    "pose, message",
    [
        ((0.3, 0.5, 0, 0), r"x=0\.3 is not a multiple of 0\.25"),
        ((0.5, 0.5, 10, 0), r"heading=10(\.0)? is not a multiple of 45"),
        ((0.5, 0.5, 0, 15), r"horizon=15(\.0)? is not one of \(-30, 0, 30\)"),
        ((1.25, 0.5, 0, 0), r"\(1\.25, 0\.5\) is inside or too close to counter_0"),
        ((0.0, 0.5, 0, 0), r"\(0\.0, 0\.5\) is inside or too close to wall\[3\]"),
        ((5.0, 0.5, 0, 0), r"\(5\.0, 0\.5\) is not on the floor"),
        ("north", r"expected a tuple \(x, y, heading, horizon\)"),
    ],
)
def test_bad_poses_are_named(graph, pose, message):
    with pytest.raises(PoseError, match=message):
        graph.index(pose)


def test_index_accepts_lattice_poses_and_round_trips(graph):
    for idx in (0, 17, graph.num_poses - 1):
        assert graph.index(graph.pose(idx)) == idx
        assert graph.index(graph.pose_tuple(idx)) == idx
    with pytest.raises(PoseError, match="horizon index"):
        graph.index(LatticePose(1, 1, 0, 3))


def test_pose_graph_is_cached_by_scene_id():
    a = pose_graph("bathroom_00")
    assert pose_graph("bathroom_00") is a
    assert pose_graph(load_scene("bathroom_00")) is a
    other = rect_scene(2.0, 2.0, sid="bathroom_00")  # same id, other contents: rebuilt
    assert pose_graph(other).scene is other
    assert pose_graph("bathroom_00") is not a and pose_graph("bathroom_00").scene == a.scene


def test_bad_targets_are_named(graph):
    with pytest.raises(ValueError, match="target pose indices"):
        graph.distance_to([graph.num_poses])


def test_real_scene_distance_to_the_success_poses():
    from ultra_lite.envs.success import success_mask

    graph = pose_graph("kitchen_00")
    scene = graph.scene
    cls = scene.target_classes[0]
    mask = success_mask("kitchen_00", cls)
    dist = graph.distance_to(mask)
    assert mask.any() and np.array_equal(dist == 0, mask)
    assert (dist >= 0).all()
    start = int(np.argmax(dist))
    path = graph.shortest_path(start, mask)
    assert len(path) == dist[start] + 1 and mask[path[-1]]
    assert to_lattice(graph.pose_tuple(path[-1])) == graph.pose(path[-1])
