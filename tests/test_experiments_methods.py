"""The registry, the profiles, the baselines' pieces, and every method end to end under smoke."""

import json

import numpy as np
import pytest
import torch

from ultra_lite.algos.baselines import (
    CurriculumConfig,
    CurriculumImageGoalEnv,
    RandomPolicy,
    curriculum_distance,
)
from ultra_lite.experiments.methods import fixed_subset, job_config, run_method
from ultra_lite.experiments.profiles import LONG_METHODS, PROFILES, get_profile
from ultra_lite.experiments.registry import (
    BEYOND_PAPER,
    FIRST_WRITTEN,
    METHODS,
    PIXEL_ROWS,
    TABLES,
    get_method,
    meta_test_trains,
    method_by_name,
    methods_for,
)
from ultra_lite.experiments.tables import paper_rows
from ultra_lite.world.splits import split_scenes

METRIC_KEYS = ("success_all", "spl_all", "success_l5", "spl_l5")


# --------------------------------------------------------------------------- registry


@pytest.mark.parametrize("table", ["table1", "table2"])
def test_registry_has_every_paper_row_by_its_exact_name(table):
    names = {METHODS[k].name for k in TABLES[table]}
    assert names == set(paper_rows(table))


def test_registry_keys_and_figures():
    assert [METHODS[k].K for k in TABLES["fig5"]] == [4, 5, 6, 7, 8, 9, 10]
    assert TABLES["fig3"] == TABLES["table1"]
    assert set(TABLES["all"]) == (set(TABLES["table1"]) | set(TABLES["table2"]) | set(TABLES["fig5"])
                                  | set(TABLES["beyond"]))
    # the rows beyond the paper: in the registry and the full sweep, in no paper table
    assert set(BEYOND_PAPER) <= set(TABLES["beyond"]) & set(TABLES["all"])
    assert set(TABLES["ceiling"]) <= set(TABLES["beyond"])
    assert not {METHODS[k].name for k in BEYOND_PAPER} & (set(paper_rows("table1")) | set(paper_rows("table2")))
    hw = get_method("handwritten")
    assert (hw.name, hw.pretrain, hw.transfer, hw.policy, hw.K) == ("Hand-written skills (frozen)", "none", "frozen",
                                                                   "handwritten", 7)
    assert all(k.replace("_", "").isalnum() and k.islower() for k in METHODS)
    assert method_by_name("ULTRA - meta-RL update").key == "ultra_no_meta"


def test_registry_methods_differ_only_where_the_paper_says():
    assert get_method("a3c").pretrain == "none" and get_method("a3c").transfer == "scratch"
    assert get_method("ultra_no_hier").policy == "flat" and get_method("ultra_no_hier").ultra_policy == "flat"
    assert get_method("ultra_no_adv").ultra_generator == "random"
    assert get_method("ultra_no_meta").pretrain == "no_meta"
    for k in ("ultra", "ultra_no_meta", "ultra_no_adv"):
        assert get_method(k).transfer == "frozen"
    # Section 4.1: DIAYN and Curiosity "are fine-tuned on training scenes for meta-testing"
    for k in ("diayn", "curiosity", "a3c_random_gen", "a3c_handcrafted_gen"):
        assert get_method(k).transfer == "finetune"


@pytest.mark.parametrize("profile", ["smoke", "ref2m"])
def test_only_the_generator_rows_pretrain_with_the_done_prior(profile):
    """The Done prior (``A2CConfig.done_kl_coef``) is in the two generator rows' image-goal
    pre-training and nowhere else: not in meta-testing, which every method shares, nor in
    Algorithm 1's loops or the skill-discovery baselines; the profile's rollout length is kept."""
    from ultra_lite.algos.baselines import IMAGE_GOAL_DONE_KL
    from ultra_lite.experiments.methods import job_configs

    prof = get_profile(profile)
    assert IMAGE_GOAL_DONE_KL > 0
    for key in METHODS:
        pre, tr = job_configs(key, profile, 0)
        assert tr.a2c.done_kl_coef == 0.0, key
        if pre is None or not hasattr(pre, "a2c"):
            continue
        want = IMAGE_GOAL_DONE_KL if get_method(key).pretrain in ("random_gen", "handcrafted") else 0.0
        assert pre.a2c.done_kl_coef == want, key
        assert pre.a2c.rollout_steps == prof.rollout_steps, key
    # an override still reaches the pre-training alone
    pre, tr = job_configs("a3c_random_gen", profile, 0, {"random_gen.a2c.done_kl_coef": "0"})
    assert pre.a2c.done_kl_coef == 0.0 and tr.a2c.done_kl_coef == 0.0


def test_the_rows_beyond_the_paper_differ_from_ultra_where_they_say():
    prof = get_profile("ref2m")
    ultra, first = job_config(get_method("ultra"), prof, 0), job_config(get_method("ultra_first"), prof, 0)
    a, b = ultra["pretrain"]["settings"], first["pretrain"]["settings"]
    assert {k for k in a if a[k] != b[k]} == {k for k, v in FIRST_WRITTEN if v != a[k]}
    assert dict(FIRST_WRITTEN) == {k: b[k] for k, _ in FIRST_WRITTEN}
    assert b["done_init"] == "prior" and b["generator_looks"] and b["generator_stop_at_start"]
    assert a["done_init"] == "goal_match" and not a["generator_looks"] and not a["generator_stop_at_start"]
    # W = 4, J = 12 as first written, the same 400 tasks of 16 updates as today's W = 12, J = 4
    assert (b["warmup_updates"], b["joint_updates"], b["num_tasks"]) == (4, 12, 400)
    assert (a["warmup_updates"], a["joint_updates"], a["num_tasks"]) == (12, 4, 400)
    # a profile's own W and J (smoke: 1 and 1) are the budget per task: the row keeps them
    smoke = job_config(get_method("ultra_first"), get_profile("smoke"), 0)["pretrain"]["settings"]
    assert (smoke["warmup_updates"], smoke["joint_updates"]) == (1, 1) and smoke["meta_batch"] == 1
    fine = get_method("ultra_finetune")
    assert fine.transfer == "finetune" and fine.pretrain == "ultra" and not fine.settings
    assert job_config(fine, prof, 0)["pretrain"] == ultra["pretrain"]  # the same θ's pre-training
    assert job_config(fine, prof, 0)["fairness"]["meta_test_trains"] == ["master", "theta"]


def test_the_pixel_rows_are_their_feature_rows_learning_from_rgb():
    assert [METHODS[k].name for k in TABLES["pixels"]] == list(PIXEL_ROWS)
    for key in TABLES["pixels"]:
        spec = METHODS[key]
        twin = method_by_name(PIXEL_ROWS[spec.name])
        assert spec.perception == "pixels" and twin.perception is None
        assert (spec.pretrain, spec.transfer, spec.policy, spec.K) == (twin.pretrain, twin.transfer, twin.policy,
                                                                      twin.K)
        assert key not in TABLES["all"]  # a sweep of its own
    prof = get_profile("full")
    for key in TABLES["pixels"]:
        spec = METHODS[key]
        twin = method_by_name(PIXEL_ROWS[spec.name])
        c, t = job_config(spec, prof, 0), job_config(twin, prof, 0)
        assert c["perception"]["perception"] == "pixels" and t["perception"]["perception"] == "features"
        assert c["transfer"]["perception"] == "pixels" and c["architecture"]["encoder_parameters"] > 0
        # the same frame budgets as the feature row
        for k in ("pretrain_frames", "meta_test_frames", "meta_test_trains", "meta_test_lr"):
            assert c["fairness"][k] == t["fairness"][k]


@pytest.mark.parametrize("key", list(METHODS))
def test_every_job_records_what_meta_testing_trains(key):
    """The fairness entry of every registered method's config says what meta-testing trains, at
    the learning rates every method shares, and matches what ``train_master`` is told to do."""
    spec = get_method(key)
    c = job_config(spec, get_profile("smoke"), 0)
    f = c["fairness"]
    trains = f["meta_test_trains"]
    assert trains == meta_test_trains(spec)
    expected = {"none": [], "frozen": ["master"], "finetune": ["master", "theta"], "scratch": ["master", "theta"]}
    assert trains == expected[spec.transfer]
    assert ("theta" in trains) == (not c["transfer"]["freeze_shared"]) or spec.transfer == "none"
    lr = {"master": c["transfer"]["master_lr"], "theta": c["transfer"]["shared_lr"]}
    assert f["meta_test_lr"] == {k: lr[k] for k in trains}
    assert isinstance(f["statement"], str) and f["statement"]


@pytest.mark.parametrize("call, value", [(get_method, "ultra2"), (methods_for, "table3"), (get_profile, "huge")])
def test_unknown_names_are_clear_errors(call, value):
    with pytest.raises(ValueError) as e:
        call(value)
    msg = str(e.value)
    assert repr(value) in msg and "valid" in msg


# --------------------------------------------------------------------------- profiles and fairness


def test_profiles_budgets_are_consistent():
    for p in PROFILES.values():
        assert p.ultra_tasks * (p.warmup_updates + p.joint_updates) * p.frames_per_update <= p.pretrain_frames
        assert p.val_every <= p.transfer_updates
    assert set(PROFILES) == {"smoke", "quick", "ref", "ref2m", "full", "long", "low"}
    for name in ("ref", "ref2m", "full", "long", "low"):
        p = PROFILES[name]
        assert p.default_seeds >= 5 and p.test_episodes == 0  # all 1000 fixed test episodes
    quick = PROFILES["quick"]
    assert quick.default_seeds == 1 and quick.test_episodes > 0
    # every profile but smoke and low (ref2m's pre-training, less meta-testing: test_experiments_low_profile.py):
    # both phases of the same size, in whole Algorithm-1 tasks
    for name in ("quick", "ref", "ref2m", "full", "long"):
        p = PROFILES[name]
        assert p.transfer_frames == p.pretrain_frames
        assert p.ultra_tasks * (p.warmup_updates + p.joint_updates) * p.frames_per_update == p.pretrain_frames
    # "ref2m" is ref at the target "at least 2 M + 2 M frames a job", everything else equal
    ref, ref2m = PROFILES["ref"], PROFILES["ref2m"]
    assert ref2m.pretrain_frames >= 2_000_000 and ref2m.transfer_frames >= 2_000_000
    assert (ref2m.num_envs, ref2m.rollout_steps, ref2m.val_episodes, ref2m.curve_points, ref2m.default_seeds) == (
        ref.num_envs, ref.rollout_steps, ref.val_episodes, ref.curve_points, ref.default_seeds)
    # "long" is the full profile at ten times the per-job budgets, everything else equal
    full, long = PROFILES["full"], PROFILES["long"]
    assert long.pretrain_frames == 10 * full.pretrain_frames and long.ultra_tasks == 10 * full.ultra_tasks
    assert long.transfer_updates == 10 * full.transfer_updates and long.val_every == 10 * full.val_every
    assert (long.num_envs, long.rollout_steps, long.val_episodes, long.test_episodes, long.curve_points) == (
        full.num_envs, full.rollout_steps, full.val_episodes, full.test_episodes, full.curve_points)
    assert set(LONG_METHODS) == {"random", "a3c", "ultra"} <= set(METHODS)


def _hyperparameters(c: dict) -> dict:
    """The settings of a job's config that must not depend on the method: A2C's, the learning
    rates, B, T, the image size and the episode caps."""
    out = {"transfer": {k: c["transfer"][k] for k in ("a2c", "master_lr", "shared_lr", "num_envs", "image_size",
                                                      "max_episode_steps", "eval_max_steps")}}
    if c["pretrain"] is not None:
        s = c["pretrain"]["settings"]
        out["pretrain"] = {k: s[k] for k in ("a2c", "master_lr", "shared_lr", "num_envs", "image_size") if k in s}
    return out


@pytest.mark.parametrize("profile", sorted(PROFILES))
def test_every_method_gets_the_same_budgets(profile):
    """Every registered method (the pixel rows included) gets the profile's frame budgets in both
    phases and the same hyperparameters; meta-testing's settings differ only in whether θ trains."""
    prof = get_profile(profile)
    configs = {k: job_config(get_method(k), prof, 0) for k in METHODS}
    transfers = {json.dumps({**c["transfer"], "mode": None, "freeze_shared": None, "perception": None},
                            sort_keys=True) for c in configs.values()}
    assert len(transfers) == 1
    for c in configs.values():  # the one difference: whether meta-testing trains θ
        assert c["transfer"]["freeze_shared"] == (c["transfer"]["mode"] == "frozen")
    frames = set()
    for key, c in configs.items():
        f = c["fairness"]
        assert f["meta_test_frames"] == (0 if METHODS[key].transfer == "none" else prof.transfer_frames)
        assert f["pretrain_frames"] == (0 if c["pretrain"] is None else prof.pretrain_frames)
        assert c["transfer"]["frames"] == prof.transfer_frames
        pre = c["pretrain"]
        if pre is None:
            continue
        s = pre["settings"]
        if pre["kind"] == "ultra":
            frames.add(s["num_tasks"] * (s["warmup_updates"] + s["joint_updates"]) * s["num_envs"]
                       * s["a2c"]["rollout_steps"])
        elif pre["kind"] == "no_meta":
            frames.add(s["updates"] // s["updates_per_task"] * s["updates_per_task"] * s["num_envs"]
                       * s["a2c"]["rollout_steps"])
        else:  # DIAYN's skills + FOMAML tasks, Curiosity, the image-goal baselines: `updates` in all
            frames.add(s["updates"] * s["num_envs"] * s["a2c"]["rollout_steps"])
    assert frames == {prof.pretrain_frames}
    hyper = {json.dumps(_hyperparameters(c)["transfer"], sort_keys=True) for c in configs.values()}
    assert len(hyper) == 1
    # the same pre-training hyperparameters but one: the generator rows' Done prior (the test
    # test_only_the_generator_rows_pretrain_with_the_done_prior pins where it is)
    pre = set()
    for c in configs.values():
        if c["pretrain"]:
            h = _hyperparameters(c)["pretrain"]
            pre.add(json.dumps({**h, "a2c": {**h["a2c"], "done_kl_coef": None}}, sort_keys=True))
    assert len(pre) == 1


@pytest.mark.parametrize("perception", ["features", "pixels"])
def test_every_method_gets_the_profiles_perception(perception):
    """Every stage of every job reads what the profile's ``perception`` says, and the job's config
    records it (with the frozen encoder's fingerprint for features)."""
    import dataclasses

    prof = dataclasses.replace(get_profile("smoke"), perception=perception)
    for key in TABLES["all"]:
        c = job_config(get_method(key), prof, 0)
        assert c["perception"]["perception"] == perception
        assert (c["perception"]["encoder_fingerprint"] is None) == (perception == "pixels")
        assert c["transfer"]["perception"] == perception
        if c["pretrain"] is not None:
            assert c["pretrain"]["settings"]["perception"] == perception
        if c["architecture"]["policy"] != "random":
            assert c["architecture"]["perception"] == perception
            assert (c["architecture"]["encoder_parameters"] > 0) == (perception == "pixels")


def test_fixed_subset_is_evenly_spaced_and_stable():
    xs = list(range(100))
    assert fixed_subset(xs, 5) == [0, 25, 50, 74, 99]
    assert fixed_subset(xs, 0) == xs and fixed_subset(xs, 500) == xs


# --------------------------------------------------------------------------- baselines' pieces


def test_curriculum_schedule_and_env_starts_near_the_target():
    cfg = CurriculumConfig(updates=11, start_distance=1, final_distance=21)
    assert [curriculum_distance(u, cfg) for u in (0, 5, 10)] == [1, 11, 21]
    env = CurriculumImageGoalEnv(split_scenes("meta_train")[:2], num_envs=8, seed=0, max_distance=2)
    env.reset()

    def true_L(start):  # the full search's L, against the env's search stopped at max_distance
        graph = env.table.runtimes[start.scene_idx].graph
        d = graph.distance_to(env.goals.goal_mask(start.target_pose))
        return int(d[env.table.local_of[start.start]]) + 1

    for _ in range(3):
        assert all(1 <= s.L - 1 <= 2 for s in env.core.starts)  # L counts poses: actions + 1
        assert all(s.L == true_L(s) for s in env.core.starts)
        env.step(np.full(8, 5))  # Done: every env starts a new episode
    env.max_distance = 0  # no start that close: any start that reaches the target, with its L
    env.step(np.full(8, 5))
    assert all(s.L >= 2 and s.L == true_L(s) for s in env.core.starts)


def test_random_policy_draws_all_six_actions():
    pol = RandomPolicy()
    out, _ = pol.act({}, pol.initial_state(600), torch.ones(600, dtype=torch.bool), torch.Generator().manual_seed(0))
    assert set(out.action.tolist()) == set(range(6))


# --------------------------------------------------------------------------- every method under smoke


@pytest.mark.parametrize("key", TABLES["all"])
def test_every_method_trains_and_evaluates_under_smoke(key, tmp_path):
    res = run_method(key, 0, "smoke", tmp_path / key)
    spec = get_method(key)
    assert res["method"] == spec.name and res["K"] == spec.K
    prof = get_profile("smoke")
    assert res["metrics"]["n_all"] == prof.test_episodes
    for k in METRIC_KEYS:
        v = res["metrics"][k]
        assert v != v or 0.0 <= v <= 100.0  # NaN only for an empty L>=5 bucket
    c = res["curve"]
    assert len(c["iterations"]) == len(c["reward"]) >= 2 and c["iterations"][0] == 0
    assert c["iterations"][-1] == prof.transfer_updates
    assert res["config"]["method"]["key"] == key and "fairness" in res["config"]
    assert set(res["per_category"]) <= {"kitchen", "living_room", "bedroom", "bathroom"}
    if spec.pretrain != "none":
        assert res["pretrain"]["wall_s"] >= 0.0


def test_job_resumes_without_recomputing(tmp_path):
    run_dir = tmp_path / "ultra"
    first = run_method("ultra", 0, "smoke", run_dir)
    pre = run_dir / "checkpoints" / "pretrain_final.pt"
    assert pre.is_file() and (run_dir / "test.json").is_file()
    # A finished job returns its saved result.
    assert run_method("ultra", 0, "smoke", run_dir)["metrics"] == first["metrics"]
    # Lose the test phase: pre-training and meta-testing are reloaded from their checkpoints, not rerun.
    (run_dir / "test.json").unlink()
    mtime = pre.stat().st_mtime_ns
    log = (run_dir / "pretrain" / "meta_train.jsonl").read_text()
    again = run_method("ultra", 0, "smoke", run_dir)
    assert pre.stat().st_mtime_ns == mtime and (run_dir / "pretrain" / "meta_train.jsonl").read_text() == log
    assert again["metrics"] == first["metrics"] and again["curve"] == first["curve"]
