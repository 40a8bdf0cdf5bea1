"""data/splits.json: the paper's split sizes, disjoint, complete, reproducible."""

from __future__ import annotations

import json

import pytest

from ultra_lite.world.scene import CATEGORIES, scene_ids
from ultra_lite.world.splits import (
    SPLIT_NAMES,
    SPLITS_PATH,
    SplitError,
    load_splits,
    make_splits,
    split_scenes,
    splits_json,
)


def test_committed_file_is_the_seeded_shuffle():
    assert SPLITS_PATH.read_text() == splits_json(make_splits())


def test_sizes_per_category():
    sizes = {"meta_train": 15, "train": 5, "val": 5, "test": 5}
    for name, per_category in sizes.items():
        ids = split_scenes(name)
        for category in CATEGORIES:
            assert sum(s.startswith(category + "_") for s in ids) == per_category, (name, category)
    assert split_scenes("apartments") == [f"apartment_{k:02d}" for k in range(10)]


def test_disjoint_and_complete():
    all_ids = [s for name in SPLIT_NAMES for s in split_scenes(name)]
    assert len(all_ids) == len(set(all_ids)) == 130
    assert sorted(all_ids) == scene_ids()


def test_unknown_split_is_named():
    with pytest.raises(
        SplitError, match=r"unknown split 'validation'.*meta_train, train, val, test, apartments"
    ):
        split_scenes("validation")


def test_malformed_splits_file_is_named(tmp_path):
    bad = tmp_path / "splits.json"
    bad.write_text(json.dumps({**make_splits(), "val": "kitchen_00"}))
    with pytest.raises(SplitError, match=r"field 'val': expected a list of scene ids, got 'kitchen_00'"):
        load_splits(bad)
    bad.write_text("{")
    with pytest.raises(SplitError, match="not valid JSON"):
        load_splits(bad)
    with pytest.raises(SplitError, match="not found"):
        load_splits(tmp_path / "missing.json")
