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


def test_bench_cli_rejects_a_bad_number_of_envs(capsys):
    import pytest

    from ultra_lite.cli import main

    for bad in ("0", "-3", "many"):
        with pytest.raises(SystemExit) as e:
            main(["bench", "train", "--num-envs", bad])
        assert e.value.code == 2
        assert f"--num-envs={bad!r}: expected a whole number >= 1" in capsys.readouterr().err


def test_bench_cli_passes_the_number_of_envs(monkeypatch, capsys):
    from ultra_lite.cli import main

    seen = {}

    def fake(quick=False, num_envs=16, **kw):
        seen.update(quick=quick, num_envs=num_envs)
        return {"settings": {"num_envs": num_envs, "rollout_steps": 20, "image": "64x64", "policy": "p"},
                "targets": bench.TARGETS}

    monkeypatch.setattr(bench, "bench_train", fake)
    assert main(["bench", "train", "--quick", "--num-envs", "32"]) == 0
    assert seen == {"quick": True, "num_envs": 32} and "B=32" in capsys.readouterr().out
