"""The notebooks' opening paragraphs (experiments/findings.py): written from result files."""

import json

import pytest

from ultra_lite.experiments.findings import TOPICS, curriculum_change, paired_difference, reference_findings
from ultra_lite.experiments.tables import METRICS


def _job(out, key, name, seed, success):
    metrics = {k: success for k in METRICS} | {"n_all": 1000, "n_l5": 500}
    (out / "jobs").mkdir(parents=True, exist_ok=True)
    (out / "jobs" / f"{key}__seed{seed}.json").write_text(json.dumps(
        {"method_key": key, "method": name, "seed": seed, "profile": "ref", "K": 7, "metrics": metrics}))


@pytest.fixture()
def results(tmp_path):
    rows = {"random": ("Random", 8.0), "a3c": ("A3C (learn from scratch)", 60.0), "ultra": ("ULTRA", 30.0),
            "ultra_no_hier": ("ULTRA - hierarchical policy", 66.0), "ultra_no_meta": ("ULTRA - meta-RL update", 50.0),
            "ultra_no_adv": ("ULTRA - adversarial training", 45.0)}
    for key, (name, base) in rows.items():
        for seed in range(3):
            _job(tmp_path, key, name, seed, base + seed)
    return tmp_path


def test_every_topic_is_written_from_the_files(results):
    for topic in TOPICS:
        text = reference_findings(topic, results)
        assert str(results) in text  # names the directory it read
    t1 = reference_findings("table1", results)
    assert "ULTRA 31.00 ± 2.48 % (3 seeds)" in t1  # 30, 31, 32: mean 31, t(2) * 1 / sqrt(3)


def test_table2_says_when_every_removal_raises_ultra(results):
    text = reference_findings("table2", results)
    assert "below 3 of these 3 rows" in text
    assert "Every removal of one of ULTRA's parts *raises* its Success" in text


def test_paired_difference_uses_the_common_seeds(results):
    _job(results, "ultra", "ULTRA", 7, 100.0)  # a seed the ablation lacks: not paired
    m, h, k = paired_difference(
        [json.loads(p.read_text()) for p in (results / "jobs").glob("*.json")], "ULTRA", "ULTRA - meta-RL update")
    assert (m, k) == (-20.0, 3) and h == 0.0


def test_curriculum_change_needs_two_windows():
    log = [{"generator/distance": 1.0}] * 20 + [{"generator/distance": 4.0}] * 20
    assert curriculum_change(log, "generator/distance") == 3.0
    assert curriculum_change(log[:30], "generator/distance") != curriculum_change(log[:30], "generator/distance")  # NaN


def test_no_results_and_unknown_topic(tmp_path):
    assert "No committed results" in reference_findings("table1", tmp_path)
    with pytest.raises(ValueError, match="topic 'table3'"):
        reference_findings("table3", tmp_path)


def test_table2_reads_the_generator_rows_pretraining_episodes(results):
    """A3C with a generator: frames per pre-training episode from the jobs' ``pretrain`` summaries;
    under two, the paragraph says the pre-training learned to stop."""
    for seed, episodes in enumerate((990, 1000, 980)):
        path = results / "jobs" / f"a3c_random_gen__seed{seed}.json"
        _job(results, "a3c_random_gen", "A3C + random generator", seed, 61.0)
        job = json.loads(path.read_text()) | {"pretrain": {"frames": 1000, "episodes": episodes, "success_rate": 0.001}}
        path.write_text(json.dumps(job))
    text = reference_findings("table2", results)
    assert "A3C + random generator 1.01 frames an episode, 0.10 % of episodes successful" in text
    assert "learned to stop" in text
    job = json.loads(path.read_text())
    job["pretrain"]["episodes"] = 200  # five frames an episode: no collapse to report
    path.write_text(json.dumps(job))
    assert "learned to stop" not in reference_findings("table2", results)
