"""What makes Algorithm 1's meta-training ask for skills: a Done that starts at the goal, tasks at
another position, r over the joint period, Reptile's meta-batches and its direction record, and
the curriculum statistics of a run's log."""

import copy

import numpy as np
import pytest
import torch

from ultra_lite.agents.flat import FlatLSTMPolicy
from ultra_lite.agents.hierarchical import GOAL_MATCH_AT, GOAL_MATCH_GAIN, HierarchicalPolicy
from ultra_lite.agents.task_generator import STOP, GeneratorPolicy
from ultra_lite.algos.a2c import A2CConfig
from ultra_lite.algos.task_generator import (
    MASKED_LOGIT,
    allowed_actions,
    diversity_kl,
    generator_rollout,
    heading_change,
)
from ultra_lite.algos.ultra import (
    MetaTrainConfig,
    init_meta_learner,
    meta_train,
    meta_training_stats,
    run_task,
    task_turn_rules,
)
from ultra_lite.envs.scene_cache import SceneTable
from ultra_lite.provenance import setup_torch
from ultra_lite.runs import RunDir
from ultra_lite.world.lattice import Action

setup_torch()

SCENES = ["kitchen_00", "bedroom_00", "bathroom_00"]


def tiny(**kw):
    cfg = MetaTrainConfig(seed=3, num_tasks=4, num_envs=4, warmup_updates=1, joint_updates=1, generator_max_steps=8,
                          checkpoint_every_tasks=1, a2c=A2CConfig(rollout_steps=8), scenes=list(SCENES))
    for k, v in kw.items():
        setattr(cfg, k, v)
    return cfg


@pytest.fixture(scope="module")
def table():
    return SceneTable(["kitchen_00"], 64, 64, observation="features")


def _done_probability(policy, x, g):
    """P(Done) of a fresh master's first step with view features x and goal features g."""
    obs = {"features": x.numpy(), "goal_features": g.numpy()}
    state = policy.initial_state(len(x))
    first = torch.ones(len(x), dtype=torch.bool)
    step, _ = policy.act_step(obs, state, first, torch.Generator().manual_seed(0))
    terms = policy.step_terms([step])
    if isinstance(policy, HierarchicalPolicy):
        xx, gg = policy._features(obs, state)
        _, done_logit, _, _ = policy._master(xx, gg, state, first)
        return torch.sigmoid(done_logit), terms
    raw = policy.sequence(x.unsqueeze(0), g.unsqueeze(0), state.h, state.c, first.unsqueeze(0),
                          torch.zeros(1, len(x), dtype=torch.int64))
    return torch.sigmoid(raw[0, :, 5]), terms


@pytest.mark.parametrize("kind", ["hierarchical", "flat"])
def test_goal_match_done_fires_at_the_goal_and_not_elsewhere(table, kind):
    feats = torch.from_numpy(table.features(np.arange(len(table.runtimes[0].graph.poses))))
    views = feats[::5]  # every fifth pose of the scene, against the goal of each of ten poses
    cls = HierarchicalPolicy if kind == "hierarchical" else FlatLSTMPolicy
    match = cls(done_init="goal_match", generator=torch.Generator().manual_seed(1))
    prior = cls(done_init="prior", generator=torch.Generator().manual_seed(1))
    at_goal = float(torch.sigmoid(torch.tensor(GOAL_MATCH_GAIN * (1 - GOAL_MATCH_AT))))
    shares = []
    for j in range(0, len(views), len(views) // 10):
        goal = views[j:j + 1].expand(len(views), -1)
        cos = torch.nn.functional.cosine_similarity(views, goal, dim=-1)
        with torch.no_grad():
            p_match, _ = _done_probability(match, views, goal)
            p_prior, _ = _done_probability(prior, views, goal)
        assert torch.allclose(p_prior, torch.full_like(p_prior, 1 / 6), atol=0.02)
        # at the goal itself (cos = 1) the logit starts near 500 * (1 - 0.995) = 2.5
        assert float(p_match[j]) == pytest.approx(at_goal, abs=0.03)
        assert float(p_match[cos < 0.98].max()) < 1e-3
        shares.append(float((p_match > 0.5).float().mean()))
    # A goal facing a blank wall matches many views (one of these ten fires at a fifth of the
    # room); a typical goal matches a few near-duplicate views, not the room.
    assert np.median(shares) < 0.02
    # a master re-initialised for a word vector starts at the prior again
    match.reset_master(torch.Generator().manual_seed(2), goal="vector", goal_dim=8)
    obs = {"features": views[:5].numpy(), "goal_vector": np.ones((5, 8), np.float32)}
    first = torch.ones(5, dtype=torch.bool)
    step, _ = match.act_step(obs, match.initial_state(5), first, torch.Generator().manual_seed(0))
    terms = match.step_terms([step])
    assert terms["done_kl"].abs().max() < 0.01  # P(Done) at the prior


def test_flat_goal_match_term_is_phi_and_reset_per_task():
    pol = FlatLSTMPolicy(done_init="goal_match", generator=torch.Generator().manual_seed(0))
    ids = {id(p) for p in pol.master_parameters()}
    assert id(pol.done_match.gain) in ids and not ids & {id(p) for p in pol.shared_parameters()}
    with torch.no_grad():
        pol.done_match.gain.fill_(1.0)
    pol.reset_master(torch.Generator().manual_seed(1))
    assert float(pol.done_match.gain.detach()) == GOAL_MATCH_GAIN


def test_generator_without_looks_never_looks_and_never_stops_at_the_start(table):
    rt = table.runtimes[0]
    graph = rt.graph
    level = graph.poses_at_horizon(1)
    mu = GeneratorPolicy(12, generator=torch.Generator().manual_seed(0))
    with torch.no_grad():  # a walker that wants to look and to stop at once
        mu.policy_head.bias[Action.LookUp] = mu.policy_head.bias[STOP] = 6.0
    views = lambda idx: torch.from_numpy(table.features(np.asarray(idx)))  # noqa: E731
    g = torch.Generator().manual_seed(0)
    same = 0
    for k in range(30):
        w = generator_rollout(mu, rt, int(level[k]), g, views=views)
        assert not np.isin(w.actions, [Action.LookUp, Action.LookDown]).any()
        p0, pT = graph.poses[w.pose_indices[0]], graph.poses[w.pose_indices[-1]]
        assert tuple(p0[:2]) != tuple(pT[:2]) or w.num_steps == mu.max_steps
        assert w.allowed.shape == (w.num_steps + 1, 6)
        same += tuple(p0[:2]) == tuple(pT[:2])
    assert same < 15  # only walks the cap ended (blocked ahead, turning on the spot) stay at the start
    loose = [generator_rollout(mu, rt, int(level[k]), g, views=views, looks=True, stop_at_start=True)
             for k in range(30)]
    assert sum(w.num_steps == 0 for w in loose) > 10  # as first written: Stop at once, or look
    kl = diversity_kl(mu, [copy.deepcopy(mu)], w.images, w.step_frac, w.allowed)
    assert torch.isfinite(kl).all() and float(kl.abs().max()) < 1e-6


def test_allowed_actions_masks():
    class G:
        poses = np.array([[0, 0, 0, 1], [0, 0, 1, 1], [1, 0, 1, 1]])

    assert allowed_actions(G, 1, 0).tolist() == [True, True, True, False, False, False]
    assert allowed_actions(G, 2, 0).tolist() == [True, True, True, False, False, True]
    assert allowed_actions(G, 1, 0, looks=True, stop_at_start=True).all()
    assert MASKED_LOGIT < -1e6


def test_turn_at_start_allows_a_stop_in_place_only_once_turned():
    class G:  # the start (0, 0) at heading 0; the same position at headings 1 and 7; another position
        poses = np.array([[0, 0, 0, 1], [0, 0, 1, 1], [0, 0, 7, 1], [1, 0, 0, 1]])

    stop = lambda k, **kw: bool(allowed_actions(G, k, 0, **kw)[STOP])  # noqa: E731
    assert [stop(k) for k in range(4)] == [False, False, False, True]
    assert [stop(k, turn_at_start=True) for k in range(4)] == [False, True, True, True]  # never the start itself
    assert [stop(k, stop_at_start=True) for k in range(4)] == [True] * 4


def test_min_turn_holds_stop_until_the_heading_has_turned_far_enough():
    class G:  # start heading 0 at (0, 0); elsewhere at headings 1 (45°), 2 (90°), 6 (270° = 90° right), 4 (180°)
        poses = np.array([[0, 0, 0, 1], [1, 0, 1, 1], [1, 0, 2, 1], [1, 0, 6, 1], [1, 0, 4, 1], [1, 0, 0, 1]])

    assert [heading_change(G, k, 0) for k in range(6)] == [0, 45, 90, 90, 180, 0]
    stop = lambda k, turn: bool(allowed_actions(G, k, 0, min_turn=turn)[STOP])  # noqa: E731
    assert [stop(k, 0) for k in range(1, 6)] == [True] * 5
    assert [stop(k, 45) for k in range(1, 6)] == [True, True, True, True, False]
    assert [stop(k, 90) for k in range(1, 6)] == [False, True, True, True, False]
    assert [stop(k, 180) for k in range(1, 6)] == [False, False, False, True, False]
    assert not stop(0, 0)  # at the start's position the other rule still holds


def test_a_min_turn_walk_ends_turned_unless_the_cap_ends_it(table):
    rt = table.runtimes[0]
    graph = rt.graph
    level = graph.poses_at_horizon(1)
    mu = GeneratorPolicy(12, generator=torch.Generator().manual_seed(0))
    with torch.no_grad():  # a walker that wants to stop at once
        mu.policy_head.bias[STOP] = 6.0
    views = lambda idx: torch.from_numpy(table.features(np.asarray(idx)))  # noqa: E731
    g = torch.Generator().manual_seed(0)
    walks = [generator_rollout(mu, rt, int(level[k]), g, views=views, min_turn=90) for k in range(30)]
    for w in walks:
        turned = heading_change(graph, w.pose_indices[-1], w.pose_indices[0])
        assert turned >= 90 or w.num_steps == mu.max_steps
    assert sum(w.num_steps < mu.max_steps for w in walks) > 10  # most walks stop once turned (18 of 30)
    assert min(w.num_steps for w in walks) >= 3  # two turns and a move at the least
    free = [generator_rollout(mu, rt, int(level[k]), g, views=views) for k in range(30)]
    assert min(w.num_steps for w in free) == 1  # without it the same walker stops after one move


def test_a_turn_share_asks_a_share_of_the_tasks_for_the_turn_and_leaves_other_runs_draws_alone():
    draws = lambda cfg: [task_turn_rules(cfg, np.random.default_rng(k)) for k in range(400)]  # noqa: E731
    shared = draws(tiny(generator_min_turn=90, generator_turn_share=0.3))
    assert set(shared) == {(0, False), (90, False)}
    assert 0.2 < shared.count((90, False)) / 400 < 0.4  # 100 of 400 here (binomial sd 9)
    both = draws(tiny(generator_min_turn=45, generator_turn_at_start=True, generator_turn_share=0.3))
    assert set(both) == {(0, False), (45, True)}  # the rules hold together or not at all
    assert draws(tiny(generator_min_turn=90)) == [(90, False)] * 400  # share 1: every task
    assert draws(tiny(generator_turn_share=0.3)) == [(0, False)] * 400  # no turn rule on: nothing to share
    for cfg in (tiny(generator_min_turn=90), tiny(generator_turn_share=0.3), tiny()):
        rng = np.random.default_rng(5)
        task_turn_rules(cfg, rng)
        assert rng.random() == np.random.default_rng(5).random()  # no draw taken from the task's stream
    ms = init_meta_learner(tiny(generator_min_turn=90, generator_turn_share=0.5, num_tasks=6))
    recs = [run_task(ms, i) for i in range(6)]
    graph = {rt.scene.id: rt.graph for rt in ms.env.table.runtimes}
    for rec in recs:
        g = graph[rec["scene"]]
        start, target = (g.index(tuple(rec[k])) for k in ("start", "target"))
        assert heading_change(g, target, start) >= rec["generator/min_turn"] or rec["generator/steps"] == 8
    assert {rec["generator/min_turn"] for rec in recs} == {0, 90}
    st = meta_training_stats(recs)
    assert st["turn_task_share"] == np.mean([rec["generator/min_turn"] == 90 for rec in recs])
    plain = run_task(init_meta_learner(tiny()), 0)
    assert "generator/min_turn" not in plain and "generator/turn_at_start" not in plain
    ms = init_meta_learner(tiny(generator_turn_at_start=True, num_tasks=8))
    recs = [run_task(ms, i) for i in range(8)]
    assert all(rec["generator/turn_at_start"] for rec in recs)
    for rec in recs:  # in place only once turned; never the start itself (unless the cap ends the walk)
        assert rec["target"] != rec["start"] or rec["generator/steps"] == 8
    assert any(rec["generator/same_position"] for rec in recs)  # 6 of 8 turn in place here


def test_turn_task_r_splits_r_by_what_the_task_asked():
    recs = [_rec(i, r, 2, **{"generator/min_turn": t}) for i, (r, t) in enumerate([(0.1, 90), (0.5, 0), (0.3, 90), (0.7, 0)])]
    st = meta_training_stats(recs)
    assert st["turn_task_share"] == 0.5
    assert st["turn_task_r"] == pytest.approx(0.2) and st["other_task_r"] == pytest.approx(0.6)
    assert "turn_task_share" not in meta_training_stats([_rec(0, 0.5, 1)])
    in_place = [_rec(i, r, 1, **{"generator/turn_at_start": t}) for i, (r, t) in enumerate([(0.9, True), (0.3, False)])]
    assert meta_training_stats(in_place)["turn_task_r"] == pytest.approx(0.9)


def test_r_is_the_joint_periods_and_task_keeps_the_first_rule():
    ms = init_meta_learner(tiny())
    rec = run_task(ms, 0)
    assert {"learner/warmup_success_rate", "learner/warmup_episodes", "generator/same_position"} <= set(rec)
    ms2 = init_meta_learner(tiny(success_over="task"))
    rec2 = run_task(ms2, 0)
    assert rec2["learner/episodes"] == rec["learner/episodes"] + rec["learner/warmup_episodes"]


def test_meta_batch_steps_theta_every_m_tasks_along_the_mean():
    ms = init_meta_learner(tiny(meta_batch=2, reptile_beta=1.0))
    theta0 = [p.detach().clone() for p in ms.meta_theta.parameters()]
    deltas = []

    r0 = run_task(ms, 0)
    assert not r0["reptile/outer_step"]
    assert all(torch.equal(a, b) for a, b in zip(theta0, ms.meta_theta.parameters()))  # no step yet
    assert ms.reptile.pending_count == 1
    deltas.append([d.clone() for d in ms.reptile.pending])
    r1 = run_task(ms, 1)
    assert r1["reptile/outer_step"] and ms.reptile.pending is None
    # β = 1: θ moved by the mean of the two tasks' θ̃ − θ
    total = [p.detach() - t for p, t in zip(ms.meta_theta.parameters(), theta0)]
    first = deltas[0]
    second_norm = r1["reptile/step_norm"]
    mean_norm = float(torch.cat([t.reshape(-1) for t in total]).norm())
    sum_first = float(torch.cat([(2 * t - f).reshape(-1) for t, f in zip(total, first)]).norm())
    assert sum_first == pytest.approx(second_norm, rel=1e-4)  # 2·mean − first = the second task's delta
    assert r1["reptile/drift"] == pytest.approx(mean_norm, rel=1e-5)
    assert r1["reptile/random_walk_drift"] == pytest.approx(mean_norm, rel=1e-5)  # one step: equal
    assert r1["reptile/drift_ratio"] == pytest.approx(1.0, rel=1e-5)


def test_a_short_last_meta_batch_is_stepped_not_dropped(tmp_path):
    ms = meta_train(tiny(meta_batch=3, num_tasks=4), tmp_path, progress=False)  # batches of 3 and 1
    recs = RunDir(tmp_path).read_log("meta_train")
    assert [r["reptile/outer_step"] for r in recs] == [False, False, True, True]
    assert ms.reptile.pending is None and ms.reptile.outer_steps == 2


def test_meta_batch_resume_mid_batch_equals_uninterrupted(tmp_path):
    cfg = tiny(meta_batch=2, num_tasks=4)
    a = meta_train(cfg, tmp_path / "a", progress=False)
    meta_train(cfg, tmp_path / "b", progress=False, stop_after=3)  # stopped half-way through a meta-batch
    b = meta_train(cfg, tmp_path / "b", progress=False)
    assert all(torch.equal(x, y) for x, y in zip(a.meta_theta.parameters(), b.meta_theta.parameters()))
    recs = RunDir(tmp_path / "a").read_log("meta_train")
    assert [r["reptile/outer_step"] for r in recs] == [False, True, False, True]
    assert "reptile/cosine_previous" in recs[3] and "reptile/cosine_previous" not in recs[1]


def _rec(i, r, d, same=False, length=40.0, **kw):
    return {"task": i, "learner/success_rate": r, "generator/distance": d, "generator/steps": d + 1,
            "learner/mean_length": length, "generator/same_position": same, **kw}


def test_meta_training_stats_counts_what_it_says():
    recs = [_rec(0, 0.0, 2, same=True), _rec(1, 0.5, 3), _rec(2, 0.25, 4, length=3.0), _rec(3, 1.0, 5),
            _rec(4, 0.8, 6, **{"reptile/cosine_previous": 0.5, "reptile/drift": 3.0, "reptile/random_walk_drift": 1.0,
                               "reptile/drift_ratio": 3.0})]
    st = meta_training_stats(recs)
    assert st["tasks"] == 5 and st["zero_share"] == pytest.approx(0.2)
    assert st["frontier_share"] == pytest.approx(0.6)  # 0.5, 0.25 and 0.8 (bounds included)
    assert st["other_position_share"] == pytest.approx(0.8)
    assert st["reach_share"] == pytest.approx(0.8)  # the task of distance 4 had 3-step episodes
    assert st["distance_trend"] == pytest.approx(100.0)  # one action a task
    assert st["distance_first_third"] == 2 and st["distance_last_third"] == 6
    assert st["drift_ratio"] == 3.0 and st["cosine_previous"] == 0.5
    assert st["near_r_first_half"] is None and st["near_r_gain"] is None  # no task one action away
    with pytest.raises(ValueError, match="no records"):
        meta_training_stats([])


def test_near_r_compares_the_one_action_tasks_of_the_two_halves():
    recs = [_rec(0, 0.4, 1), _rec(1, 0.0, 3), _rec(2, 0.6, 1), _rec(3, 0.9, 1), _rec(4, 0.1, 2), _rec(5, 0.7, 1)]
    st = meta_training_stats(recs)
    assert st["near_r_first_half"] == pytest.approx(0.5)  # tasks 0 and 2 (task 1 is 3 actions away)
    assert st["near_r_second_half"] == pytest.approx(0.8)  # tasks 3 and 5
    assert st["near_r_gain"] == pytest.approx(0.3)
    flat = meta_training_stats([_rec(i, 0.5, 1) for i in range(6)])
    assert flat["near_r_gain"] == 0.0


def test_mix_drift_tells_a_steady_change_from_a_random_walk():
    steady = [np.full((2, 5), 0.2) + np.array([[0.1 * i, -0.1 * i, 0, 0, 0], [0] * 5]) * 0.1 for i in range(9)]
    jitter = [np.full((2, 5), 0.2) + np.array([[0.01 * (-1) ** i, -0.01 * (-1) ** i, 0, 0, 0], [0] * 5])
              for i in range(9)]
    a = meta_training_stats([_rec(i, 0.5, 3, **{"theta/action_mix": m.tolist()}) for i, m in enumerate(steady)])
    b = meta_training_stats([_rec(i, 0.5, 3, **{"theta/action_mix": m.tolist()}) for i, m in enumerate(jitter)])
    assert a["mix_drift_ratio"] == pytest.approx(8 ** 0.5)  # 8 equal steps in one direction: √8
    assert b["mix_drift_ratio"] < 0.01  # back and forth: it ends where it began
    assert a["move_ahead_last"][0] == pytest.approx(0.28)


def test_the_options_stats_say_how_decided_the_master_was_and_how_alike_the_skills_grew():
    even = [_rec(i, 0.5, 2, **{"master/option_share": [0.25] * 4, "theta/pairwise_jsd": 0.7 - 0.1 * i})
            for i in range(3)]
    st = meta_training_stats(even + [_rec(3, 0.5, 2, **{"master/option_share": [1.0, 0, 0, 0]})])
    assert st["option_share_max"] == pytest.approx((3 * 0.25 + 1.0) / 4)  # the task without the field adds nothing
    assert st["jsd_first"] == pytest.approx(0.7) and st["jsd_last"] == pytest.approx(0.5)
    flat = meta_training_stats([_rec(0, 0.5, 2)])  # a flat learner logs neither
    assert "option_share_max" not in flat and "jsd_first" not in flat


def test_a_fresh_generator_stops_with_the_prior_it_is_given(table):
    from ultra_lite.agents.task_generator import stop_bias_for

    rt = table.runtimes[0]
    views = lambda idx: torch.from_numpy(table.features(np.asarray(idx)))  # noqa: E731
    level = rt.graph.poses_at_horizon(1)
    mu = GeneratorPolicy(12, generator=torch.Generator().manual_seed(0), stop_bias=stop_bias_for(0.5, 4))
    with torch.no_grad():
        logits = mu(views([int(level[0])]), torch.zeros(1))[0]
    elsewhere = next(int(p) for p in level if tuple(rt.graph.poses[p, :2]) != tuple(rt.graph.poses[level[0], :2]))
    allowed = allowed_actions(rt.graph, int(level[0]), elsewhere)  # a walker away from its start
    assert float(torch.softmax(logits.masked_fill(~allowed, MASKED_LOGIT), -1)[0, STOP]) == pytest.approx(0.5, abs=0.01)
    g = torch.Generator().manual_seed(1)
    eager = [generator_rollout(mu, rt, int(s), g, views=views) for s in level[:40]]
    flat = GeneratorPolicy(12, generator=torch.Generator().manual_seed(0))
    uniform = [generator_rollout(flat, rt, int(s), g, views=views) for s in level[:40]]
    # the walk must first leave the start's position (MoveAhead, 1 in 3 there), then stops at 1/2
    assert np.mean([w.num_steps for w in eager]) < np.mean([w.num_steps for w in uniform])
    assert np.mean([w.distance for w in eager]) < min(3.0, np.mean([w.distance for w in uniform]))
    with pytest.raises(ValueError, match="p_stop"):
        stop_bias_for(1.0, 4)
