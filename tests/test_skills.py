"""The skill report: the classes of hand-built sub-policies whose behaviour is known, the
classifier's thresholds, θ_0 rebuilt as Algorithm 1 draws it, and ``ultra-lite skills`` on a real
smoke sweep (conftest.smoke_sweep), bad input included."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch

from ultra_lite.agents.hierarchical import SubPolicies
from ultra_lite.algos.skills import (
    LOOKER_OFF_LEVEL,
    MOVER_DISPLACEMENT_M,
    MOVER_P_MOVE,
    TURNER_DEG,
    SkillProbe,
    classify,
)
from ultra_lite.world.lattice import Action
from ultra_lite.world.splits import split_scenes

SCENE = split_scenes("train")[0]  # a bathroom of the meta-test scenes (its features are cached by the smoke sweep)


@pytest.fixture(scope="module")
def probe(perception_sandbox):
    return SkillProbe([SCENE], starts_per_scene=30, probes_per_scene=20)


def fixed_heads(actions, feature_dim: int) -> SubPolicies:
    """K sub-policies, head k choosing ``actions[k]`` with probability ~1 whatever it sees (None:
    uniform over the five moves)."""
    sp = SubPolicies(len(actions), feature_dim, hidden=4)
    with torch.no_grad():
        for p in sp.parameters():
            p.zero_()
        for k, a in enumerate(actions):
            if a is not None:
                sp.b2[k, int(a)] = 30.0
    return sp


def test_hand_built_heads_are_classified_as_what_they_do(probe):
    actions = [Action.MoveAhead, Action.RotateLeft, Action.RotateRight, Action.LookDown, Action.LookUp, None]
    m = probe.measure(fixed_heads(actions, probe.features().shape[1]), option_len=4)
    subs = m["subpolicies"]
    ahead, left, right, down, up, uniform = subs
    assert ahead["action_mix"]["MoveAhead"] > 0.99
    assert ahead["steps_40"]["displacement_m"] >= MOVER_DISPLACEMENT_M
    assert ahead["steps_40"]["never_left_share"] < 0.2
    assert ahead["classes"] == ["mover"]
    # four RotateLefts: +180 degrees on every start, never a step off the spot
    assert left["steps_4"]["net_rotation_deg"] == pytest.approx(180.0)
    assert left["steps_40"]["displacement_m"] == 0.0 and left["steps_40"]["never_left_share"] == 1.0
    assert left["classes"] == ["left_turner"]
    assert right["steps_4"]["net_rotation_deg"] == pytest.approx(-180.0)
    assert right["classes"] == ["right_turner"]
    assert right["steps_40"]["blocked_move_share"] is None  # it never tried MoveAhead
    for looker in (down, up):
        assert looker["steps_4"]["off_level_share"] == 1.0
        assert looker["classes"] == ["looker"]
    # a uniform policy over the five moves is none of them (P(MoveAhead) 0.2, no net turn, looks 0.4)
    assert uniform["action_mix"]["MoveAhead"] == pytest.approx(0.2)
    assert uniform["classes"] == []
    assert m["counts"] == {"mover": 1, "left_turner": 1, "right_turner": 1, "looker": 2, "none": 1}


def test_a_mover_must_also_get_somewhere():
    """P(MoveAhead) alone is not enough: a head that pushes against a wall is no mover."""
    short = {"net_rotation_deg": 0.0, "off_level_share": 0.0}
    mix = {"MoveAhead": 0.9, "RotateLeft": 0.1, "RotateRight": 0.0, "LookUp": 0.0, "LookDown": 0.0}
    assert classify(mix, short, {"displacement_m": MOVER_DISPLACEMENT_M}) == ["mover"]
    assert classify(mix, short, {"displacement_m": MOVER_DISPLACEMENT_M - 0.01}) == []
    walker = {**mix, "MoveAhead": MOVER_P_MOVE - 0.01, "RotateLeft": 1 - MOVER_P_MOVE + 0.01}
    assert classify(walker, short, {"displacement_m": 3.0}) == []
    arc = classify(mix, {"net_rotation_deg": TURNER_DEG, "off_level_share": 0.0}, {"displacement_m": 2.0})
    assert arc == ["left_turner", "mover"]
    assert classify(mix, {"net_rotation_deg": -TURNER_DEG + 1, "off_level_share": 0.0}, {"displacement_m": 0.0}) == []
    looks = {"MoveAhead": 0.0, "RotateLeft": 0.5, "RotateRight": 0.0, "LookUp": 0.25, "LookDown": 0.25}
    assert classify(looks, {"net_rotation_deg": 0.0, "off_level_share": LOOKER_OFF_LEVEL}, {"displacement_m": 0}) == ["looker"]
    assert classify(looks, {"net_rotation_deg": 0.0, "off_level_share": LOOKER_OFF_LEVEL - 0.01},
                    {"displacement_m": 0}) == []


def test_runs_alone_are_reproducible_and_match_the_heads(probe):
    """The same θ gives the same report; the batched heads give SubPolicies' own logits."""
    gen = torch.Generator().manual_seed(5)
    sp = SubPolicies(3, probe.features().shape[1], hidden=16)
    sp.reset_parameters(gen)
    a, b = probe.measure(sp, 4), probe.measure(sp, 4)
    assert a == b
    from ultra_lite.algos.skills import HeadCache

    cache = HeadCache(sp, probe.features())
    g = np.tile(probe.starts[:7], (3, 1))
    with torch.no_grad():
        want = torch.softmax(sp(torch.from_numpy(probe.features()[probe.starts[:7]])), -1).cumsum(-1)  # (7, K, 5)
    np.testing.assert_allclose(cache.cdf(g), want.transpose(0, 1).numpy(), atol=1e-5)


def test_theta_0_is_what_algorithm_1_starts_from(perception_sandbox):
    """experiments.skills rebuilds θ_0 as make_learner(cfg, seeded(seed, STREAM_INIT)); that must be
    the θ init_meta_learner meta-trains."""
    from ultra_lite.algos.ultra import MetaTrainConfig, init_meta_learner, make_learner
    from ultra_lite.runs import STREAM_INIT, seeded

    cfg = MetaTrainConfig(seed=3, scenes=[SCENE], num_envs=2, num_options=3)
    start = init_meta_learner(cfg).meta_theta.state_dict()
    rebuilt = make_learner(cfg, seeded(3, STREAM_INIT)[1]).theta.state_dict()
    assert start.keys() == rebuilt.keys()
    for k in start:
        assert torch.equal(start[k], rebuilt[k]), k


def test_theta_0_of_a_committed_job_is_drawn_at_its_recorded_gain():
    """A committed job of Algorithm 1 as first written recorded sub_init_gain = 1: the skill report draws
    its θ_0 at 1, not at today's default; a job of today's defaults keeps them."""
    from ultra_lite.algos.ultra import MetaTrainConfig
    from ultra_lite.configs import default_of
    from ultra_lite.experiments.methods import pretrain_config
    from ultra_lite.experiments.profiles import get_profile
    from ultra_lite.experiments.registry import get_method
    from ultra_lite.experiments.skills import as_recorded

    run = Path("data/results/ref2m/runs/ultra_first__seed0")  # Algorithm 1 as first written: gain 1
    today = pretrain_config(get_method("ultra"), get_profile("ref2m"), 0)
    assert today.sub_init_gain == default_of(MetaTrainConfig, "sub_init_gain") == 2.0
    assert as_recorded(today, run).sub_init_gain == 1.0
    assert as_recorded(today, run).seed == today.seed and as_recorded(today, run).num_options == today.num_options
    assert as_recorded(today, Path("data/results/ref2m/runs/ultra__seed0")).sub_init_gain == 2.0


# --------------------------------------------------------------------------- on a real smoke sweep


def test_the_sweep_writes_the_skill_report(smoke_sweep):
    from ultra_lite.experiments.skills import load_skill_report

    report = load_skill_report(smoke_sweep)
    (job,) = report["jobs"]
    assert job["job"] == "ultra__seed0" and job["theta_source"] == "checkpoints/pretrain_final.pt"
    assert (smoke_sweep / "runs" / "ultra__seed0" / "checkpoints" / "transfer_best.pt").is_file()
    assert job["theta_tested"] is None and job["theta_tested_source"] is None  # θ frozen: the same θ was tested
    for which in ("theta", "theta_0"):
        m = job[which]
        assert len(m["subpolicies"]) == job["K"] == 7 and m["option_len"] == 4
        for s in m["subpolicies"]:
            assert math.isclose(sum(s["action_mix"].values()), 1.0, rel_tol=1e-5)
            assert s["classes"] == classify(s["action_mix"], s["steps_4"], s["steps_40"])
    md = (smoke_sweep / "skills.md").read_text()
    assert "ultra__seed0 | θ_0 (untrained)" in md and "met by an untrained θ too" in md


def test_skills_cli_on_a_run_directory(smoke_sweep, tmp_path, capsys):
    from ultra_lite.cli import main

    run = tmp_path / "ultra__seed0"
    shutil.copytree(smoke_sweep / "runs" / "ultra__seed0", run)
    assert main(["skills", str(run), "--scenes", SCENE, "--starts-per-scene", "3", "--probes-per-scene", "3",
                 "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "ultra__seed0" in out and "θ_0" in out and f"wrote {run / 'skills.json'}" in out
    report = json.loads((run / "skills.json").read_text())
    assert report["probe"]["starts"] == 3 and report["probe"]["scenes"] == [SCENE]
    assert report["jobs"][0]["theta"]["counts"]["none"] <= 7


def test_skills_cli_writes_into_another_directory(smoke_sweep, tmp_path, capsys):
    """``--out``: the report of one directory written into another (a committed copy of a sweep
    whose checkpoints stay behind); the measured directory is left as it was."""
    from ultra_lite.cli import main

    run = tmp_path / "ultra__seed0"
    shutil.copytree(smoke_sweep / "runs" / "ultra__seed0", run)
    before = sorted(p.name for p in run.iterdir())
    into = tmp_path / "committed" / "copy"
    probe = ["--scenes", SCENE, "--starts-per-scene", "2", "--probes-per-scene", "2", "--no-progress"]
    assert main(["skills", str(run), *probe, "--out", str(into)]) == 0
    assert f"wrote {into / 'skills.json'}" in capsys.readouterr().out
    assert sorted(p.name for p in run.iterdir()) == before
    report = json.loads((into / "skills.json").read_text())
    assert report["jobs"][0]["job"] == "ultra__seed0" and report["jobs"][0]["theta"] is not None
    assert "ultra__seed0 | θ_0 (untrained)" in (into / "skills.md").read_text()
    # --out with --no-write is refused before anything is measured
    assert main(["skills", str(run), *probe, "--out", str(tmp_path / "x"), "--no-write"]) == 1
    assert "--no-write" in capsys.readouterr().err and not (tmp_path / "x").exists()


def test_skills_cli_bad_input_names_the_path(smoke_sweep, tmp_path, capsys):
    from ultra_lite.cli import main

    empty = tmp_path / "empty"
    (empty / "jobs").mkdir(parents=True)
    assert main(["skills", str(empty), "--no-progress"]) == 1
    assert f"{empty}: its jobs/ holds no job results" in capsys.readouterr().err
    assert main(["skills", str(tmp_path / "nowhere"), "--no-progress"]) == 1
    assert "nowhere: no such directory" in capsys.readouterr().err
    bad = tmp_path / "bad"
    shutil.copytree(smoke_sweep / "runs" / "ultra__seed0", bad)
    ckpt = bad / "checkpoints" / "pretrain_final.pt"
    ckpt.write_bytes(ckpt.read_bytes()[:100])
    assert main(["skills", str(bad), "--no-progress"]) == 1
    err = capsys.readouterr().err
    assert str(ckpt) in err and "corrupt or truncated" in err
    assert not (bad / "skills.json").exists()


def test_a3c_theta_is_its_meta_test_policy(perception_sandbox, tmp_path, capsys):
    """A3C trains the hierarchical policy from scratch at meta-test: its θ is the tested policy's
    sub-policies (transfer_best), its θ_0 that policy's initial heads."""
    from ultra_lite.cli import main
    from ultra_lite.experiments.skills import load_skill_report

    run = tmp_path / "a3c__seed0"
    assert main(["train", "a3c", "--profile", "smoke", "--seed", "0", "--out", str(run), "--quiet"]) == 0
    assert main(["skills", str(run), "--scenes", SCENE, "--starts-per-scene", "2", "--probes-per-scene", "2",
                 "--no-progress"]) == 0
    (job,) = load_skill_report(run)["jobs"]
    assert job["method"] == "a3c" and job["theta_source"] == "checkpoints/transfer_best.pt"
    assert job["theta"] is not None and job["theta_0"] is not None and job["skipped"] is None
    assert job["theta"] != job["theta_0"]  # four updates moved the heads


def test_a_fine_tuned_theta_is_measured_after_meta_test_too(perception_sandbox, tmp_path):
    """A row that fine-tunes its pre-trained θ at meta-test: θ is the pre-trained one, θ after
    meta-test the tested policy's (transfer_best); the frozen row has none (test above)."""
    from ultra_lite.cli import main
    from ultra_lite.experiments.skills import load_skill_report, skills_markdown, skills_sentences

    probe = ["--scenes", SCENE, "--starts-per-scene", "2", "--probes-per-scene", "2", "--no-progress"]
    run = tmp_path / "ultra_finetune__seed0"
    assert main(["train", "ultra_finetune", "--profile", "smoke", "--seed", "0", "--out", str(run), "--quiet"]) == 0
    assert main(["skills", str(run), *probe]) == 0
    (job,) = load_skill_report(run)["jobs"]
    assert job["theta_source"] == "checkpoints/pretrain_final.pt"
    assert job["theta_tested_source"] == "checkpoints/transfer_best.pt"
    assert job["theta"] is not None and job["theta_tested"] is not None
    assert job["theta_tested"]["subpolicies"] != job["theta"]["subpolicies"]  # meta-testing moved the heads
    assert "ultra_finetune__seed0 | θ after meta-test |" in skills_markdown(load_skill_report(run))
    assert "; after meta-testing fine-tuned it: movers " in skills_sentences(load_skill_report(run))

