"""``ultra-lite bench train`` runs and reports every figure (timings are not checked: that is
the benchmark's job, not the tests')."""

import pytest

from ultra_lite.algos import bench


@pytest.mark.parametrize("perception", ["features", "pixels"])
def test_bench_train_reports_every_figure(perception):
    res = bench.bench_train(quick=True, num_envs=2, rollout_steps=2, modes=("master",), perception=perception)
    assert res["settings"]["perception"] == perception
    assert res["targets"] == bench.TARGETS_BY_PERCEPTION[perception]
    r = res["master"]
    assert r["e2e_fps"] > 0 and r["learner_fps"] > 0
    assert len(r["two_process_fps"]) == 2 and all(v > 0 for v in r["two_process_fps"])
    assert r["two_process_speedup"] == sum(r["two_process_fps"]) / r["e2e_fps"]
    text = bench.format_report(res)
    assert "[master] end-to-end" in text and "two processes" in text and "[joint]" not in text
    assert res["settings"]["windows"] == 3 and "median of 3 windows" in text.splitlines()[0]
    assert f"perception={perception}" in text.splitlines()[0]


def test_bench_refuses_an_unknown_perception():
    with pytest.raises(ValueError, match="perception='rgb'"):
        bench.bench_train(quick=True, perception="rgb")
    from ultra_lite.cli import main

    with pytest.raises(SystemExit):
        main(["bench", "train", "--perception", "rgb"])


def test_train_reports_the_median_window(monkeypatch):
    """``_train`` times its updates in equal windows and returns the median window's frames/s,
    so one slow window (a stall of the shared machine) does not move the figure."""
    clock = iter([0.0, 1.0, 1.0, 11.0, 11.0, 12.0, 12.0, 12.5])  # windows of 1, 10, 1 and 0.5 s
    monkeypatch.setattr(bench.time, "perf_counter", lambda: next(clock))
    env = bench._ReplayEnv([], {}, 1)
    calls = []
    monkeypatch.setattr(bench, "collect_rollout", lambda *a: calls.append(1) or _FakeRollout())
    monkeypatch.setattr(bench, "a2c_loss", lambda *a: (_FAKE_PARAM.sum() * 0.0, {}))
    monkeypatch.setattr(bench.Runner, "start", classmethod(lambda cls, env, policy: None))
    policy = type("P", (), {"num_options": 7})()
    fps = bench._train(env, policy, [_FAKE_PARAM], updates=8, rollout_steps=1, seed=0, windows=4)
    assert len(calls) == 8  # 8 updates, 2 a window
    assert fps == 640.0  # windows: 640, 64, 640, 1280 frames/s -> median 640


_FAKE_PARAM = __import__("torch").zeros(1, requires_grad=True)


class _FakeRollout:
    num_frames = 320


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

    seen = []

    def fake(quick=False, num_envs=bench.NUM_ENVS, rollout_steps=bench.T_STEPS, perception="features", **kw):
        seen.append((quick, num_envs, rollout_steps, perception))
        return {"settings": {"num_envs": num_envs, "rollout_steps": rollout_steps, "image": "64x64", "policy": "p"},
                "targets": bench.TARGETS}

    monkeypatch.setattr(bench, "bench_train", fake)
    assert main(["bench", "train", "--quick", "--num-envs", "8"]) == 0
    assert main(["bench", "train", "--quick"]) == 0
    assert main(["bench", "train", "--quick", "--perception", "pixels"]) == 0
    assert seen == [(True, 8, bench.T_STEPS, "features"), (True, 32, 10, "features"), (True, 32, 10, "pixels")]
    out = capsys.readouterr().out
    assert "B=8, T=10" in out and "B=32, T=10" in out


def test_the_bench_and_every_training_profile_take_b_and_t_from_one_source():
    """B and T have one source, ``algos.a2c.NUM_ENVS`` and ``ROLLOUT_STEPS``: the bench's default,
    every training profile but smoke, and the configs a job is given (pre-training and
    meta-testing) are what the profile says, so the bench times the speed training gets."""
    from ultra_lite.algos.a2c import NUM_ENVS, ROLLOUT_STEPS, A2CConfig
    from ultra_lite.experiments.methods import job_configs
    from ultra_lite.experiments.profiles import PROFILES

    assert (bench.NUM_ENVS, bench.T_STEPS, A2CConfig().rollout_steps) == (NUM_ENVS, ROLLOUT_STEPS, ROLLOUT_STEPS)
    for name, prof in PROFILES.items():
        if name != "smoke":
            assert (prof.num_envs, prof.rollout_steps) == (NUM_ENVS, ROLLOUT_STEPS), name
        for method in ("ultra", "a3c_random_gen", "diayn"):
            cfg = job_configs(method, name)
            assert (cfg.pretrain.num_envs, cfg.pretrain.a2c.rollout_steps) == (prof.num_envs, prof.rollout_steps)
            assert (cfg.transfer.num_envs, cfg.transfer.a2c.rollout_steps) == (prof.num_envs, prof.rollout_steps)
    assert (PROFILES["smoke"].num_envs, PROFILES["smoke"].rollout_steps) != (NUM_ENVS, ROLLOUT_STEPS)
