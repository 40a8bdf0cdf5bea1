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


def test_budget_compares_each_row_with_the_lower_budget_run(results, tmp_path, monkeypatch):
    """``budget``: the rows of the reference directory against the same rows of the lower-budget
    run; which rose or fell beyond noise, and whether A3C clears Random at the bigger budget."""
    import ultra_lite.experiments.findings as findings

    small = tmp_path / "small"
    for key, name, base in (("random", "Random", 8.0), ("a3c", "A3C (learn from scratch)", 50.0),
                            ("ultra", "ULTRA", 30.5)):
        for seed in range(3):
            _job(small, key, name, seed, base + seed)
    for out, frames in ((results, 2_048_000), (small, 1_433_600)):
        for path in (out / "jobs").glob("*.json"):
            job = json.loads(path.read_text())
            trained = job["method_key"] != "random"
            job["config"] = {"fairness": {"pretrain_frames": frames * trained, "meta_test_frames": frames * trained}}
            path.write_text(json.dumps(job))
    monkeypatch.setattr(findings, "budget_results_dir", lambda: small)
    text = reference_findings("budget", results)
    assert "- **A3C (learn from scratch):** 61.00 ± 2.48 % Success (All) at 2,048,000 + 2,048,000 frames" in text
    assert "against 51.00 ± 2.48 % at 1,433,600 + 1,433,600: above it beyond noise" in text
    assert "- **ULTRA:** 31.00 ± 2.48 %" in text and "31.50 ± 2.48 % at 1,433,600 + 1,433,600: below it within noise" in text
    assert "Random:" not in text  # Random trains nothing: no row of its own
    assert "Beyond noise, 1 of 2 rows rose with the budget (A3C (learn from scratch)) and 0 fell." in text
    assert "At this budget A3C 61.00 ± 2.48 % (3 seeds) is above Random" in text


def test_algorithm1_counts_the_curriculum_targets_met_per_seed(results):
    """The curriculum numbers of each ULTRA job's log against the kit's targets: a seed whose r
    sits at 0.5 on every task meets the frontier target, one at r = 0 meets neither; a seed whose
    distance falls is not counted as rising."""
    from ultra_lite.experiments.findings import _frontier_text

    def log(r, d0, d1, n=60):
        return [{"learner/success_rate": r, "generator/distance": d0 + (d1 - d0) * i / (n - 1), "generator/steps": 3}
                for i in range(n)]

    text = _frontier_text([log(0.5, 2, 4), log(0.0, 3, 2)])
    assert "on 100, 0 % of them" in text and "met in 1 of 2" in text
    assert "r = 0 on 0, 100 %" in text
    assert "+3.39, -1.69 actions per 100 tasks (positive in 1 of 2)" in text
    assert "Reptile" not in text  # no Reptile numbers in these logs: nothing said of them
    assert "one action away" not in text  # no task one action away in these logs
    assert "A θ held at θ_0 meets the frontier and r = 0 targets on some seeds" in text  # the null, always said
    near = [{"learner/success_rate": 0.4 if i < 30 else 0.7, "generator/distance": 1, "generator/steps": 2}
            for i in range(60)]
    text = _frontier_text([near, log(0.5, 2, 4)])
    assert "r went from the run's first half to its second 0.40 → 0.70 (up in 1 of 1)" in text
    for seed, (r, d0, d1) in enumerate(((0.5, 2, 4), (0.1, 2, 2.5), (0.3, 3, 3.5))):
        run = results / "runs" / f"ultra__seed{seed}" / "pretrain"
        run.mkdir(parents=True)
        (run / "meta_train.jsonl").write_text("".join(json.dumps(x) + "\n" for x in log(r, d0, d1)))
    text = reference_findings("algorithm1", results)
    assert "Each of the 3 reference ULTRA jobs ran 60 tasks" in text
    assert "on 100, 0, 100 % of them (the kit's target ≥ 30 %: met in 2 of 3)" in text


def test_subpolicies_reads_the_k_sweep_against_k7(tmp_path):
    """Figure 5's paragraph names the claim's reason and where Success peaks and bottoms, each
    against K = 7 by the noise rule; with no sweep it says Figure 5 cannot be read."""
    import json as _json

    base = {7: 50.0, 4: 30.0, 5: 40.0, 9: 51.0}
    for k, s in base.items():
        if k == 4:  # ULTRA alone so far
            assert "holds no K sweep" in reference_findings("subpolicies", tmp_path)
        for seed in range(3):
            key = "ultra" if k == 7 else f"ultra_k{k}"
            name = "ULTRA" if k == 7 else f"ULTRA (K={k})"
            metrics = {m: s + seed for m in METRICS} | {"n_all": 1000, "n_l5": 500}
            (tmp_path / "jobs").mkdir(parents=True, exist_ok=True)
            (tmp_path / "jobs" / f"{key}__seed{seed}.json").write_text(_json.dumps(
                {"method_key": key, "method": name, "seed": seed, "profile": "ref", "K": k, "metrics": metrics}))
    text = reference_findings("subpolicies", tmp_path)
    assert "K = 4: 31.00 ± 2.48 (3 seeds)" in text and "Figure 5's claim: does not hold (" in text
    # K = 4 (30-32) is apart from K = 7 (50-52); K = 9 (51-53) overlaps it
    assert "lowest at K = 4 (beyond noise of K = 7) and highest at K = 9 (within noise of K = 7)" in text
