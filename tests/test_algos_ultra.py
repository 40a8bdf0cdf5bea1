"""Algorithm 1 end to end: φ fresh per task, θ carried over, warm-up leaves θ alone, logs,
checkpoints and resume; then transfer and evaluation."""

import copy
import json
import math

import numpy as np
import pytest
import torch

from ultra_lite.algos import ultra
from ultra_lite.algos.a2c import A2CConfig
from ultra_lite.algos.reptile import relative_change, subpolicy_diagnostics
from ultra_lite.algos.transfer import TransferConfig, evaluate, load_policy, train_master
from ultra_lite.algos.ultra import TIMING_KEYS, MetaTrainConfig, init_meta_learner, meta_train, run_task
from ultra_lite.provenance import setup_torch
from ultra_lite.runs import CheckpointError, RunDir

setup_torch()

SCENES = ["kitchen_00", "bedroom_00", "bathroom_00"]


def tiny_meta(seed=3):
    """Algorithm 1 in seconds (B = 4, T = 8, W = J = 1): every code path, not a result. One task per
    Reptile step at β = 0.5, so that each task's outer step can be checked (meta-batches:
    ``test_algos_ultra_skills.py``)."""
    return MetaTrainConfig(seed=seed, num_tasks=3, num_envs=4, warmup_updates=1, joint_updates=1,
                           generator_max_steps=8, checkpoint_every_tasks=2, a2c=A2CConfig(rollout_steps=8),
                           meta_batch=1, reptile_beta=0.5)


def tiny_transfer(seed=0):
    return TransferConfig(seed=seed, num_envs=4, updates=4, eval_every=2, val_episodes=8, eval_envs=8,
                          a2c=A2CConfig(rollout_steps=8))


def smoke(num_tasks=3, **kw):
    cfg = tiny_meta()
    cfg.scenes, cfg.num_tasks = list(SCENES), num_tasks
    for k, v in kw.items():
        setattr(cfg, k, v)
    return cfg


def equal_states(a, b):
    return all(torch.equal(a[k], b[k]) for k in a) and a.keys() == b.keys()


def test_phi_fresh_per_task_theta_carried_over(monkeypatch):
    ms = init_meta_learner(smoke())
    fresh, trained = [], []
    original = ms.policy.reset_master

    def spy(gen, *a, **k):
        trained.append(copy.deepcopy(ms.policy.phi.state_dict()))
        original(gen, *a, **k)
        fresh.append(copy.deepcopy(ms.policy.phi.state_dict()))
        theta_at_start.append(copy.deepcopy(ms.meta_theta.state_dict()))

    theta_at_start = []
    monkeypatch.setattr(ms.policy, "reset_master", spy)
    thetas = []
    for i in range(2):
        run_task(ms, i)
        thetas.append(copy.deepcopy(ms.meta_theta.state_dict()))
    # φ at the start of task 1 is a fresh draw, not the φ task 0 trained
    assert not equal_states(fresh[1], trained[1])
    assert not equal_states(fresh[0], fresh[1])
    # θ carries over: task 1 starts from θ after task 0's Reptile step, which moved it
    assert equal_states(theta_at_start[1], thetas[0])
    assert not equal_states(theta_at_start[0], thetas[0])
    assert equal_states(ms.policy.theta.state_dict(), ms.meta_theta.state_dict())


def test_warmup_leaves_theta_unchanged():
    ms = init_meta_learner(smoke(joint_updates=0, warmup_updates=2))
    theta0 = copy.deepcopy(ms.meta_theta.state_dict())
    phi_before = copy.deepcopy(ms.policy.phi.state_dict())
    rec = run_task(ms, 0)
    assert equal_states(theta0, ms.meta_theta.state_dict())
    assert equal_states(theta0, ms.policy.theta.state_dict())
    assert rec["reptile/step_norm"] == 0.0
    assert not equal_states(phi_before, ms.policy.phi.state_dict())


def test_theta_moves_and_the_inner_optimizer_persists_across_tasks():
    """θ̃'s Adam is created once per run (Nichol et al. 2018): its state carries over from task to
    task, and the joint period moves θ̃ by more than a threshold even in a tiny run."""
    ms = init_meta_learner(smoke(joint_updates=3))
    opt = ms.theta_optimizer
    theta0 = copy.deepcopy(ms.meta_theta)
    recs = [run_task(ms, 0)]
    theta1 = copy.deepcopy(ms.meta_theta)
    recs.append(run_task(ms, 1))
    steps = {float(st["step"]) for st in opt.state.values()}
    assert steps == {6.0}  # 2 tasks x J = 3 steps, on one optimizer
    assert all(float(st["exp_avg_sq"].abs().sum()) > 0 for st in opt.state.values())
    assert opt.param_groups[0]["betas"][0] == 0.0
    for r in recs:
        assert r["reptile/relative_change"] > 0.002, r["reptile/relative_change"]
    assert relative_change(theta0.parameters(), ms.meta_theta.parameters()) > 0.001  # β = 0.5 of each
    # line 19 kept β of θ̃ − θ: ‖θ_new − θ‖ = β ‖θ̃ − θ‖
    moved = sum(float((a - b).detach().pow(2).sum()) for a, b in zip(theta1.parameters(), ms.meta_theta.parameters())) ** 0.5
    assert moved == pytest.approx(ms.config.reptile_beta * recs[1]["reptile/step_norm"], rel=1e-4)


def test_theta_diagnostics_are_logged_per_task():
    ms = init_meta_learner(smoke())
    rec = run_task(ms, 0)
    K = ms.config.num_options
    assert len(rec["theta/entropy"]) == K and all(0.0 <= e <= math.log(5) + 1e-6 for e in rec["theta/entropy"])
    assert rec["theta/mean_entropy"] == pytest.approx(sum(rec["theta/entropy"]) / K)
    assert 0.0 <= rec["theta/pairwise_jsd"] <= 1.0
    share = rec["master/option_share"]
    assert len(share) == K and sum(share) == pytest.approx(1.0) and min(share) >= 0.0
    # the probe frames are fixed by the seed: the same in a second learner, other with another seed
    again = init_meta_learner(smoke())
    assert all(np.array_equal(ms.probe[k], again.probe[k]) for k in ms.probe)
    other = init_meta_learner(smoke(seed=5))
    assert not np.array_equal(ms.probe["features"], other.probe["features"])
    assert ms.probe["features"].shape == (ultra.PROBE_POSES, ms.env.table.feature_dim)
    # and they are what the diagnostics read: θ's sub-policies on those frames
    d = subpolicy_diagnostics(ms.meta_theta["subpolicies"], torch.from_numpy(ms.probe["features"]))
    assert d["entropy"] == pytest.approx(rec["theta/entropy"], abs=1e-6)


def test_history_holds_the_previous_policies_not_the_current_one():
    """Π (Algorithm 1, lines 21-24) holds the μ that walked each of the last tasks, snapshotted
    before its update: the μ that walks the next task is never in Π, so no KL term is 0."""
    ms = init_meta_learner(smoke(num_tasks=6))
    walked = []
    for i in range(6):
        walked.append(copy.deepcopy(ms.mu.state_dict()))
        rec = run_task(ms, i)
        assert len(ms.history) == min(i + 1, 4)
        for snap, want in zip(ms.history.policies, walked[-4:]):
            assert equal_states(snap.state_dict(), want)
        assert not any(equal_states(snap.state_dict(), ms.mu.state_dict()) for snap in ms.history.policies)
        if i >= 1:
            assert rec["generator/kl"] > 0.0


def test_smoke_run_logs_and_checkpoints(tmp_path):
    cfg = smoke()
    meta_train(cfg, tmp_path, progress=False)
    run = RunDir(tmp_path)
    log = run.read_log("meta_train")
    assert [r["task"] for r in log] == [0, 1, 2]
    for key in ("generator/steps", "generator/distance", "learner/success_rate", "reward/success_term",
                "reward/step_term", "reward/diversity_term", "reward/total", "losses/joint_value",
                "losses/generator_policy", "charts/fps", "reptile/relative_change", "theta/entropy",
                "theta/mean_entropy", "theta/pairwise_jsd", "master/option_share"):
        assert key in log[0], key
    assert json.loads((tmp_path / "config.json").read_text())["meta_train"]["num_tasks"] == 3
    assert json.loads((tmp_path / "config.json").read_text())["meta_train"]["perception"] == "features"
    side = json.loads(run.latest("meta_train").with_suffix(".json").read_text())
    assert side["perception"] == "features" and len(side["encoder_fingerprint"]) >= 16
    assert "git_commit" in json.loads((tmp_path / "provenance.json").read_text())
    assert run.latest("meta_train").name == "meta_train_000003.pt"


def strip(log):
    return [{k: v for k, v in r.items() if k not in TIMING_KEYS} for r in log]


def test_resume_equals_uninterrupted(tmp_path):
    cfg = smoke(num_tasks=4)
    a = meta_train(cfg, tmp_path / "a", progress=False)
    # b: stopped after 1 task, resumed; c: "crashed" after 3 tasks with the checkpoint at 2
    # surviving and a stray log line that the resume must drop.
    meta_train(cfg, tmp_path / "b", progress=False, stop_after=1)
    b = meta_train(cfg, tmp_path / "b", progress=False)
    meta_train(cfg, tmp_path / "c", progress=False, stop_after=3)
    (tmp_path / "c" / "checkpoints" / "meta_train_000003.pt").unlink()
    c = meta_train(cfg, tmp_path / "c", progress=False)
    ref = strip(RunDir(tmp_path / "a").read_log("meta_train"))
    for other, d in ((b, "b"), (c, "c")):
        assert strip(RunDir(tmp_path / d).read_log("meta_train")) == ref
        assert equal_states(a.meta_theta.state_dict(), other.meta_theta.state_dict())
        assert equal_states(a.mu.state_dict(), other.mu.state_dict())


def test_same_seed_same_numbers_other_seed_differs():
    r1 = run_task(init_meta_learner(smoke()), 0)
    r2 = run_task(init_meta_learner(smoke()), 0)
    assert strip([r1]) == strip([r2])
    cfg = smoke()
    cfg.seed = 4
    r3 = run_task(init_meta_learner(cfg), 0)
    assert strip([r3]) != strip([r1])


def test_bad_checkpoints_are_clear_errors(tmp_path):
    cfg = smoke(num_tasks=2)
    meta_train(cfg, tmp_path, progress=False)
    ckpt = RunDir(tmp_path).latest("meta_train")
    ms = init_meta_learner(cfg)
    with open(ckpt, "r+b") as f:  # flip a byte: corrupt
        f.seek(100)
        b = f.read(1)
        f.seek(100)
        f.write(bytes([b[0] ^ 0xFF]))
    with pytest.raises(CheckpointError, match="sha256"):
        ultra.restore_meta_learner(ms, ckpt)
    other = smoke(num_tasks=2, num_options=4)
    meta_train(other, tmp_path / "k4", progress=False)
    with pytest.raises(CheckpointError, match="config_hash"):
        ultra.restore_meta_learner(ms, RunDir(tmp_path / "k4").latest("meta_train"))
    from ultra_lite.agents import HierarchicalPolicy

    with pytest.raises(CheckpointError, match="does not fit"):
        ultra.load_meta_theta(RunDir(tmp_path / "k4").latest("meta_train"), HierarchicalPolicy(num_options=7))
    with pytest.raises(ValueError, match="another meta_train config"):
        meta_train(other, tmp_path, progress=False)
    # made on frozen features: a pixels learner refuses it, naming both perceptions
    ok = RunDir(tmp_path / "k4").latest("meta_train")
    with pytest.raises(CheckpointError, match="perception='features', this run uses perception='pixels'"):
        ultra.load_meta_theta(ok, HierarchicalPolicy(num_options=4, perception="pixels"))


def test_checkpoint_made_on_another_encoders_features_is_refused(tmp_path, monkeypatch):
    import torch

    from ultra_lite.agents import HierarchicalPolicy
    from ultra_lite.perception.encoder import PerceptionNet, save_encoder
    from ultra_lite.perception.features import ENCODER_ENV

    cfg = smoke(num_tasks=1)
    meta_train(cfg, tmp_path / "run", progress=False)
    ckpt = RunDir(tmp_path / "run").latest("meta_train")
    ultra.load_meta_theta(ckpt, HierarchicalPolicy())  # the same encoder: fine
    from ultra_lite.algos.transfer import save_policy

    pol_ckpt = save_policy(tmp_path / "policy.pt", HierarchicalPolicy(goal="vector", goal_dim=8))
    assert load_policy(pol_ckpt)[0].perception == "features"
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(1)
        other = save_encoder(PerceptionNet(), tmp_path / "other_encoder.pt", {"note": "another encoder"})
    monkeypatch.setenv(ENCODER_ENV, str(other))
    with pytest.raises(CheckpointError, match="features of another frozen encoder"):
        ultra.load_meta_theta(ckpt, HierarchicalPolicy())
    with pytest.raises(CheckpointError, match="features of another frozen encoder"):
        ultra.restore_meta_learner(init_meta_learner(cfg), ckpt)
    with pytest.raises(CheckpointError, match="features of another frozen encoder"):
        load_policy(pol_ckpt)


def test_pixels_run_learns_its_conv_encoder():
    """``perception="pixels"`` (the "learned from pixels" ablation): the envs give RGB, θ holds
    the conv encoder and Reptile moves it."""
    ms = init_meta_learner(smoke(num_tasks=1, perception="pixels"))
    assert ms.env.observation == "rgb" and ms.mu.perception == "pixels"
    enc0 = copy.deepcopy(ms.meta_theta["encoder"].state_dict())
    assert enc0
    run_task(ms, 0)
    assert not equal_states(enc0, ms.meta_theta["encoder"].state_dict())


def test_unknown_perception_is_refused():
    with pytest.raises(ValueError, match="perception='rgb'"):
        init_meta_learner(smoke(perception="rgb"))


def test_transfer_and_evaluate_end_to_end(tmp_path):
    meta_cfg, transfer_cfg = tiny_meta(seed=0), tiny_transfer(seed=0)
    meta_cfg.scenes = list(SCENES)
    ms = meta_train(meta_cfg, tmp_path, progress=False)
    theta = copy.deepcopy(ms.meta_theta.state_dict())
    transfer_cfg.scenes = ["kitchen_01", "bedroom_01"]
    res = train_master(ms.policy, transfer_cfg, tmp_path, progress=False)
    assert len(res["history"]) == 2 and "val/spl_all" in res["best"]
    assert equal_states(theta, res["policy"].theta.state_dict())  # θ frozen in meta-testing
    policy, meta = load_policy(tmp_path / "checkpoints" / "transfer_best.pt")
    assert meta["policy_spec"]["goal"] == "vector"
    ev = evaluate(policy, "val", num_envs=8, limit=10)
    assert ev["summary"]["n_all"] == 10
    rec = ev["records"][0]
    assert {"scene", "target", "L", "steps", "success", "spl", "poses", "actions", "options"} <= set(rec)
    assert len(rec["poses"]) == rec["steps"] + 1 == len(rec["actions"]) + 1 == len(rec["options"]) + 1
    assert set(ev["by_category"]) <= {"kitchen", "living_room", "bedroom", "bathroom"}


def test_transfer_resume_equals_uninterrupted(tmp_path):
    from ultra_lite.agents import HierarchicalPolicy

    cfg = tiny_transfer(seed=1)
    cfg.scenes = ["kitchen_01", "bedroom_01"]
    cfg.val_episodes = 4
    base = HierarchicalPolicy(generator=torch.Generator().manual_seed(5))
    a = train_master(copy.deepcopy(base), cfg, tmp_path / "a", progress=False)
    train_master(copy.deepcopy(base), cfg, tmp_path / "b", progress=False, stop_after=1)
    b = train_master(copy.deepcopy(base), cfg, tmp_path / "b", progress=False)
    drop = {"charts/fps"}
    assert [{k: v for k, v in h.items() if k not in drop} for h in a["history"]] == \
        [{k: v for k, v in h.items() if k not in drop} for h in b["history"]]
    assert equal_states(a["policy"].state_dict(), b["policy"].state_dict())
