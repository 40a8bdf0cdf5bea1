"""The hand-written skills (``agents.skills``): each skill's behaviour in a scene, the policy's
spec round trip, the true-state keys only where asked for, and the row end to end under smoke."""

import json

import numpy as np
import pytest
import torch

from ultra_lite.agents.core import MOVE_ACTIONS
from ultra_lite.agents.flat import FlatLSTMPolicy
from ultra_lite.agents.hierarchical import HierarchicalPolicy
from ultra_lite.agents.policies import make_policy, policy_spec
from ultra_lite.agents.skills import SKILLS, HandwrittenSkillsPolicy, ScriptedSkills, privileged_flags
from ultra_lite.algos.baselines import RandomPolicy
from ultra_lite.algos.transfer import load_policy, reads_true_state, save_policy
from ultra_lite.envs.batched import BatchedImageGoalEnv, BatchedObjectGoalEnv
from ultra_lite.envs.scene_cache import SceneTable
from ultra_lite.world.lattice import Action

SCENE = "kitchen_00"
N = 4  # the kit's option length


@pytest.fixture(scope="module")
def table():
    return SceneTable([SCENE])


def _positions(table, g):
    return table.runtimes[0].graph.poses[g, :2]


def _run_alone(table, skill: str, start: int, steps: int, generator=None) -> tuple[list[int], list[int]]:
    """Skill ``skill`` alone from global pose ``start``: its moves drawn as ``act_step`` draws
    them (Gumbel-max; argmax without a generator) -> (poses visited incl. the start, actions)."""
    subs = ScriptedSkills((skill,))
    g, poses, actions = start, [start], []
    for _ in range(steps):
        logits = subs(privileged_flags(table.privileged(np.array([g]))))[:, 0]
        if generator is not None:
            u = torch.rand(1, logits.shape[-1], generator=generator).clamp(1e-10, 1.0)
            logits = logits - (-u.log()).log()
        a = int(MOVE_ACTIONS[int(logits.argmax(-1))])
        actions.append(a)
        g = int(table.next_pose[g, a])
        poses.append(g)
    return poses, actions


def _level_starts(table, blocked: bool) -> list[int]:
    p = table.privileged(np.arange(table.num_poses))
    return list(np.flatnonzero((p["privileged_horizon"] == 0) & (p["privileged_blocked"] == blocked)))


@pytest.mark.parametrize("skill, turn", [("forward_left", Action.RotateLeft), ("forward_right", Action.RotateRight)])
def test_forward_skills_move_until_blocked_then_turn(table, skill, turn):
    free, blocked = _level_starts(table, False), _level_starts(table, True)
    assert free and blocked
    # blocked at the start: it turns (and does not bump); free: it moves to another position
    _, a = _run_alone(table, skill, blocked[0], 1)
    assert a == [int(turn)]
    poses, a = _run_alone(table, skill, free[0], 1)
    assert a == [int(Action.MoveAhead)] and (_positions(table, poses[1]) != _positions(table, poses[0])).any()
    # over a walk in a closed room: MoveAhead exactly where free, the turn exactly where blocked
    poses, actions = _run_alone(table, skill, free[0], 40)
    was_blocked = table.privileged(np.array(poses[:-1]))["privileged_blocked"]
    assert actions == [int(turn) if b else int(Action.MoveAhead) for b in was_blocked]
    assert was_blocked.any() and not was_blocked.all()  # it reached a wall and turned
    assert not table.collided[poses[:-1], actions].any()  # never bumps
    assert len({tuple(_positions(table, g)) for g in poses}) > 3  # it covered ground


@pytest.mark.parametrize("skill, delta", [("rotate_left", 1), ("rotate_right", -1)])
def test_rotations_turn_in_place(table, skill, delta):
    poses, actions = _run_alone(table, skill, _level_starts(table, False)[0], 8)
    graph_poses = table.runtimes[0].graph.poses
    assert set(actions) == {int(Action.RotateLeft if delta == 1 else Action.RotateRight)}
    headings = graph_poses[poses, 2]
    assert ((np.diff(headings) - delta) % 8 == 0).all() and headings[0] == headings[-1]  # 8 x 45 degrees
    assert (graph_poses[poses, :2] == graph_poses[poses[0], :2]).all()


@pytest.mark.parametrize("skill, away", [("glance_down", 30), ("glance_up", -30)])
def test_glances_return_to_level_within_an_option(table, skill, away):
    start = _level_starts(table, False)[0]
    poses, actions = _run_alone(table, skill, start, N)
    horizon = list(table.privileged(np.array(poses))["privileged_horizon"])
    assert horizon == [0, away, 0, away, 0]  # looks away and back: level again at the option's end
    assert set(actions) == {int(Action.LookDown), int(Action.LookUp)}
    graph_poses = table.runtimes[0].graph.poses
    assert (graph_poses[poses, :3] == graph_poses[start, :3]).all()  # position and heading kept
    # started off level (it never is under the kit's even N, but the rule holds): back to level at once
    off = int(table.next_pose[start, int(Action.LookUp if away > 0 else Action.LookDown)])
    poses, _ = _run_alone(table, skill, off, 1)
    assert table.privileged(np.array(poses))["privileged_horizon"].tolist() == [-away, 0]


def test_the_wander_is_random_reproducible_and_never_bumps(table):
    start = _level_starts(table, True)[0]

    def walk(seed):
        torch.manual_seed(1234 + seed)  # global state: it must not matter
        return _run_alone(table, "wander", start, 60, torch.Generator().manual_seed(seed))

    poses, actions = walk(0)
    assert walk(0) == (poses, actions)  # the same seed, the same walk
    assert walk(1) != (poses, actions)
    assert set(actions) == {int(Action.MoveAhead), int(Action.RotateLeft), int(Action.RotateRight)}  # no looks
    assert not table.collided[poses[:-1], actions].any()


def test_deterministic_skills_have_finite_log_probabilities():
    subs = ScriptedSkills()
    flags = torch.tensor([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, -1.0]])
    logp = torch.log_softmax(subs(flags), dim=-1)
    assert torch.isfinite(logp).all() and logp.shape == (4, len(SKILLS), 5)
    assert (logp.max(-1).values[:, :6] > -1e-9).all()  # one move of the six deterministic skills, surely
    with pytest.raises(ValueError, match="not the features"):
        subs(torch.zeros(4, 256))


# --------------------------------------------------------------------------- the policy


def _policy(seed=0, **kw):
    return HandwrittenSkillsPolicy(goal="vector", goal_dim=8, generator=torch.Generator().manual_seed(seed), **kw)


def test_policy_spec_round_trip_and_checkpoint(tmp_path):
    pol = _policy()
    spec = policy_spec(pol)
    assert spec["policy"] == "handwritten" and spec["skills"] == list(SKILLS) and spec["num_options"] == len(SKILLS)
    again = make_policy(json.loads(json.dumps(spec)))
    assert type(again) is HandwrittenSkillsPolicy and policy_spec(again) == spec
    again.load_state_dict(pol.state_dict())
    assert pol.shared_parameters() == []  # θ is the scripts: meta-testing trains φ alone
    assert policy_spec(HierarchicalPolicy(goal="vector", goal_dim=8))["policy"] == "hierarchical"
    path = save_policy(tmp_path / "p.pt", pol)
    loaded, meta = load_policy(path)
    assert type(loaded) is HandwrittenSkillsPolicy and meta["policy_spec"] == spec
    for k, v in pol.state_dict().items():
        assert torch.equal(loaded.state_dict()[k], v)
    fewer = _policy(skills=("forward_left", "rotate_right"))
    assert make_policy(policy_spec(fewer)).num_options == 2
    with pytest.raises(ValueError, match="num_options=5"):
        _policy(num_options=5)
    with pytest.raises(ValueError, match="moonwalk"):
        _policy(skills=("forward_left", "moonwalk"))


def test_the_blind_variant_never_reads_move_ahead_as_blocked(table):
    blocked = _level_starts(table, True)
    obs = table.privileged(np.array(blocked[:3]))
    sighted, blind = _policy(), _policy(reads_walls=False)
    x = torch.zeros(3, 4)
    seen, unseen = sighted.subpolicy_input(obs, x), blind.subpolicy_input(obs, x)
    assert (seen[:, 0] == 1).all() and (unseen[:, 0] == 0).all()  # the sighted read the walls, the blind never
    assert torch.equal(seen[:, 1], unseen[:, 1])  # the horizon read stays
    assert (obs["privileged_blocked"] == 1).all()  # and the observation itself was left as it was
    # where MoveAhead is blocked: the sighted forward skills turn, the blind ones press on
    def forward_moves(pol):
        logits = pol.theta["subpolicies"](pol.subpolicy_input(obs, x))[:, :2]  # forward_left, forward_right
        return [[MOVE_ACTIONS[int(m)] for m in row] for row in logits.argmax(-1)]

    assert forward_moves(sighted) == [[Action.RotateLeft, Action.RotateRight]] * 3
    assert forward_moves(blind) == [[Action.MoveAhead, Action.MoveAhead]] * 3
    # its spec says so and rebuilds it; the sighted spec is the one it always was (no reads_walls key)
    spec = policy_spec(blind)
    assert spec["reads_walls"] is False and "reads_walls" not in policy_spec(sighted)
    assert make_policy(json.loads(json.dumps(spec))).reads_walls is False
    with pytest.raises(ValueError, match="reads_walls='no'"):
        _policy(reads_walls="no")


def test_the_blind_row_builds_the_blind_policy():
    from ultra_lite.experiments.methods import meta_test_policy_spec
    from ultra_lite.experiments.profiles import PROFILES
    from ultra_lite.experiments.registry import METHODS

    prof = PROFILES["smoke"]
    blind, sighted = (meta_test_policy_spec(METHODS[k], prof) for k in ("handwritten_blind", "handwritten"))
    assert blind == {**sighted, "reads_walls": False} and sighted["policy"] == "handwritten"


def test_only_the_handwritten_policy_gets_the_true_state():
    assert reads_true_state(_policy())
    assert not any(reads_true_state(p) for p in (HierarchicalPolicy(goal="vector", goal_dim=8),
                                                  FlatLSTMPolicy(goal="vector", goal_dim=8), RandomPolicy()))
    plain = BatchedObjectGoalEnv([SCENE], num_envs=3, seed=0)
    told = BatchedObjectGoalEnv([SCENE], num_envs=3, seed=0, privileged=True)
    a, b = plain.reset(), told.reset()
    assert set(a) == {"features", "goal_class", "goal_vector"}  # every other method's observation, unchanged
    assert set(b) == set(a) | {"privileged_blocked", "privileged_horizon"}
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert np.array_equal(b["privileged_blocked"], told.table.collided[told.core.pose, int(Action.MoveAhead)])
    assert "privileged_blocked" not in BatchedImageGoalEnv([SCENE], num_envs=2, seed=0).reset()
    # the learners' step keeps no second input (the hook is a no-op for them)
    hier = HierarchicalPolicy(goal="vector", goal_dim=a["goal_vector"].shape[1])
    step, _ = hier.act_step(a, hier.initial_state(3), torch.ones(3, dtype=torch.bool), torch.Generator())
    assert step.sub_x is None
    pol = _policy()
    with pytest.raises(KeyError, match="privileged=True"):
        pol.act_step({**a, "goal_vector": a["goal_vector"][:, :8]}, pol.initial_state(3),
                     torch.ones(3, dtype=torch.bool), torch.Generator())


def _rollout(seed: int, num_steps: int = 12) -> tuple[HandwrittenSkillsPolicy, list, list]:
    """A fresh policy acting ``num_steps`` in 8 envs, drawing from a generator seeded ``seed``."""
    torch.manual_seed(99 + seed)  # global state: it must not matter
    env = BatchedObjectGoalEnv([SCENE], num_envs=8, seed=0, privileged=True)
    obs = env.reset()
    pol = HandwrittenSkillsPolicy(goal="vector", goal_dim=obs["goal_vector"].shape[1])
    state, first, gen = pol.initial_state(8), torch.ones(8, dtype=torch.bool), torch.Generator().manual_seed(seed)
    steps, flags = [], []
    for _ in range(num_steps):
        flags.append(privileged_flags(obs))
        step, state = pol.act_step(obs, state, first, gen)
        steps.append(step)
        obs, _, term, trunc, _ = env.step(step.action.numpy())
        first = torch.from_numpy(term | trunc)
    return pol, steps, flags


def test_the_policy_acts_and_recomputes_with_its_skills():
    """act_step's moves are the skill in control's, the same for the same seed (the wander's
    too); step_terms recomputes the rollout's log-probabilities from the flags it kept (finite,
    and near 0 for the deterministic skills)."""
    pol, steps, flags = _rollout(0)
    for step, f in zip(steps, flags):
        want = pol.theta["subpolicies"](f).argmax(-1)[torch.arange(8), step.option]
        det = step.option < SKILLS.index("wander")
        assert torch.equal(step.move[det], want[det])
    actions = torch.stack([s.action for s in steps])
    assert torch.equal(torch.stack([s.action for s in _rollout(0)[1]]), actions)
    assert not torch.equal(torch.stack([s.action for s in _rollout(1)[1]]), actions)
    terms = pol.step_terms(steps)
    assert torch.isfinite(terms["logp_sub"]).all()
    option, acted = terms["option"], terms["sub_acted"]
    assert (terms["logp_sub"][acted & (option < SKILLS.index("wander"))] > -1e-9).all()


def test_figure_4s_records_run_the_skills_on_the_true_state():
    from ultra_lite.viz.rollouts import subpolicy_records

    recs = subpolicy_records(_policy(), [SCENE], steps=N)
    assert set(recs[(SKILLS.index("rotate_left"), SCENE)]["actions"]) == {int(Action.RotateLeft)}
    glance = recs[(SKILLS.index("glance_down"), SCENE)]
    assert glance["actions"] == [int(Action.LookDown), int(Action.LookUp)] * (N // 2)
    assert glance["poses"][-1] == glance["poses"][0]


def test_the_row_runs_end_to_end_under_smoke(tmp_path, capsys):
    from ultra_lite import records as R
    from ultra_lite.cli import main
    from ultra_lite.experiments.report import beyond_verdicts, console_report, render_beyond, results_markdown

    out = tmp_path / "hw"
    assert main(["train", "handwritten", "--profile", "smoke", "--seed", "0", "--quiet", "--out", str(out)]) == 0
    assert "test: Success" in capsys.readouterr().out
    result = R.read_test(out)["result"]
    assert result["method"] == "Hand-written skills (frozen)" and result["K"] == len(SKILLS)
    assert result["config"]["fairness"]["meta_test_trains"] == ["master"]
    assert result["config"]["architecture"]["theta_parameters"] == 0
    best, meta = load_policy(R.checkpoint_path(out, "transfer_best"))
    assert type(best) is HandwrittenSkillsPolicy and meta["policy_spec"]["policy"] == "handwritten"
    # the report shows the row in its own table, without a paper number
    rows = [dict(result, seed=0), {"method": "ULTRA", "seed": 0, "metrics": dict(result["metrics"])}]
    md, csv_text = render_beyond(rows)
    assert "| Hand-written skills (frozen) | 1 |" in md and "| ULTRA | 1 |" in md and "paper" not in md
    assert csv_text.splitlines()[-1].startswith("Hand-written skills (frozen),1,")
    assert beyond_verdicts(rows)[0].startswith("**ULTRA vs Hand-written skills (frozen):**")
    assert render_beyond(rows[1:]) is None
    assert "### Beyond the paper" in results_markdown(tmp_path, rows) and "Beyond the paper" in console_report(rows)
    assert "Beyond the paper" not in console_report(rows[1:])


def test_the_committed_blind_rows_are_the_sighted_rows_but_for_the_read_of_the_walls():
    """The reference results' "Hand-written skills, blind (frozen)" jobs: the sighted row's jobs,
    seed for seed, but for the method (its meta-testing config, profile and test episodes the
    same), and without the read of the walls the row scores lower on average."""
    from ultra_lite import records as R
    from ultra_lite.experiments.runner import load_results, reference_results_dir

    ref = reference_results_dir()
    by = {}
    for r in load_results(ref):
        by.setdefault(r["method_key"], {})[r["seed"]] = r
    blind, sighted = by["handwritten_blind"], by["handwritten"]
    assert sorted(blind) == sorted(sighted) == list(range(5))
    for seed, r in blind.items():
        assert r["config"]["method"]["policy"] == "handwritten_blind"
        assert r["config"]["method"]["key"] != sighted[seed]["config"]["method"]["key"]
        for part in ("profile", "transfer", "architecture", "fairness", "perception"):
            assert r["config"][part] == sighted[seed]["config"][part], part
        tests = [R.read_test(ref / "runs" / f"{k}__seed{seed}")["records"] for k in ("handwritten_blind", "handwritten")]
        episodes = [[(e["scene"], e["target"], e["L"]) for e in t] for t in tests]
        assert episodes[0] == episodes[1] and len(episodes[0]) == 1000
    mean = lambda rows: np.mean([r["metrics"]["success_all"] for r in rows.values()])  # noqa: E731
    assert mean(blind) < mean(sighted)
