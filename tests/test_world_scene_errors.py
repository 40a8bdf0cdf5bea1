"""Bad scene input: each error names the file, the field and the value ."""

from __future__ import annotations

import copy
import json

import pytest

from ultra_lite.world.scene import SCENES_DIR, SceneError, load_scene, load_scene_file, scene_from_dict


@pytest.fixture(scope="module")
def good() -> dict:
    return json.loads((SCENES_DIR / "kitchen_00.json").read_text())


def _write(tmp_path, d) -> str:
    path = tmp_path / "scene.json"
    path.write_text(d if isinstance(d, str) else json.dumps(d))
    return path


def test_a_committed_file_round_trips(good):
    scene = scene_from_dict(good)
    assert json.loads(scene.to_json()) == good


def test_missing_file_and_unknown_scene(tmp_path):
    with pytest.raises(SceneError, match="scene file not found"):
        load_scene_file(tmp_path / "nope.json")
    with pytest.raises(SceneError, match=r"unknown scene 'kitchen_99'.*kitchen_99\.json"):
        load_scene("kitchen_99")


def test_bad_json_names_line_and_column(tmp_path):
    with pytest.raises(SceneError, match=r"scene\.json: not valid JSON \(line 1, column 2"):
        load_scene_file(_write(tmp_path, "{oops"))


def _on_object(d: dict) -> dict:
    """The first object standing on furniture."""
    return next(o for o in d["objects"] if o["on"] is not None)


def _mutate(good, fn):
    d = copy.deepcopy(good)
    fn(d)
    return d


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda d: d.pop("walls"), r"field 'walls': missing"),
        (lambda d: d.pop("schema"), r"field 'schema': missing"),
        (lambda d: d["furniture"][0].pop("size"), r"field 'furniture\[0\]\.size': missing"),
        (lambda d: d.__setitem__("seed", "7"), r"field 'seed': expected an integer, got '7'"),
        (
            lambda d: d.__setitem__("wall_height", "tall"),
            r"field 'wall_height': expected a finite number, got 'tall'",
        ),
        (lambda d: d.__setitem__("category", "garage"), r"field 'category': 'garage' is not one of"),
        (
            lambda d: d["objects"][0].__setitem__("class", "Piano"),
            r"field 'objects\[0\]\.class': 'Piano' is not",
        ),
        (
            lambda d: d["objects"][0].__setitem__("on", "sofa_9"),
            r"field 'objects\[0\]\.on': 'sofa_9' is not a furniture",
        ),
        (
            lambda d: d["furniture"][0].__setitem__("z", [1.0, 0.5]),
            r"field 'furniture\[0\]\.z': expected 0 <= base < top",
        ),
        (
            lambda d: d["furniture"][0].__setitem__("color", [0, 0, 300]),
            r"field 'furniture\[0\]\.color'.*\[0, 0, 300\]",
        ),
        (
            lambda d: d["rooms"][0]["outline"].__setitem__(1, [3.0, 0.5]),
            r"field 'rooms\[0\]\.outline\[\d\]': edge .* is not axis-aligned",
        ),
        (
            lambda d: d["rooms"][0].__setitem__("outline", [[0, 0], [3.1, 0], [3.1, 3], [0, 3]]),
            r"field 'rooms\[0\]\.outline\[1\]': vertex \[3\.1, 0\.0\] is not on the 0\.25 m lattice",
        ),
        (
            lambda d: _on_object(d)["z"].__setitem__(0, 0.1),
            r"field 'objects\[\d+\]\.z': base 0\.1 is not the top",
        ),
        (lambda d: _on_object(d)["center"].__setitem__(0, 9.0), r"field 'objects\[\d+\]\.center': footprint"),
        (
            lambda d: d["walls"].__setitem__(0, [[0, 0], [0, 0]]),
            r"field 'walls\[0\]': segment has zero length",
        ),
        (
            lambda d: d["furniture"].append(dict(d["furniture"][0])),
            r"field 'furniture\[\d+\]\.id': duplicate id",
        ),
    ],
)
def test_bad_fields_are_named(tmp_path, good, mutate, message):
    path = _write(tmp_path, _mutate(good, mutate))
    with pytest.raises(SceneError, match=message) as err:
        load_scene_file(path)
    assert str(path) in str(err.value)


def test_id_must_match_file_name(tmp_path, good):
    d = _mutate(good, lambda d: d.__setitem__("id", "kitchen_01"))
    (tmp_path / "kitchen_00.json").write_text(json.dumps(d))
    with pytest.raises(
        SceneError, match=r"field 'id': 'kitchen_01' does not match the file name 'kitchen_00'"
    ):
        load_scene("kitchen_00", scenes_dir=tmp_path)


# --------------------------------------------------------------------------- the geometry
# Self-intersecting outlines, contents outside the room, rooms with no free
# cell or no targets, absurd sizes and unsafe ids used to pass (and fail later, in numpy or in a
# pose graph of hundreds of millions of poses).


def _room(outline=((0, 0), (3, 0), (3, 3), (0, 3)), furniture=None, objects=None, sid="hand_made") -> dict:
    """A small hand-made kitchen dict: a counter against the south wall and a toaster on it."""
    outline = [list(p) for p in outline]
    n = len(outline)
    if furniture is None:
        furniture = [{"id": "counter_0", "kind": "counter", "center": [1.5, 0.3], "size": [1.0, 0.6],
                      "z": [0.0, 0.9], "color": [120, 120, 120]}]
    if objects is None:
        objects = [{"id": "Toaster_0", "class": "Toaster", "center": [1.5, 0.3], "size": [0.3, 0.2],
                    "z": [0.9, 1.1], "color": [200, 60, 20], "on": "counter_0"}]
    return {
        "schema": "ultra_lite.scene/1", "id": sid, "category": "kitchen", "seed": 0, "wall_height": 2.5,
        "rooms": [{"category": "kitchen", "outline": outline}],
        "walls": [[outline[k], outline[(k + 1) % n]] for k in range(n)],
        "furniture": furniture, "objects": objects,
    }


def _floor_box(bid, cls, center, size, z=(0.0, 0.5)):
    return {"id": bid, "class": cls, "center": list(center), "size": list(size), "z": list(z),
            "color": [1, 2, 3], "on": None}


def test_a_hand_made_room_is_valid():
    scene = scene_from_dict(_room())
    assert scene.target_classes == ("Toaster",)
    # an L-shaped outline (6 vertices) and a box flush with two walls pass too
    L = ((0, 0), (4, 0), (4, 2), (2, 2), (2, 4), (0, 4))
    scene_from_dict(_room(L, objects=[_floor_box("Box_0", "Box", (3.75, 1.75), (0.5, 0.5))]))


@pytest.mark.parametrize(
    "outline, message",
    [
        # a bow tie: edge 0 (south) and edge 4 cross
        ([(0, 0), (2, 0), (2, 2), (1, 2), (1, -1), (0, -1)], r"'rooms\[0\]\.outline': edges 0 .* and 3 .* cross or touch"),
        # two squares touching at a corner (the outline passes through (1, 1) twice)
        ([(0, 0), (1, 0), (1, 1), (2, 1), (2, 2), (1, 2), (1, 1), (0, 1)], r"cross or touch: the outline is not a simple"),
        # a spike: the outline goes out and back along the same line
        ([(0, 0), (3, 0), (3, 3), (3, 4), (3, 3), (0, 3)], r"'rooms\[0\]\.outline\[3\]': the outline doubles back at vertex \[3\.0, 4\.0\]"),
    ],
)
def test_self_intersecting_outline(outline, message):
    d = _room(outline, furniture=[], objects=[_floor_box("Box_0", "Box", (0.5, 0.5), (0.25, 0.25))])
    with pytest.raises(SceneError, match=message):
        scene_from_dict(d, source="bowtie.json")


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda d: d["furniture"][0].__setitem__("center", [1.5, -0.2]),
         r"field 'furniture\[0\]\.center': 'counter_0': footprint \[1\.0, -0\.5, 2\.0, 0\.1\] is not inside"),
        (lambda d: d["furniture"][0].__setitem__("size", [8.0, 0.6]), r"field 'furniture\[0\]\.center': 'counter_0'"),
        (lambda d: d["objects"].append(_floor_box("Box_0", "Box", (4.0, 1.0), (0.5, 0.5))),
         r"field 'objects\[1\]\.center': 'Box_0': footprint \[3\.75, 0\.75, 4\.25, 1\.25\] is not inside"),
        (lambda d: d["furniture"][0].__setitem__("z", [0.0, 3.0]),
         r"field 'furniture\[0\]\.z': top 3\.0 is above the wall height 2\.5"),
        (lambda d: d["walls"].append([[1.0, 1.0], [1.0, 40.0]]),
         r"field 'walls\[4\]\[1\]': end \[1\.0, 40\.0\] is outside the rooms' extent"),
    ],
)
def test_contents_outside_the_room(mutate, message):
    d = _room()
    mutate(d)
    with pytest.raises(SceneError, match=message):
        scene_from_dict(d, source="outside.json")


def test_box_outside_the_notch_of_an_l_room():
    L = ((0, 0), (4, 0), (4, 2), (2, 2), (2, 4), (0, 4))
    # all four corners of (1.5..2.5, 1.5..2.5) lie on the floor, but its corner beyond (2, 2) does not
    d = _room(L, objects=[_floor_box("Box_0", "Box", (2.0, 2.0), (1.0, 1.0))])
    with pytest.raises(SceneError, match=r"'objects\[0\]\.center': 'Box_0': footprint \[1\.5, 1\.5, 2\.5, 2\.5\] is not inside .*at \(2\.25, 2\.25\)"):
        scene_from_dict(d, source="notch.json")


def test_room_without_a_free_cell_or_without_targets():
    # a bed filling a 1 m x 1 m room: the agent's 0.2 m body fits nowhere (not even at the bed's
    # centre, a lattice point, where pymunk sees no penetration)
    tiny = _room(((0, 0), (1, 0), (1, 1), (0, 1)),
                 furniture=[{"id": "bed_0", "kind": "bed", "center": [0.5, 0.5], "size": [1.0, 1.0],
                             "z": [0.0, 0.5], "color": [9, 9, 9]}],
                 objects=[{"id": "Box_0", "class": "Box", "center": [0.5, 0.5], "size": [0.2, 0.2],
                           "z": [0.5, 0.7], "color": [1, 2, 3], "on": "bed_0"}])
    with pytest.raises(SceneError, match=r"tiny\.json: field 'rooms\[0\]': no lattice position in the kitchen"):
        scene_from_dict(tiny, source="tiny.json")
    with pytest.raises(SceneError, match=r"empty\.json: field 'objects': empty: a scene needs at least one target"):
        scene_from_dict(_room(objects=[]), source="empty.json")


@pytest.mark.parametrize(
    "outline, message",
    [
        ([(0, 0), (1000, 0), (1000, 1000), (0, 1000)], r"'rooms\[0\]\.outline': extends 1000 m x 1000 m, more than MAX_SIDE = 30 m"),
        ([(0, 0), (31, 0), (31, 2), (0, 2)], r"extends 31 m x 2 m, more than MAX_SIDE"),
        ([(0, 0), (28, 0), (28, 28), (0, 28)], r"28 m x 28 m holds 12769 lattice positions, more than MAX_LATTICE_POSITIONS = 10000"),
    ],
)
def test_absurd_sizes_are_refused_at_once(outline, message):
    d = _room(outline)
    with pytest.raises(SceneError, match=message):
        scene_from_dict(d, source="huge.json")


def test_too_many_vertices_or_boxes():
    from ultra_lite.world.scene import MAX_BOXES, MAX_OUTLINE_VERTICES

    zigzag = [(0.0, 0.0)]
    for k in range(MAX_OUTLINE_VERTICES // 2):  # a staircase up, then straight back: > MAX vertices
        zigzag += [(0.25 * (k + 1), 0.25 * k), (0.25 * (k + 1), 0.25 * (k + 1))]
    zigzag.append((0.0, zigzag[-1][1]))
    with pytest.raises(SceneError, match=rf"'rooms\[0\]\.outline': {len(zigzag)} vertices, more than"):
        scene_from_dict(_room(zigzag), source="zigzag.json")
    many = [_floor_box(f"Box_{k}", "Box", (1.5, 1.5), (0.1, 0.1)) for k in range(MAX_BOXES)]
    with pytest.raises(SceneError, match=r"field 'furniture': 1 pieces and 1000 objects, more than MAX_BOXES"):
        scene_from_dict(_room(objects=many), source="many.json")


@pytest.mark.parametrize("sid", ["../kitchen_00", "/etc/passwd", "kitchen 00", "kitchen_00.json", "", "kü_00", None])
def test_unsafe_scene_ids(tmp_path, sid):
    with pytest.raises(SceneError, match=r"scene id .*: expected a non-empty name of letters, digits"):
        load_scene(sid, scenes_dir=tmp_path)


def test_an_id_field_with_a_path_is_refused():
    with pytest.raises(SceneError, match=r"x\.json: field 'id': '\.\./up' has characters other than"):
        scene_from_dict(_room(sid="../up"), source="x.json")


def test_committed_and_generated_scenes_all_validate():
    from ultra_lite.world import scene_generator as gen
    from ultra_lite.world.scene import scene_ids

    committed = scene_ids(SCENES_DIR)
    assert len(committed) == len(gen.all_scene_specs())
    for sid in committed:
        load_scene_file(SCENES_DIR / f"{sid}.json")
    cats = set()
    for category, index in gen.all_scene_specs():
        scene = gen.generate(category, index)
        assert scene_from_dict(scene.to_dict(), source=scene.id) == scene
        cats.add(category)
    assert "apartment" in cats
