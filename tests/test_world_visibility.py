"""Visibility against hand-computed geometry (camera at (1.0, 2.0), 1.5 m up, in a 4 m room)."""

from __future__ import annotations

import numpy as np
import pytest
from test_world_helpers import box, rect_scene

from ultra_lite.world.graph import pose_graph
from ultra_lite.world.lattice import GRID
from ultra_lite.world.visibility import visibility_table, visible_instances

CAM = (1.0, 2.0)


def lamp(x0: float) -> tuple:
    """A 0.1 m Lamp standing 0.5-1.5 m high, its near face x0 - 1.0 m ahead of the camera."""
    return box("Lamp_0", "Lamp", x0, 1.95, x0 + 0.1, 2.05, z=(0.5, 1.5))


def seen(scene, heading=0, horizon=0, max_dist=1.0) -> bool:
    return "Lamp_0" in visible_instances(scene, (*CAM, heading, horizon), max_dist)


def test_straight_ahead_within_range_is_visible():
    scene = rect_scene(4.0, 4.0, objects=(lamp(1.75),))  # 0.75 m ahead
    assert seen(scene)
    assert seen(scene, heading=-45) and seen(scene, heading=45)  # at the FOV's edge, half in


def test_behind_or_beside_is_not_visible():
    scene = rect_scene(4.0, 4.0, objects=(lamp(1.75),))
    assert not seen(scene, heading=180)
    assert not seen(scene, heading=90) and not seen(scene, heading=270)


def test_beyond_the_visibility_distance_is_not_visible():
    scene = rect_scene(4.0, 4.0, objects=(lamp(2.25),))  # near face 1.25 m ahead
    assert not seen(scene)
    assert seen(scene, max_dist=1.5)


def test_the_default_visibility_distance_is_ai2thors():
    """1.5 m (AI2-THOR's maxVisibleDistance, which SAVN keeps): a lamp 1.25 m ahead is visible by
    default, one 1.6 m ahead is not."""
    assert "Lamp_0" in visible_instances(rect_scene(4.0, 4.0, objects=(lamp(2.25),)), (*CAM, 0, 0))
    assert "Lamp_0" not in visible_instances(rect_scene(4.0, 4.0, objects=(lamp(2.6),)), (*CAM, 0, 0))


def test_behind_a_wall_is_not_visible():
    wall = ((1.4, 1.0), (1.4, 3.0))
    assert not seen(rect_scene(4.0, 4.0, objects=(lamp(1.75),), extra_walls=(wall,)))


def test_tall_furniture_hides_low_furniture_does_not():
    tall = box("cabinet_0", "cabinet", 1.3, 1.5, 1.5, 2.5, z=(0.0, 2.0))
    low = box("table_0", "table", 1.3, 1.5, 1.5, 2.5, z=(0.0, 0.5))
    assert not seen(rect_scene(4.0, 4.0, furniture=(tall,), objects=(lamp(1.75),)))
    assert seen(rect_scene(4.0, 4.0, furniture=(low,), objects=(lamp(1.75),)))


def test_vertical_field_of_view_follows_the_horizon():
    # A 0.3 m floor box 0.76 m ahead: at horizon 0 the view's bottom edge (-45 deg) meets the
    # floor plane at 1.5 - 0.76 = 0.74 m > 0.3 m, so only looking down (+30) sees it.
    floor_box = box("Lamp_0", "Lamp", 1.75, 1.95, 1.85, 2.05, z=(0.0, 0.3))
    scene = rect_scene(4.0, 4.0, objects=(floor_box,))
    assert [seen(scene, horizon=h) for h in (-30, 0, 30)] == [False, False, True]


def test_object_on_furniture_is_seen_over_it():
    table = box("table_0", "table", 1.5, 1.7, 2.1, 2.3, z=(0.0, 0.75))
    bowl = box("Bowl_0", "Bowl", 1.9, 1.95, 2.0, 2.05, z=(0.75, 0.83), on="table_0")
    scene = rect_scene(4.0, 4.0, furniture=(table,), objects=(bowl,))
    assert visible_instances(scene, (*CAM, 0, 30)) == ["Bowl_0"]
    assert visible_instances(scene, (*CAM, 0, 0)) == ["Bowl_0"]  # view bottom at 0.9 m: 0.59 m
    assert visible_instances(scene, (*CAM, 0, -30)) == []  # looking up: bottom at 1.26 m


def test_visibility_table_agrees_with_visible_instances_on_a_real_scene():
    graph = pose_graph("living_room_03")
    scene = graph.scene
    cls = scene.target_classes[0]
    ids = {o.id for o in scene.instances(cls)}
    table = visibility_table(scene, graph.positions * GRID, scene.instances(cls))
    assert table.shape == (graph.num_positions, 8, 3, len(ids))
    mask = table.any(axis=-1).reshape(-1)  # pose-graph order: position, heading, horizon
    rng = np.random.default_rng(0)
    picks = np.concatenate([rng.choice(np.nonzero(mask)[0], 20), rng.choice(graph.num_poses, 40)])
    for idx in picks:
        assert mask[idx] == bool(ids & set(visible_instances(scene, graph.pose(idx))))


def test_pose_off_the_lattice_is_refused():
    from ultra_lite.world.lattice import PoseError

    with pytest.raises(PoseError, match=r"y=2\.1 is not a multiple"):
        visible_instances(rect_scene(4.0, 4.0, objects=(lamp(1.75),)), (1.0, 2.1, 0, 0))
