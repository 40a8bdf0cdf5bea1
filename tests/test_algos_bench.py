"""``ultra-lite bench train`` runs and reports every figure (timings are not checked: that is
the benchmark's job, not the tests')."""

from ultra_lite.algos import bench


def test_bench_train_reports_every_figure():
    res = bench.bench_train(quick=True, num_envs=2, rollout_steps=2, modes=("master",))
    r = res["master"]
    assert r["e2e_fps"] > 0 and r["learner_fps"] > 0
    assert len(r["two_process_fps"]) == 2 and all(v > 0 for v in r["two_process_fps"])
    assert r["two_process_speedup"] == sum(r["two_process_fps"]) / r["e2e_fps"]
    text = bench.format_report(res)
    assert "[master] end-to-end" in text and "two processes" in text and "[joint]" not in text
