"""The committed scenes: reproducible from the generator, and within the design's ranges."""

from __future__ import annotations

import numpy as np
import pytest

from ultra_lite.render import camera as camera_module
from ultra_lite.render.camera import PALETTES
from ultra_lite.world import scene_generator as gen
from ultra_lite.world.graph import pose_graph
from ultra_lite.world.lattice import GRID
from ultra_lite.world.scene import (
    ALL_TARGETS,
    APARTMENT,
    CATEGORIES,
    SCENES_DIR,
    TARGETS,
    load_scene,
    scene_ids,
)
from ultra_lite.world.visibility import visibility_table

ALL_IDS = [gen.scene_id(c, k) for c, k in gen.all_scene_specs()]
ROOM_IDS = [s for s in ALL_IDS if not s.startswith(APARTMENT)]


def test_committed_files_are_exactly_the_generated_ones():
    assert scene_ids() == sorted(ALL_IDS)
    assert gen.check_all(SCENES_DIR) == []


def test_generator_ignores_the_global_numpy_stream():
    np.random.seed(0)
    a = gen.generate_scene("bathroom", 3).to_json()
    np.random.seed(1)
    assert gen.generate_scene("bathroom", 3).to_json() == a


def test_counts_and_seeds():
    assert len(ROOM_IDS) == 120 and len(ALL_IDS) == 130
    for category in CATEGORIES:
        assert sum(s.startswith(category) for s in ROOM_IDS) == 30
    seeds = [load_scene(s).seed for s in ALL_IDS]
    assert len(set(seeds)) == len(seeds)


def test_object_tables_match_savn_targets_and_colours_are_distinct():
    for category in CATEGORIES:
        assert {s.cls for s in gen.OBJECTS[category]} == set(TARGETS[category])
    assert set(gen.CLASS_COLORS) == set(ALL_TARGETS)
    assert len(set(gen.CLASS_COLORS.values())) == len(gen.CLASS_COLORS)
    assert len(set(gen.FURNITURE_COLORS.values())) == len(gen.FURNITURE_COLORS)


def _lit(c):
    return np.minimum(np.asarray(c, float) * camera_module._TOP, 255.0)


def _to_segment(p, a, b) -> float:
    p, a, b = (np.asarray(v, float) for v in (p, a, b))
    t = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * (b - a))))


def test_target_colours_keep_the_minimum_distance_in_every_category():
    """Every target class is at least MIN_COLOR_DISTANCE RGB levels from each furniture kind,
    wall, floor (the segment between its checker tones), baseboard and ceiling colour of every
    category it appears in, and from the category's other targets; also when lit as a box top."""
    too_close = []
    for category in CATEGORIES:
        pal = PALETTES[category]
        classes = [s.cls for s in gen.OBJECTS[category]]
        for cls in classes:
            c = np.asarray(gen.CLASS_COLORS[cls], float)
            others = {f"furniture {s.kind}": gen.FURNITURE_COLORS[s.kind] for s in gen.FURNITURE[category]}
            others |= {f"target {o}": gen.CLASS_COLORS[o] for o in classes if o != cls}
            dist = {
                name: min(np.linalg.norm(c - np.asarray(o, float)), np.linalg.norm(_lit(c) - _lit(o)))
                for name, o in others.items()
            }
            for name in ("wall", "trim", "ceiling"):
                bg = np.asarray(getattr(pal, name), float)
                dist[name] = min(np.linalg.norm(c - bg), np.linalg.norm(_lit(c) - bg))
            dist["floor"] = min(_to_segment(c, *pal.floor), _to_segment(_lit(c), *pal.floor))
            too_close += [
                (category, cls, name, round(d, 1)) for name, d in dist.items() if d < gen.MIN_COLOR_DISTANCE
            ]
    assert too_close == []
    assert gen.MIN_COLOR_DISTANCE >= 60


@pytest.mark.parametrize("sid", ROOM_IDS)
def test_room_outline_and_size(sid):
    scene = load_scene(sid)
    (room,) = scene.rooms
    assert len(room.outline) in (4, 6)  # rectangle or L
    for x, y in room.outline:
        assert abs(x / GRID - round(x / GRID)) < 1e-9 and abs(y / GRID - round(y / GRID)) < 1e-9
    x0, y0, x1, y1 = scene.bounds()
    assert 2.5 <= x1 - x0 <= 7.0 and 2.5 <= y1 - y0 <= 7.0
    # A wall along every outline edge.
    edges = {
        tuple(sorted((room.outline[k], room.outline[(k + 1) % len(room.outline)])))
        for k in range(len(room.outline))
    }
    assert edges == {tuple(sorted(w)) for w in scene.walls}


def test_both_outline_shapes_occur():
    shapes = {len(load_scene(s).rooms[0].outline) for s in ROOM_IDS}
    assert shapes == {4, 6}


@pytest.mark.parametrize("sid", ALL_IDS)
def test_targets_reachability_and_visibility(sid):
    scene = load_scene(sid)
    allowed = {c for r in scene.rooms for c in TARGETS[r.category]}
    assert set(scene.target_classes) <= allowed
    assert len(scene.target_classes) >= 3
    assert any(o.on is None for o in scene.objects) and any(o.on is not None for o in scene.objects)
    furniture = {f.id: f for f in scene.furniture}
    for o in scene.objects:
        assert o.color == gen.CLASS_COLORS[o.kind]
        if o.on is not None:  # stands on its host's top, inside its footprint
            host = furniture[o.on]
            assert o.z[0] == host.z[1]
            hb, ob = host.bounds, o.bounds
            assert hb[0] <= ob[0] and hb[1] <= ob[1] and ob[2] <= hb[2] and ob[3] <= hb[3]
    graph = pose_graph(scene)
    if scene.category != APARTMENT:
        assert gen.REACHABLE_RANGE[0] <= graph.num_positions <= gen.REACHABLE_RANGE[1]
    seen = visibility_table(scene, graph.positions * GRID, list(scene.objects)).any(axis=(0, 1, 2))
    assert seen.all(), [o.id for o, s in zip(scene.objects, seen) if not s]


def test_apartments_join_four_rooms_by_doorways():
    for k in range(gen.NUM_APARTMENTS):
        scene = load_scene(f"apartment_{k:02d}")
        assert sorted(r.category for r in scene.rooms) == sorted(CATEGORIES)
        graph = pose_graph(scene)
        # One connected component spans all four rooms (checked by the generator per room).
        assert gen.scene_problems(scene, graph) == []
