"""Bad input, second round: every case fails with one clear line naming the field or the file (or
is handled), nothing is followed through a symlink the user did not name, no output replaces a
non-regular file, a damaged cache entry is recomputed with one warning, a finished job is reused
only under the same code, encoder, profile and overrides, and summaries name the overrides.

One class of case per section: security and data loss, crashes (damaged caches), ranges and
duplicate keys, silent reuse, overrides in summaries, corrupt hand-edited files, viewer input,
env arguments, pruning and temporary files, the meta-test policy's spec."""

import errno
import json
import os
import warnings
from pathlib import Path

import numpy as np
import pytest

from ultra_lite.cli import main
from ultra_lite.runs import LOCK_FILE, RunDir, acquire_lock, release_lock

SMOKE_TRAIN = ["train", "ultra", "--profile", "smoke", "--quiet", "--no-transfer"]


# --------------------------------------------------------------------------- security and data loss


def test_a_lock_symlink_is_refused_and_its_target_untouched(tmp_path, capsys):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    out = tmp_path / "run"
    out.mkdir()
    (out / LOCK_FILE).symlink_to(victim)
    assert main(SMOKE_TRAIN + ["--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert f"{out / LOCK_FILE}: is a symbolic link" in err and len(err.strip().splitlines()) == 1
    assert victim.read_text() == "precious\n"
    assert sorted(p.name for p in out.iterdir()) == [LOCK_FILE]  # nothing written beside it


def test_a_lock_that_is_not_a_regular_file_is_refused(tmp_path):
    d = tmp_path / "run"
    d.mkdir()
    os.mkfifo(d / LOCK_FILE)
    with pytest.raises(ValueError, match="is not a regular file"):
        acquire_lock(d)


def test_a_planted_log_symlink_is_not_appended_through(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    run = RunDir(tmp_path / "run")
    run.path.mkdir()
    run.log_path("transfer").symlink_to(victim)
    with pytest.raises(ValueError, match="symbolic link"):
        run.log("transfer", {"a": 1})
    assert victim.read_text() == "precious\n"


def test_json_output_writes_through_a_fifo_a_device_and_a_symlink(tmp_path):
    import threading

    from ultra_lite.provenance import check_output_path, write_output_json

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = {}
    reader = threading.Thread(target=lambda: got.update(text=fifo.read_text()))
    reader.start()
    check_output_path(fifo, "file", what="--json")
    write_output_json(fifo, {"a": 1})
    reader.join(10)
    assert json.loads(got["text"]) == {"a": 1} and fifo.exists() and not fifo.is_file()  # still a FIFO
    write_output_json("/dev/null", {"a": 1})
    assert Path("/dev/null").is_char_device()
    target = tmp_path / "real.json"
    link = tmp_path / "link.json"
    link.symlink_to(target)
    write_output_json(link, {"b": 2})
    assert link.is_symlink() and json.loads(target.read_text()) == {"b": 2}
    with pytest.raises(ValueError, match="not a regular file"):
        import socket

        s = socket.socket(socket.AF_UNIX)
        s.bind(str(tmp_path / "sock"))
        try:
            write_output_json(tmp_path / "sock", {})
        finally:
            s.close()


def test_a_full_disk_names_the_file(tmp_path, monkeypatch):
    from ultra_lite import provenance

    real = os.fdopen

    class Full:
        def __init__(self, f):
            self.f = f

        def __enter__(self):
            return self

        def __exit__(self, *a):
            self.f.close()

        def write(self, _):
            raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(provenance.os, "fdopen", lambda fd, mode: Full(real(fd, mode)))
    with pytest.raises(OSError) as e:
        provenance.atomic_write_text(tmp_path / "x.json", "{}")
    assert e.value.filename == str(tmp_path / "x.json") and e.value.errno == errno.ENOSPC
    assert list(tmp_path.iterdir()) == []  # the temporary file is gone too


# --------------------------------------------------------------------------- crashes: damaged caches


@pytest.mark.parametrize("damage", [b"", b"PK\x03\x04 not really a zip", "truncated"])
def test_a_damaged_success_table_file_is_recomputed_with_one_warning(tmp_path, damage):
    from ultra_lite.envs import success

    path = tmp_path / "kitchen_00-abc.npz"
    if damage == "truncated":
        success._write_cached(path, "abc", np.ones((10, 3), bool))
        damage = path.read_bytes()[:40]
    path.write_bytes(damage)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        assert success._read_cached(path, "abc", (10, 3)) is None
        assert success._read_cached(path, "abc", (10, 3)) is None  # the second time: no second warning
    msgs = [str(x.message) for x in w]
    assert len(msgs) == 1 and str(path) in msgs[0] and "recomputing" in msgs[0]


def test_an_intact_success_table_file_is_read_back(tmp_path):
    from ultra_lite.envs import success

    table = np.random.default_rng(0).random((10, 3)) > 0.5
    path = tmp_path / "kitchen_00-abc.npz"
    success._write_cached(path, "abc", table)
    assert np.array_equal(success._read_cached(path, "abc", (10, 3)), table)


def test_a_feature_cache_entry_with_nan_is_not_served(tmp_path):
    from ultra_lite.perception import features as F

    arr = np.ones((4, 3), np.float16)
    arr[1, 2] = np.nan
    path = tmp_path / "s-0123456789abcdef.ulf"
    F._write(path, "k" * 16, arr, {})
    out, why = F._read(path, "k" * 16, (4, 3))
    assert out is None and "NaN" in why


def test_an_encoder_with_nan_weights_is_refused(tmp_path):
    import io

    import torch

    from ultra_lite.perception.encoder import ENCODER_PATH, EncoderError, read_encoder

    blob = torch.load(io.BytesIO(ENCODER_PATH.read_bytes()), weights_only=True)
    name = next(iter(blob["state"]))
    blob["state"][name] = torch.full_like(blob["state"][name], float("nan"))
    torch.save(blob, tmp_path / "nan.pt")
    with pytest.raises(EncoderError, match="NaN"):
        read_encoder(tmp_path / "nan.pt")


def test_stale_tmp_files_in_a_shared_cache_are_removed(tmp_path):
    from ultra_lite.perception.features import remove_stale_tmp

    old, new = tmp_path / "a.npz.1.tmp", tmp_path / "b.npz.2.tmp"
    old.write_text("x")
    new.write_text("y")
    os.utime(old, (0, 0))
    assert remove_stale_tmp(tmp_path) == 1
    assert not old.exists() and new.exists()  # a writer may still be writing the recent one


# --------------------------------------------------------------------------- ranges and duplicate keys


@pytest.mark.parametrize("setting, field", [
    ("ultra.num_options=1000", "num_options"), ("ultra.num_options=0", "num_options"),
    ("a2c.max_grad_norm=-1", "max_grad_norm"), ("transfer.master_lr=-1", "master_lr"), ("a2c.gamma=5", "gamma"),
    ("transfer.val_episodes=-1", "val_episodes"), ("ultra.reptile_beta=-3", "reptile_beta"),
    ("transfer.seed=-1", "seed"), ("transfer.updates=-5", "updates"), ("transfer.eval_every=0", "eval_every"),
    ("a2c.rollout_steps=0", "rollout_steps"), ("transfer.num_envs=1000000", "num_envs"),
])
def test_an_out_of_range_override_fails_before_the_run_directory_is_made(tmp_path, capsys, setting, field):
    out = tmp_path / "run"
    assert main(SMOKE_TRAIN + ["--out", str(out), "--set", setting]) == 1
    err = capsys.readouterr().err
    assert f".{field} must be" in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not out.exists()


def test_a_repeated_set_key_is_refused(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(SMOKE_TRAIN + ["--out", str(out), "--set", "a2c.gamma=0.9", "--set", "a2c.gamma=0.8"]) == 1
    assert "--set a2c.gamma: given twice ('0.9' and '0.8')" in capsys.readouterr().err
    assert not out.exists()


def test_configs_check_their_own_ranges():
    from ultra_lite.algos.a2c import A2CConfig
    from ultra_lite.algos.transfer import TransferConfig
    from ultra_lite.algos.ultra import MetaTrainConfig
    from ultra_lite.configs import check_config, ranges_of

    with pytest.raises(ValueError, match=r"A2CConfig.gamma = 5"):
        A2CConfig(gamma=5)
    with pytest.raises(ValueError, match=r"TransferConfig.eval_every = 0"):
        TransferConfig(eval_every=0)
    with pytest.raises(ValueError, match=r"MetaTrainConfig.num_options = 1000"):
        check_config(MetaTrainConfig(num_options=1000))
    for cls in (A2CConfig, TransferConfig, MetaTrainConfig):  # every default within its range
        check_config(cls())
        numeric = {f for f, v in vars(cls()).items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
        assert numeric <= set(ranges_of(cls)), numeric - set(ranges_of(cls))  # one range per numeric field


# --------------------------------------------------------------------------- silent reuse


def test_a_finished_job_is_reused_only_under_the_same_encoder_profile_and_overrides(tmp_path):
    from test_experiments_runner import counting_job

    from ultra_lite.experiments.runner import Job, run_sweep

    def calls(job):
        return int((tmp_path / "runs" / job.key / "calls").read_text())

    base = Job("aa", 0, "smoke", (), "enc1")
    run_sweep([base], counting_job, tmp_path, workers=1, progress=False, fingerprint="f")
    run_sweep([base], counting_job, tmp_path, workers=1, progress=False, fingerprint="f")
    assert calls(base) == 1  # the same identity: reused
    for other in (Job("aa", 0, "smoke", (), "enc2"), Job("aa", 0, "quick", (), "enc2")):
        (res,) = run_sweep([other], counting_job, tmp_path, workers=1, progress=False, fingerprint="f")
        assert calls(other) == 1  # run again, in a fresh run directory (the old one is in stale/)
        assert res["identity"] == other.identity() and res["profile"] == other.profile
    assert len(list((tmp_path / "stale").rglob("jobs/aa__seed0.json"))) >= 1


def test_the_sweeps_jobs_carry_the_encoder_fingerprint(tmp_path, monkeypatch):
    from ultra_lite.experiments.methods import job_encoder
    from ultra_lite.experiments.profiles import get_profile
    from ultra_lite.experiments.registry import get_method
    from ultra_lite.perception.features import resolve_encoder

    assert job_encoder(get_method("ultra"), get_profile("smoke")) == resolve_encoder().fingerprint
    assert job_encoder(get_method("ultra_pixels"), get_profile("smoke")) is None


# --------------------------------------------------------------------------- overrides in summaries


def _fake_result(method, seed, overrides=None, profile="smoke"):
    m = {"success_all": 10.0 + seed, "spl_all": 5.0, "success_l5": 3.0, "spl_l5": 2.0, "n_all": 4, "n_l5": 2}
    out = {"method": method, "method_key": method.lower(), "seed": seed, "profile": profile, "metrics": m,
           "wall_time_s": 1.0}
    if overrides:
        out["overrides"] = overrides
    return out


def test_summaries_name_the_overrides_and_mixed_profiles(tmp_path):
    from ultra_lite.experiments.report import console_report, overrides_note, results_markdown

    plain = [_fake_result("Random", 0), _fake_result("Random", 1)]
    assert overrides_note(plain) is None
    results = [_fake_result("ULTRA", 0, {"transfer.scenes": "test"}), _fake_result("ULTRA", 1, {"transfer.scenes": "test"}),
               _fake_result("Random", 0, profile="quick")]
    note = overrides_note(results)
    assert "ULTRA (seeds 0, 1): transfer.scenes='test'" in note and "Mixed profiles" in note
    assert "transfer.scenes='test'" in results_markdown(tmp_path, results)
    assert "transfer.scenes='test'" in console_report(results)


def test_overrides_that_todays_defaults_equal_are_named_apart():
    from ultra_lite.algos.ultra import MetaTrainConfig
    from ultra_lite.configs import default_of
    from ultra_lite.experiments.report import adopted_overrides, overrides_note

    beta = default_of(MetaTrainConfig, "reptile_beta")
    same = [dict(_fake_result("ULTRA", s, {"ultra.reptile_beta": beta}), profile="ref2m") for s in (0, 1)]
    other = dict(_fake_result("ULTRA", 2, {"ultra.reptile_beta": beta / 2}), profile="ref2m")
    assert all(adopted_overrides(r) for r in same) and not adopted_overrides(other)
    assert not adopted_overrides(dict(_fake_result("Nope", 0, {"ultra.reptile_beta": beta}), profile="ref2m"))
    note = overrides_note(same)
    assert "Settings changed" not in note
    assert f"**Made with --set ultra.reptile_beta={beta!r} before these became the defaults**" in note
    changed, adopted = overrides_note(same + [other]).split("**Made with --set")
    assert f"ULTRA (seed 2): ultra.reptile_beta={beta / 2!r}" in changed and adopted.endswith(": ULTRA (seeds 0, 1).")


def test_a_readme_with_two_results_sections_is_refused(tmp_path):
    from ultra_lite.experiments.report import markers, update_readme

    start, end = markers()
    readme = tmp_path / "README.md"
    readme.write_text(f"{start}\nold\n{end}\n\n{start}\nold\n{end}\n")
    with pytest.raises(ValueError, match="appears 2 times"):
        update_readme(tmp_path, readme)


# --------------------------------------------------------------------------- corrupt hand-edited files


def test_a_job_config_whose_job_is_not_an_object_names_the_file(tmp_path, capsys):
    from ultra_lite.experiments.methods import job_of

    (tmp_path / "config.json").write_text(json.dumps({"fingerprint": "x", "job": "hello"}))
    with pytest.raises(ValueError, match=r"config.json: its \"job\" entry is 'hello'"):
        job_of(tmp_path)
    assert main(["transfer", str(tmp_path)]) == 1
    assert "config.json" in capsys.readouterr().err


def test_a_config_json_that_is_a_list_names_the_file(tmp_path):
    (tmp_path / "config.json").write_text("[]")
    with pytest.raises(ValueError, match=r"config.json: a JSON list"):
        RunDir(tmp_path).read_config()


@pytest.mark.parametrize("sidecar", ["[]", '"x"', "3"])
def test_a_sidecar_that_is_not_an_object_is_a_checkpoint_error(tmp_path, sidecar):
    from ultra_lite.runs import CheckpointError, load_checkpoint, save_checkpoint

    path = save_checkpoint(tmp_path / "c.pt", {"a": 1}, {"kind": "x"})
    path.with_suffix(".json").write_text(sidecar)
    with pytest.raises(CheckpointError, match="c.json: a sidecar is a JSON object"):
        load_checkpoint(path)


def test_a_sidecar_asking_for_a_huge_network_is_refused_before_any_allocation(tmp_path):
    from ultra_lite.agents.policies import make_policy
    from ultra_lite.algos.transfer import load_policy, save_policy
    from ultra_lite.runs import CheckpointError

    with pytest.raises(ValueError, match="num_options=100000"):
        make_policy({"policy": "hierarchical", "num_options": 100000, "goal": "vector", "goal_dim": 8})
    policy = make_policy({"policy": "flat", "goal": "vector", "goal_dim": 8, "perception": "pixels"})
    path = save_policy(tmp_path / "p.pt", policy, {})
    side = json.loads(path.with_suffix(".json").read_text())
    side["policy_spec"]["hidden"] = 10**7
    path.with_suffix(".json").write_text(json.dumps(side))
    with pytest.raises(CheckpointError, match=r"p.pt: its sidecar's policy spec: hidden=10000000"):
        load_policy(path)


@pytest.mark.parametrize("body, why", [
    ('{"method": "A3C", "metrics": {"success_all": "high"}}', "metric 'success_all' is 'high'"),
    ('{"method": "A3C"}', "a result file without a method name or metrics"),
    ('{"method": "A3C", "metr', "corrupt result file"),
    ("[]", "a result file is a JSON object"),
])
def test_a_damaged_job_result_names_the_file(tmp_path, capsys, body, why):
    from ultra_lite.experiments.runner import load_results

    (tmp_path / "jobs").mkdir()
    (tmp_path / "jobs" / "a3c__seed0.json").write_text(body)
    with pytest.raises(ValueError, match="a3c__seed0.json: " + why.replace("(", r"\(").replace(")", r"\)")):
        load_results(tmp_path)
    assert main(["figures", "--run", str(tmp_path), "--out", str(tmp_path / "figs")]) == 2
    err = capsys.readouterr().err
    assert "a3c__seed0.json" in err and "Traceback" not in err


def test_figures_refuses_negative_counts(capsys):
    with pytest.raises(SystemExit):
        main(["figures", "--run", ".", "--out", "x", "--max-scenes", "-1"])
    with pytest.raises(SystemExit):
        main(["figures", "--run", ".", "--out", "x", "--val-episodes", "-5"])
    assert "must be at least 1" in capsys.readouterr().err


# --------------------------------------------------------------------------- viewer input


@pytest.mark.parametrize("text, why", [
    ('{"records": [{"scene": "kitchen_00", "poses": [[0, 0, 0, 0]]', "not valid JSON"),
    ('{"records": []} trailing junk\nmore junk', "not valid JSON"),
    ('{"records": [{"scene": "kitchen_00"}]}', "no episode record with a trajectory"),
    ('{"records": [{"scene": 7, "poses": [[0, 0, 0, 0]]}]}', "scene is 7"),
    ('{"records": [{"scene": "kitchen_00", "poses": [["a", "b"]]}]}', "poses is not a list"),
])
def test_bad_episode_files_name_the_file(tmp_path, capsys, text, why):
    from ultra_lite.viz.loaders import load_records

    path = tmp_path / "eps.json"
    path.write_text(text)
    with pytest.raises(ValueError, match=why):
        load_records(path, strict=True)
    assert main(["view", "--episodes", str(path), "--port", "0"]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "give --scene" not in err and "Traceback" not in err


def test_an_ipv6_viewer_url_is_bracketed():
    from ultra_lite.viz.viewer import ViewerHandle

    h = ViewerHandle.__new__(ViewerHandle)
    h.host, h.port = "::1", 8080
    assert h.url == "http://[::1]:8080"


# --------------------------------------------------------------------------- env arguments


@pytest.mark.parametrize("kwargs, why", [
    ({"width": -5}, "width=-5"), ({"width": 64.5}, "width=64.5"), ({"height": True}, "height=True"),
    ({"scenes": 3}, "scenes=3"),
])
def test_bad_env_arguments_name_the_argument(kwargs, why):
    import gymnasium as gym

    from ultra_lite.envs import OBJECT_GOAL_ID

    with pytest.raises(ValueError, match=why):
        gym.make(OBJECT_GOAL_ID, observation="rgb", **kwargs)


def test_a_scene_id_string_is_one_scene_and_a_bool_is_no_action():
    import gymnasium as gym

    from ultra_lite.envs import OBJECT_GOAL_ID

    env = gym.make(OBJECT_GOAL_ID, scenes="kitchen_00", observation="rgb")
    assert env.unwrapped.table.scene_ids == ("kitchen_00",)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action=True"):
        env.step(True)


# --------------------------------------------------------------------------- pruning and temporary files


def test_numbered_checkpoints_are_pruned_and_named_ones_kept(tmp_path):
    from ultra_lite.runs import KEEP_CHECKPOINTS, save_checkpoint

    save_checkpoint(tmp_path / "transfer_best.pt", {"a": 0}, {})
    for i in range(1, 7):
        save_checkpoint(tmp_path / f"meta_train_{i:06d}.pt", {"a": i}, {})
    names = sorted(p.name for p in tmp_path.iterdir())
    kept = [f"meta_train_{i:06d}" for i in range(7 - KEEP_CHECKPOINTS, 7)]
    assert names == sorted([f"{k}.{e}" for k in kept for e in ("json", "pt")] + ["transfer_best.json",
                                                                                  "transfer_best.pt"])


def test_a_run_directory_drops_the_tmp_files_of_a_killed_writer(tmp_path):
    run = RunDir(tmp_path / "run")
    run.init("job", {"a": 1})
    release_lock(run.path)
    left = [run.path / ".config.json.abc.tmp", run.checkpoints / ".meta_train_000003.pt.xyz.tmp"]
    for p in left:
        p.write_text("partial")
    run.init("job", {"a": 1})
    release_lock(run.path)
    assert not any(p.exists() for p in left)
    assert (run.path / "config.json").is_file()


# --------------------------------------------------------------------------- the meta-test policy's spec


def test_the_meta_test_policy_follows_the_pretrainings_structure():
    from ultra_lite.experiments.methods import meta_test_policy_spec, pretrain_config
    from ultra_lite.experiments.profiles import get_profile
    from ultra_lite.experiments.registry import get_method

    spec, prof = get_method("ultra"), get_profile("smoke")
    ov = {"ultra.num_options": "5", "ultra.option_len": "3"}
    pre = pretrain_config(spec, prof, 0, ov)
    got = meta_test_policy_spec(spec, prof, ov)
    assert (got["num_options"], got["option_len"]) == (pre.num_options, pre.option_len) == (5, 3)
    from ultra_lite.experiments.methods import job_config

    cfg = job_config(spec, prof, 0, ov)
    assert cfg["K"] == cfg["architecture"]["K"] == 5  # the job records the K its networks have
    with pytest.raises(ValueError, match=r"transfer.image_size"):
        meta_test_policy_spec(spec, prof, {"transfer.image_size": "32"})


def test_a_sweep_drops_the_tmp_files_of_a_killed_sweep(tmp_path):
    from test_experiments_runner import counting_job

    from ultra_lite.experiments.runner import Job, run_sweep

    (tmp_path / "jobs").mkdir()
    left = [tmp_path / ".sweeps.jsonl.abc.tmp", tmp_path / "jobs" / ".aa__seed0.json.xyz.tmp"]
    for p in left:
        p.write_text("partial")
    run_sweep([Job("aa", 0, "smoke")], counting_job, tmp_path, workers=1, progress=False, fingerprint="f")
    assert not any(p.exists() for p in left)


@pytest.mark.parametrize("command, promise", [("pretrain-encoder", False), ("train", True)])
def test_ctrl_c_promises_a_resume_only_where_there_is_one(monkeypatch, capsys, command, promise):
    from ultra_lite.cli import experiments as cli_experiments
    from ultra_lite.cli import perception as cli_perception

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli_perception, "_pretrain", interrupted)
    monkeypatch.setattr(cli_experiments, "cmd_train", interrupted)
    argv = [command] if command == "pretrain-encoder" else ["train", "ultra", "--profile", "smoke"]
    assert main(argv) == 130
    err = capsys.readouterr().err
    assert "interrupted" in err and ("resumes" in err) == promise


def test_an_unwritable_cache_warns_once(tmp_path):
    from ultra_lite.envs import success

    blocker = tmp_path / "cache_is_a_file"
    blocker.write_text("")
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        for scene in ("kitchen_00", "kitchen_01"):
            success._write_cached(blocker / "success" / f"{scene}-abc.npz", "abc", np.ones((2, 3), bool))
    msgs = [str(x.message) for x in w if issubclass(x.category, UserWarning)]
    assert len(msgs) == 1 and "cannot be written" in msgs[0] and "ULTRA_LITE_CACHE" in msgs[0]


def test_a_meta_testing_override_that_contradicts_the_pretraining_makes_no_directory(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(SMOKE_TRAIN + ["--out", str(out), "--set", "transfer.image_size=32"]) == 1
    assert "ultra.image_size and transfer.image_size" in capsys.readouterr().err
    assert not out.exists()
