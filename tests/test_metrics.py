"""Success, SPL and the L convention on hand-made episodes."""

import math

import pytest

from ultra_lite.envs.metrics import path_length_from_actions, spl_term, summarize, summarize_by


def test_l_counts_poses_start_included():
    assert path_length_from_actions(0) == 1  # already at a success pose: the path is the start alone
    assert path_length_from_actions(4) == 5
    with pytest.raises(ValueError, match="num_actions=-1"):
        path_length_from_actions(-1)


def test_optimal_episode_has_spl_one():
    # 4 moves then Done: 5 actions taken, L = 5 poses.
    assert spl_term(True, shortest=5, taken=5) == 1.0
    assert spl_term(True, shortest=5, taken=10) == 0.5
    assert spl_term(False, shortest=5, taken=5) == 0.0
    # A path shorter than L cannot happen, but max(p, l) keeps SPL at most 1.
    assert spl_term(True, shortest=5, taken=3) == 1.0


def test_summarize_hand_made():
    records = [
        {"success": True, "L": 3, "steps": 3},  # spl 1
        {"success": True, "L": 6, "steps": 12},  # spl 0.5, long
        {"success": False, "L": 8, "steps": 100},  # long
        {"success": True, "L": 5, "steps": 20},  # spl 0.25, long
    ]
    s = summarize(records)
    assert s["n_all"] == 4 and s["n_l5"] == 3
    assert s["success_all"] == pytest.approx(75.0)
    assert s["spl_all"] == pytest.approx(100 * (1 + 0.5 + 0 + 0.25) / 4)
    assert s["success_l5"] == pytest.approx(100 * 2 / 3)
    assert s["spl_l5"] == pytest.approx(100 * (0.5 + 0 + 0.25) / 3)


def test_summarize_empty_long_bucket_is_nan():
    s = summarize([{"success": True, "L": 2, "steps": 2}])
    assert s["n_l5"] == 0 and math.isnan(s["success_l5"])


def test_summarize_by_category():
    recs = [
        {"success": True, "L": 2, "steps": 2, "category": "kitchen"},
        {"success": False, "L": 2, "steps": 9, "category": "bedroom"},
    ]
    by = summarize_by(recs, "category")
    assert by["kitchen"]["success_all"] == 100.0 and by["bedroom"]["success_all"] == 0.0


def test_bad_lengths_are_errors():
    with pytest.raises(ValueError, match="shortest=0"):
        spl_term(True, 0, 3)
