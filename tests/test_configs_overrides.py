"""``--set SECTION.FIELD=VALUE``: any config field overridable, checked before any work, recorded,
and part of a job's identity; and ``agents.policies``' one spec per network."""

import json

import pytest
import torch

from ultra_lite.cli import main
from ultra_lite.experiments.methods import job_config, job_configs, resolve_overrides
from ultra_lite.experiments.profiles import get_profile
from ultra_lite.experiments.registry import get_method


@pytest.mark.parametrize("path, value, words", [
    ("ultra.beta", "1.0", ["'beta'", "reptile_beta"]),
    ("a2c.lr", "1e-4", ["A2CConfig", "'lr'"]),
    ("ultra.reptile_beta", "abc", ["ultra.reptile_beta=abc", "not a number"]),
    ("transfer.updates", "1.5", ["transfer.updates=1.5", "not an integer"]),
    ("ultra.generator", "bogus", ["ultra.generator=bogus", "'adversarial'"]),
    ("diayn.inner_lr", "0.5", ["no section 'diayn'"]),
    ("ultra.a2c", "3", ["is a section"]),
    ("ultra.master_lr", "nan", ["not a finite number"]),
])
def test_a_bad_override_names_the_field_and_the_value(path, value, words):
    with pytest.raises(ValueError) as e:
        resolve_overrides(get_method("ultra"), get_profile("smoke"), {path: value})
    assert all(w in str(e.value) for w in words), str(e.value)


def test_overrides_reach_the_configs_typed_and_are_recorded():
    o = {"ultra.reptile_beta": "1", "a2c.entropy_coef": "0.02", "transfer.freeze_shared": "false",
         "ultra.a2c.gamma": "0.9"}
    cfg = job_configs("ultra", "smoke", overrides=o)
    assert cfg.pretrain.reptile_beta == 1.0 and isinstance(cfg.pretrain.reptile_beta, float)
    assert cfg.pretrain.a2c.entropy_coef == cfg.transfer.a2c.entropy_coef == 0.02
    assert cfg.pretrain.a2c.gamma == 0.9 and cfg.transfer.a2c.gamma == job_configs("ultra", "smoke").transfer.a2c.gamma
    assert cfg.transfer.freeze_shared is False
    spec, prof = get_method("ultra"), get_profile("smoke")
    recorded = job_config(spec, prof, 0, o)
    assert recorded["overrides"] == {"a2c.entropy_coef": 0.02, "transfer.freeze_shared": False,
                                     "ultra.a2c.gamma": 0.9, "ultra.reptile_beta": 1.0}
    assert recorded["pretrain"]["settings"]["reptile_beta"] == 1.0
    assert "overrides" not in job_config(spec, prof, 0)
    # read back from config.json (typed values), they give the same job
    assert job_config(spec, prof, 0, json.loads(json.dumps(recorded["overrides"]))) == recorded


def test_a_bad_override_fails_before_the_run_directory_is_made(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["train", "ultra", "--profile", "smoke", "--out", str(out), "--set", "ultra.beta=1.0"]) != 0
    assert "ultra.beta=1.0" in capsys.readouterr().err
    assert not out.exists()


def test_a_run_with_other_overrides_is_never_resumed_and_the_refusal_changes_nothing(tmp_path):
    out = tmp_path / "run"
    base = ["train", "ultra", "--profile", "smoke", "--out", str(out), "--no-transfer", "--quiet"]
    assert main(base + ["--set", "ultra.reptile_beta=0.5"]) == 0
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["job"]["overrides"] == {"ultra.reptile_beta": 0.5}
    assert cfg["job"]["pretrain"]["settings"]["reptile_beta"] == 0.5
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    for other in ([], ["--set", "ultra.reptile_beta=0.25"]):
        assert main(base + other) != 0
        assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    assert main(base + ["--set", "ultra.reptile_beta=0.50"]) == 0  # the same settings resume


def _fake_job(method, seed, profile, run_dir, overrides=None):
    return {"method": method, "metrics": {}, "seen": overrides}


def test_a_sweep_passes_each_job_its_overrides_and_refuses_a_directory_made_with_others(tmp_path):
    from ultra_lite.experiments.methods import check_sweep_overrides
    from ultra_lite.experiments.runner import Job, run_sweep
    from ultra_lite.provenance import code_fingerprint

    fp = code_fingerprint()
    jobs = [Job("ultra", 0, "smoke", (("ultra.reptile_beta", 1.0),)), Job("a3c", 0, "smoke")]
    res = run_sweep(jobs, _fake_job, tmp_path, workers=1, progress=False)
    assert [r["seen"] for r in res] == [{"ultra.reptile_beta": 1.0}, None]
    for r in res:  # as run_method records them
        path = tmp_path / "jobs" / f"{r['method_key']}__seed0.json"
        path.write_text(json.dumps({**r, "overrides": r["seen"] or {}}))
    check_sweep_overrides(tmp_path, jobs, fp)  # the same overrides: resumable
    with pytest.raises(ValueError, match="ultra__seed0 was made with overrides"):
        check_sweep_overrides(tmp_path, [Job("ultra", 0, "smoke")], fp)
    check_sweep_overrides(tmp_path, [Job("ultra", 0, "smoke")], "other code")  # stale anyway: rerun


def test_a_policy_spec_rebuilds_the_same_network():
    from ultra_lite.agents.policies import make_policy, policy_spec

    for spec in ({"policy": "hierarchical", "num_options": 3, "option_len": 2, "goal": "vector", "goal_dim": 5,
                  "done_prior": 0.3, "sub_init_gain": 0.5},
                 {"policy": "flat", "goal": "image", "done_prior": 0.2}):
        a = make_policy(spec, torch.Generator().manual_seed(3))
        full = policy_spec(a)
        assert full["done_prior"] == spec["done_prior"]
        assert "sub_init_gain" in full if spec["policy"] == "hierarchical" else "hidden" in full
        b = make_policy(json.loads(json.dumps(full)), torch.Generator().manual_seed(3))
        assert policy_spec(b) == full
        sa, sb = a.state_dict(), b.state_dict()
        assert sa.keys() == sb.keys() and all(torch.equal(sa[k], sb[k]) for k in sa)
    with pytest.raises(ValueError, match="unknown policy kind"):
        make_policy({"policy": "tabular"})
