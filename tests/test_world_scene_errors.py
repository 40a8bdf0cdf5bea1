"""Bad scene input: each error names the file, the field and the value (issue 2, section 8)."""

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
