"""The Gymnasium envs and the batched env: API, determinism, semantics, bad input."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import ultra_lite  # noqa: F401  (registers the envs)
from ultra_lite.envs import IMAGE_GOAL_ID, OBJECT_GOAL_ID, ImageGoalTask
from ultra_lite.envs.batched import BatchedImageGoalEnv, BatchedObjectGoalEnv
from ultra_lite.envs.demo import shortest_path_actions
from ultra_lite.perception.encoder import FEATURE_DIM
from ultra_lite.world.lattice import Action, PoseError

SCENES = ["kitchen_00", "bathroom_00"]


@pytest.fixture(scope="module")
def obj_env():
    return gym.make(OBJECT_GOAL_ID, scenes=SCENES, render_mode="rgb_array").unwrapped


@pytest.mark.parametrize("env_id", [IMAGE_GOAL_ID, OBJECT_GOAL_ID])
def test_check_env(env_id):
    env = gym.make(env_id, scenes=SCENES, render_mode="rgb_array")
    check_env(env.unwrapped, skip_render_check=False)


@pytest.mark.parametrize("env_id", [IMAGE_GOAL_ID, OBJECT_GOAL_ID])
def test_two_envs_with_one_seed_step_in_lockstep(env_id):
    a = gym.make(env_id, scenes=SCENES)
    b = gym.make(env_id, scenes=SCENES)
    oa, ia = a.reset(seed=123)
    ob, ib = b.reset(seed=123)
    assert ia == ib
    rng = np.random.default_rng(0)
    for _ in range(60):
        act = int(rng.integers(0, 6))
        sa, sb = a.step(act), b.step(act)
        for k in sa[0]:
            assert np.array_equal(sa[0][k], sb[0][k])
        assert sa[1:] == sb[1:]
        if sa[2] or sa[3]:
            break


def test_registered_cap_truncates():
    env = gym.make(OBJECT_GOAL_ID, scenes=SCENES)
    env.reset(seed=0)
    for t in range(50):  # noqa: B007 (t is checked after the loop)
        _, r, term, trunc, _ = env.step(int(Action.RotateLeft))
        assert not term
    assert trunc and t == 49
    assert r == pytest.approx(-0.01)


def test_info_keys_and_pinned_reset(obj_env):
    obs, info = obj_env.reset(seed=1, options={"scene": "kitchen_00", "target": "Fridge" if "Fridge" in obj_env.goals.success[0] else sorted(obj_env.goals.success[0])[0]})
    for key in ("scene", "pose", "target", "shortest_path_length", "collided"):
        assert key in info
    assert info["scene"] == "kitchen_00"
    start = info["pose"]
    obs2, info2 = obj_env.reset(seed=99, options={"scene": "kitchen_00", "pose": start, "target": info["target"]})
    assert info2["pose"] == start and info2["shortest_path_length"] == info["shortest_path_length"]
    assert np.array_equal(obs["features"], obs2["features"])


def test_shortest_path_succeeds_with_reward_and_L(obj_env):
    obs, info = obj_env.reset(seed=3)
    actions = shortest_path_actions(obj_env)
    assert len(actions) == info["shortest_path_length"]  # L - 1 moves, then Done
    total = 0.0
    for a in actions:
        obs, r, term, trunc, info = obj_env.step(a)
        total += r
    assert term and info["success"] is True
    assert r == 5.0 and total == pytest.approx(5.0 - 0.01 * (len(actions) - 1))


def test_done_elsewhere_fails_and_terminates(obj_env):
    for seed in range(4, 40):  # a start may already see its target (L = 1): find one that does not
        _, info = obj_env.reset(seed=seed)
        if info["shortest_path_length"] > 1:
            break
    _, r, term, _, info = obj_env.step(int(Action.Done))
    assert term and info["success"] is False and r == pytest.approx(-0.01)


def test_starts_are_uniform_over_horizon_0_poses_and_may_already_succeed(obj_env):
    """SAVN's randomize_state: any reachable (position, heading) at horizon 0, seen target or not."""
    goals = obj_env.goals
    for s, sid in enumerate(obj_env.table.scene_ids):
        graph = obj_env.table.runtimes[s].graph
        for cls, mask in goals.success[s].items():
            starts = goals.start_poses(s, cls)
            level = graph.poses[:, 3] == 1
            assert np.array_equal(starts, np.flatnonzero(level & (goals.dist[s][cls] >= 0)))
            assert mask[starts].any() and not mask[starts].all(), (sid, cls)
    L = [obj_env.reset(seed=k)[1]["shortest_path_length"] for k in range(300)]
    assert min(L) == 1 and max(L) >= 5


def test_image_goal_success_is_target_position_and_heading():
    env = gym.make(IMAGE_GOAL_ID, scenes=SCENES).unwrapped
    obs, info = env.reset(seed=0, options={"scene": "kitchen_00"})
    target = info["target"]
    # Pin the start at the target with another horizon: Done succeeds at once (horizon is ignored).
    start = (target[0], target[1], target[2], 30 if target[3] != 30 else 0)
    obs, info = env.set_task(ImageGoalTask("kitchen_00", start, target))
    assert info["shortest_path_length"] == 1
    _, r, term, _, info = env.step(int(Action.Done))
    assert info["success"] and r == 5.0
    # Same position, other heading: not a success.
    turned = (target[0], target[1], (target[2] + 45) % 360, 0)
    env.set_task(ImageGoalTask("kitchen_00", turned, target))
    _, _, _, _, info = env.step(int(Action.Done))
    assert not info["success"]


@pytest.mark.parametrize("mode", ["features", "rgb", "both"])
def test_goal_is_the_view_at_the_target(mode):
    env = gym.make(IMAGE_GOAL_ID, scenes=SCENES, observation=mode).unwrapped
    obs, info = env.reset(seed=5)
    target = info["target"]
    obs2, _ = env.set_task(ImageGoalTask(info["scene"], target, target))
    keys = {"features": ["features"], "rgb": ["rgb"], "both": ["features", "rgb"]}[mode]
    assert sorted(obs) == sorted(keys + ["goal_" + k for k in keys])
    for k in keys:
        assert np.array_equal(obs["goal_" + k], obs2[k])
        assert env.observation_space[k].contains(obs[k])


def test_batched_matches_single_env_semantics():
    b = BatchedObjectGoalEnv(SCENES, num_envs=4, seed=0, max_steps=10)
    obs = b.reset()
    assert obs["features"].shape == (4, FEATURE_DIM) and obs["features"].dtype == np.float32
    assert obs["goal_vector"].dtype == np.float32 and "rgb" not in obs
    finished = 0
    for _ in range(25):
        obs, r, term, trunc, info = b.step(np.full(4, int(Action.RotateRight)))
        assert r.dtype == np.float32 and r.shape == (4,)
        finished += int((term | trunc).sum())
        assert not term.any()
    assert finished == 8  # every env truncated at steps 10 and 20, and autoreset


def test_batched_autoreset_returns_new_first_obs():
    b = BatchedObjectGoalEnv(SCENES, num_envs=2, seed=1, max_steps=50)
    b.reset()
    obs, r, term, trunc, info = b.step(np.array([int(Action.Done), int(Action.RotateLeft)]))
    assert term[0] and not term[1]
    assert b.core.steps[0] == 0 and b.core.steps[1] == 1
    assert np.array_equal(obs["features"][0], b.table.features(b.core.pose[:1])[0])


def test_batched_image_goal_task_runs_for_all_envs():
    b = BatchedImageGoalEnv(SCENES, num_envs=3, seed=0)
    task = b.goals.sample_task(np.random.default_rng(0))
    b.set_task(task)
    obs = b.reset()
    assert (obs["goal_features"] == obs["goal_features"][0]).all()
    assert [p for p in b.poses] == [task.start] * 3


def test_random_start_is_the_sampled_tasks_start():
    """``random_start`` draws what ``start_from_task(sample_task(rng))`` does, from the same
    generator state; without the path length it keeps the start and target and reads L 0."""
    spec = BatchedImageGoalEnv(SCENES, num_envs=1, seed=0).goals
    a, b, c = (np.random.default_rng(7) for _ in range(3))
    for _ in range(20):
        want = spec.start_from_task(spec.sample_task(a))
        assert spec.random_start(b) == want
        quick = spec.random_start(c, path_length=False)
        assert quick.L == 0 and (quick.scene_idx, quick.start, quick.target_pose, quick.target_label) == (
            want.scene_idx, want.start, want.target_pose, want.target_label)
        assert want.L >= 2  # start and target at least one action apart


def test_batched_fixed_episodes_run_once_each():
    from ultra_lite.envs.tasks import ObjectGoalEpisode

    single = gym.make(OBJECT_GOAL_ID, scenes=SCENES).unwrapped
    eps = []
    for s in range(3):
        _, info = single.reset(seed=s)
        cat = info["scene"].rsplit("_", 1)[0]
        eps.append(ObjectGoalEpisode(info["scene"], cat, info["pose"], info["target"], info["shortest_path_length"]))
    b = BatchedObjectGoalEnv(SCENES, num_envs=2, seed=0, episodes=eps)
    b.reset()
    seen = []
    while not b.exhausted:
        _, _, term, trunc, info = b.step(np.full(2, int(Action.Done)))
        seen += [int(i) for i, d in zip(info["episode_index"], term | trunc) if d and i >= 0]
    assert sorted(seen) == [0, 1, 2]


# --------------------------------------------------------------------------- bad input


def test_illegal_action_is_a_clear_error(obj_env):
    obj_env.reset(seed=0)
    with pytest.raises(ValueError, match="action=7"):
        obj_env.step(7)
    b = BatchedObjectGoalEnv(SCENES, num_envs=2, seed=0)
    b.reset()
    with pytest.raises(ValueError, match=r"action: \[-1\]"):
        b.step(np.array([0, -1]))
    with pytest.raises(ValueError, match="shape"):
        b.step(np.array([0, 1, 2]))


def test_unknown_scene_pose_and_target_are_clear_errors(obj_env):
    with pytest.raises(ValueError, match="'living_room_99' is not one of"):
        obj_env.reset(options={"scene": "living_room_99"})
    with pytest.raises(PoseError, match="x=0.3"):
        obj_env.reset(options={"scene": "kitchen_00", "pose": (0.3, 1.0, 0, 0)})
    with pytest.raises(ValueError, match="'Television' is not a target class of scene 'bathroom_00'"):
        obj_env.reset(options={"scene": "bathroom_00", "target": "Television"})
    with pytest.raises(ValueError, match="unknown split"):
        BatchedObjectGoalEnv("nonsense", num_envs=1)


def test_fixed_episodes_regenerate_and_are_valid():
    from ultra_lite.envs.episodes import PER_CATEGORY, generate_episodes
    from ultra_lite.envs.tasks import load_episodes

    for split in ("val", "test"):
        eps = load_episodes(split)
        assert eps == generate_episodes(split)
        assert len(eps) == 4 * PER_CATEGORY[split]
        assert sum(e.L >= 5 for e in eps) >= 0.3 * len(eps)  # a healthy share of long episodes
    with pytest.raises(ValueError, match="split='train'"):
        load_episodes("train")


def test_bench_env_reports_every_figure():
    from ultra_lite.envs.bench import TARGETS, bench_env, format_report

    res = bench_env("bathroom_00", quick=True)
    skipped = {"gym_vs_minigrid"} if any("minigrid" in n for n in res.get("notes", [])) else set()
    for key in set(TARGETS) - skipped:
        assert res[key] > 0, key
    assert res["gym_scenes_visited"] == 1 and res["gym_scenes_computed"] + res["gym_scenes_from_disk"] == 1
    assert res["first_use_render_s"] > 0 and res["first_use_encode_s"] > 0 and res["image_goal_resets_per_s"] > 0
    assert res["image_goal_resets_no_L_per_s"] > 0
    report = format_report(res)
    assert "bathroom_00" in report and "fresh process" in report


# --------------------------------------------------------------------------- reset options, end of episode


@pytest.mark.parametrize("env_id", [IMAGE_GOAL_ID, OBJECT_GOAL_ID])
def test_reset_options_are_validated(env_id):
    env = gym.make(env_id, scenes=SCENES).unwrapped
    _, info = env.reset(seed=0, options={"scene": "kitchen_00"})
    with pytest.raises(ValueError, match=r"unknown key 'poses'; valid keys: 'scene', 'pose', 'target'"):
        env.reset(options={"scene": "kitchen_00", "poses": info["pose"]})
    with pytest.raises(ValueError, match="options=.*expected a dict"):
        env.reset(options=[("scene", "kitchen_00")])
    with pytest.raises(PoseError, match=r"options\['pose'\].*four numbers"):
        env.reset(options={"scene": "kitchen_00", "pose": ()})  # no longer replaced by a random pose
    with pytest.raises(ValueError, match="'pose' needs 'scene'"):
        env.reset(options={"pose": info["pose"]})
    # A numpy pose is a pose (no "truth value is ambiguous"), and it is the start.
    _, info2 = env.reset(seed=1, options={"scene": "kitchen_00", "pose": np.array(info["pose"], dtype=float)})
    assert info2["pose"] == info["pose"] and all(type(c) in (int, float) for c in info2["pose"])


def test_image_goal_pins_a_numpy_target():
    env = gym.make(IMAGE_GOAL_ID, scenes=SCENES).unwrapped
    _, info = env.reset(seed=0, options={"scene": "bathroom_00"})
    target = np.array(info["target"])
    _, info2 = env.reset(seed=5, options={"scene": "bathroom_00", "target": target})
    assert info2["target"] == info["target"]
    with pytest.raises(ValueError, match="'target' needs 'scene'"):
        env.reset(options={"target": target})


def test_object_goal_target_must_be_a_class_name(obj_env):
    with pytest.raises(ValueError, match=r"options\['target'\]=3: expected a class name"):
        obj_env.reset(options={"scene": "kitchen_00", "target": 3})


@pytest.mark.parametrize("env_id", [IMAGE_GOAL_ID, OBJECT_GOAL_ID])
def test_step_after_the_end_is_refused_until_reset(env_id):
    from gymnasium.error import ResetNeeded

    env = gym.make(env_id, scenes=SCENES)
    env.reset(seed=0)
    _, _, term, _, _ = env.step(int(Action.Done))
    assert term
    with pytest.raises(ResetNeeded, match="call reset"):
        env.step(int(Action.RotateLeft))
    env.reset(seed=0)
    for _ in range(50):
        _, _, term, trunc, _ = env.step(int(Action.RotateLeft))
    assert trunc and not term
    with pytest.raises(ResetNeeded, match="terminated or truncated"):
        env.step(int(Action.RotateLeft))
    env.reset(seed=1)
    env.step(int(Action.RotateLeft))  # a new episode steps again
    raw = type(env.unwrapped)(scenes=SCENES)  # the env itself, without gym.make's wrappers
    with pytest.raises(ResetNeeded):
        raw.step(0)  # before the first reset
    raw.reset(seed=0)
    raw.step(int(Action.Done))
    with pytest.raises(ResetNeeded):
        raw.step(0)


def test_the_envs_are_v1_and_the_old_id_points_to_it():
    from gymnasium.error import DeprecatedEnv

    assert IMAGE_GOAL_ID.endswith("-v1") and OBJECT_GOAL_ID.endswith("-v1")
    with pytest.raises(DeprecatedEnv, match="ObjectGoal-v1"):
        gym.make("UltraLite/ObjectGoal-v0")

