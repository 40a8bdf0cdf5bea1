"""scripts/tuning/skills_at_meta_test.py: how evenly a log's masters chose their options."""

import importlib.util
import json
from pathlib import Path

import pytest

_PATH = Path(__file__).resolve().parents[1] / "scripts" / "tuning" / "skills_at_meta_test.py"
_spec = importlib.util.spec_from_file_location("skills_at_meta_test", _PATH)
sm = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(sm)


def _log(tmp_path, shares):
    path = tmp_path / "meta_train.jsonl"
    path.write_text("".join(json.dumps({"task": i, "master/option_share": s}) + "\n" for i, s in enumerate(shares)))
    return path


def test_an_even_master_scores_one_and_a_master_of_one_option_zero(tmp_path):
    even = sm.choice_evenness(_log(tmp_path, [[0.25] * 4, [0.25] * 4]))
    assert even["entropy_over_log_k"] == pytest.approx(1.0) and even["largest_share"] == pytest.approx(0.25)
    assert even["K"] == 4 and even["tasks"] == 2 and even["uniform_share"] == 0.25
    one = sm.choice_evenness(_log(tmp_path, [[0.0, 1.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]]))
    assert one["entropy_over_log_k"] == pytest.approx(0.0) and one["largest_share"] == pytest.approx(1.0)
    half = sm.choice_evenness(_log(tmp_path, [[0.5, 0.5, 0.0, 0.0]]))
    assert half["entropy_over_log_k"] == pytest.approx(0.5)  # log 2 / log 4


def test_a_log_without_option_shares_is_an_error_naming_it(tmp_path):
    path = tmp_path / "meta_train.jsonl"
    path.write_text(json.dumps({"task": 0}) + "\n")
    with pytest.raises(ValueError, match=r"1 of 1 tasks log no 'master/option_share' \(tasks \[0\]\)"):
        sm.choice_evenness(path)
    path.write_text(json.dumps({"task": 0, "master/option_share": []}) + "\n")
    with pytest.raises(ValueError, match="meta_train.jsonl"):
        sm.choice_evenness(path)
