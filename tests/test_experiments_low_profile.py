"""The ``low`` profile (ref2m's pre-training, 15 % of its meta-testing) and ``reproduce
--pretrained-from`` (``experiments.sharing``), the pipeline run at smoke size."""

import dataclasses
import json

import pytest

from ultra_lite.cli import main
from ultra_lite.experiments.methods import job_configs, pretrain_config
from ultra_lite.experiments.profiles import LOW_METHODS, LOW_SHARES_PRETRAINING_WITH, PROFILES, get_profile
from ultra_lite.experiments.registry import METHODS
from ultra_lite.experiments.runner import Job, load_results
from ultra_lite.experiments.sharing import share_pretraining
from ultra_lite.provenance import code_fingerprint


def test_low_is_ref2m_pretraining_and_a_sixth_to_a_tenth_of_its_meta_testing():
    low, ref2m = get_profile("low"), get_profile(LOW_SHARES_PRETRAINING_WITH)
    assert LOW_SHARES_PRETRAINING_WITH == "ref2m" and set(LOW_METHODS) == {"random", "a3c", "ultra", "handwritten", "handwritten_blind"} <= set(METHODS)
    assert 0.10 <= low.transfer_frames / ref2m.transfer_frames <= 0.20
    assert low.transfer_updates // low.val_every >= 8  # enough validations for the frames-to-reach verdicts
    assert (low.default_seeds, low.test_episodes, low.val_episodes) == (5, 0, ref2m.val_episodes)
    for key, spec in METHODS.items():  # every row's pre-training is ref2m's, config for config: shareable
        assert pretrain_config(spec, low, 3) == pretrain_config(spec, ref2m, 3), key
    assert job_configs("ultra", "low").transfer.updates == low.transfer_updates


@pytest.fixture
def smoke_low(monkeypatch):
    """smoke's pre-training with three times its meta-testing, validated every update."""
    smoke = PROFILES["smoke"]
    prof = dataclasses.replace(smoke, name="smoke_low", transfer_updates=3 * smoke.transfer_updates, val_every=1)
    monkeypatch.setitem(PROFILES, "smoke_low", prof)
    return prof


def test_a_low_budget_sweep_meta_tests_the_theta_another_sweep_pretrained(tmp_path, capsys, smoke_low):
    src, dst = tmp_path / "src", tmp_path / "dst"
    assert main(["reproduce", "table1", "--methods", "ultra", "--profile", "smoke", "--seeds", "1", "--workers", "1",
                 "--out", str(src), "--no-progress"]) == 0
    assert (src / "runs" / "ultra__seed0" / "pretrain" / "checkpoints").is_dir()  # Algorithm 1 ran there
    capsys.readouterr()
    assert main(["reproduce", "table1", "--methods", "random,a3c,ultra", "--profile", "smoke_low", "--seeds", "1",
                 "--workers", "1", "--out", str(dst), "--no-progress", "--pretrained-from", str(src)]) == 0
    printed = capsys.readouterr().out
    assert f"pre-training shared from {src}: 1 job(s): ultra__seed0" in printed
    run = dst / "runs" / "ultra__seed0"
    assert not (run / "pretrain" / "checkpoints").exists()  # Algorithm 1 did not run again
    assert (run / "pretrain" / "meta_train.jsonl").read_text() == (
        src / "runs" / "ultra__seed0" / "pretrain" / "meta_train.jsonl").read_text()
    old, = load_results(src)
    new = {r["method_key"]: r for r in load_results(dst)}
    assert new["ultra"]["pretrain"].pop("shared_from") == str(src / "runs" / "ultra__seed0")
    assert new["ultra"]["pretrain"] == old["pretrain"]
    assert new["ultra"]["profile"] == "smoke_low" and len(new["ultra"]["transfer"]["validation"]) == 12
    assert len(new["a3c"]["transfer"]["validation"]) == 12
    assert "Sample efficiency (meta-testing frames" in printed
    assert "## Sample efficiency: meta-testing frames to reach A3C's final Success" in (dst / "summary.md").read_text()


def test_what_cannot_be_shared_is_refused_before_anything_is_copied(tmp_path):
    src, dst = tmp_path / "src", tmp_path / "dst"
    run = src / "runs" / "ultra__seed0" / "checkpoints"
    run.mkdir(parents=True)
    with pytest.raises(ValueError, match="pretrain_final.pt .and its sidecar. is not there"):
        share_pretraining(src, dst, [Job("ultra", 0, "smoke"), Job("a3c", 0, "smoke")], code_fingerprint())
    (run / "pretrain_final.pt").write_bytes(b"x")
    (run / "pretrain_final.json").write_text(json.dumps({"config_hash": "0"}))
    (run.parent / "fingerprint.txt").write_text("other\n")
    with pytest.raises(ValueError, match="made by other code .fingerprint 'other'"):
        share_pretraining(src, dst, [Job("ultra", 0, "smoke")], code_fingerprint())
    (run.parent / "fingerprint.txt").write_text(code_fingerprint() + "\n")
    with pytest.raises(ValueError, match="config_hash '0'"):
        share_pretraining(src, dst, [Job("ultra", 0, "smoke")], code_fingerprint())
    assert not dst.exists()
    assert share_pretraining(src, dst, [Job("a3c", 0, "smoke"), Job("random", 1, "smoke")], code_fingerprint()) == []
    with pytest.raises(ValueError, match="no runs/"):
        share_pretraining(tmp_path / "nothing", dst, [], code_fingerprint())
