"""The learner's networks: shapes, parameter ownership (θ vs φ), options and Done, and the two
perceptions (frozen features by default, a conv encoder on pixels)."""

import copy

import numpy as np
import pytest
import torch

from ultra_lite.agents import FlatLSTMPolicy, GeneratorPolicy, HierarchicalPolicy, SubPolicies
from ultra_lite.agents.core import (
    DONE,
    FEATURE_DIM,
    ConvEncoder,
    FrozenFeatures,
    images_to_tensor,
    lstm_sequence,
    move_entropy,
    prev_action_onehot,
    stack_inputs,
)
from ultra_lite.algos.a2c import A2CConfig, Runner, a2c_loss, collect_rollout
from ultra_lite.envs.toy import ToyCorridorEnv
from ultra_lite.provenance import setup_torch

setup_torch()  # one thread, flushed denormals: the speeds the tests' budgets assume


def n_params(module):
    return sum(p.numel() for p in module.parameters())


def test_encoder_shape():
    enc = ConvEncoder(64, 64, 256)
    x = images_to_tensor(np.zeros((5, 64, 64, 3), dtype=np.uint8))
    assert x.shape == (5, 3, 64, 64)
    assert enc(x).shape == (5, 256)
    frozen = FrozenFeatures()
    f = np.random.default_rng(0).random((5, FEATURE_DIM), dtype=np.float32)
    out = frozen.encode(f)
    assert out.dtype == torch.float32 and out.shape == (5, FEATURE_DIM) and np.array_equal(out.numpy(), f)
    assert not list(frozen.parameters())
    with pytest.raises(ValueError, match="width 7"):
        frozen.encode(np.zeros((2, 7), dtype=np.float32))


@pytest.mark.parametrize("make", [
    lambda p: HierarchicalPolicy(goal="vector", goal_dim=8, perception=p),
    lambda p: FlatLSTMPolicy(goal="vector", goal_dim=8, perception=p),
    lambda p: GeneratorPolicy(perception=p),
])
def test_unknown_perception_is_refused_by_name(make):
    with pytest.raises(ValueError, match="perception='resnet'"):
        make("resnet")


def _features_obs(B=4, seed=0, requires_grad=False):
    f = torch.rand(B, FEATURE_DIM, generator=torch.Generator().manual_seed(seed), requires_grad=requires_grad)
    return {"features": f, "goal_vector": torch.zeros(B, 8)}


@pytest.mark.parametrize("cls", [HierarchicalPolicy, FlatLSTMPolicy])
def test_features_path_reads_the_features_and_keeps_the_encoder_frozen(cls):
    """The default perception reads ``obs["features"]`` (no image needed), every parameter is a
    head's (none is an encoder's), and no gradient flows back into the features."""
    pol = cls(goal="vector", goal_dim=8, generator=torch.Generator().manual_seed(0))
    assert pol.perception == "features" and not list(pol.theta["encoder"].parameters())
    obs = _features_obs(requires_grad=True)
    first = torch.ones(4, dtype=torch.bool)
    out, _ = pol.act(obs, pol.initial_state(4), first, torch.Generator().manual_seed(0))
    (out.logp_step.sum() + out.value.sum() + out.entropy_step.sum()).backward()
    assert obs["features"].grad is None  # the frozen encoder's output gets no gradient
    assert any(p.grad is not None for p in pol.shared_parameters())  # θ's heads train on it
    v0 = pol.value(_features_obs(seed=0), pol.initial_state(4), first)
    v1 = pol.value(_features_obs(seed=1), pol.initial_state(4), first)
    assert not torch.allclose(v0, v1)  # what the policy computes depends on the features
    with pytest.raises(KeyError, match="observation='features'"):
        pol.act({"rgb": np.zeros((4, 64, 64, 3), np.uint8), "goal_vector": torch.zeros(4, 8)}, pol.initial_state(4),
                first, torch.Generator().manual_seed(0))


@pytest.mark.parametrize("cls", [HierarchicalPolicy, FlatLSTMPolicy])
def test_pixels_path_trains_its_conv_encoder(cls):
    env = ToyCorridorEnv(num_envs=4, length=6, observation="rgb")
    pol = cls(goal="image", perception="pixels", generator=torch.Generator().manual_seed(0))
    assert isinstance(pol.theta["encoder"], ConvEncoder)
    r = collect_rollout(Runner.start(env, pol), pol, 4, torch.Generator().manual_seed(0))
    (r.logp_step.sum() + r.value.sum()).backward()
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in pol.theta["encoder"].parameters())


def _act_steps(env, pol, T: int) -> list:
    """``T`` consecutive ``act_step`` s of ``pol`` on ``env`` from a reset (seeded draws)."""
    B = env.num_envs
    obs, state, first = env.reset(seed=0), pol.initial_state(B), torch.ones(B, dtype=torch.bool)
    steps, g = [], torch.Generator().manual_seed(3)
    for _ in range(T):
        step, state = pol.act_step(obs, state, first, g)
        obs, _, term, trunc, _ = env.step(step.action.numpy())
        first = torch.from_numpy(term | trunc)
        steps.append(step)
    return steps


@pytest.mark.parametrize("perception", ["features", "pixels"])
def test_batched_rollout_terms_equal_the_per_step_ones(perception):
    """``collect_rollout`` evaluates a rollout's log-probabilities in one batched pass
    (``step_terms``); they equal what ``act`` gives step by step."""
    env = ToyCorridorEnv(num_envs=5, length=6, task=None, observation="rgb" if perception == "pixels" else "features")
    for pol in (HierarchicalPolicy(num_options=3, option_len=2, goal="image", perception=perception),
                FlatLSTMPolicy(goal="image", perception=perception)):
        steps = _act_steps(env, pol, 6)
        batched = pol.step_terms(steps)
        for t, step in enumerate(steps):
            for k, v in pol.step_terms([step]).items():
                assert torch.allclose(batched[k][t], v[0], atol=1e-6), k


def _per_step_reference(pol, steps):
    """A rollout's outputs the plain way, for :func:`test_recomputed_rollout_equals_a_per_step_pass`:
    one step at a time through the policy's own one-step modules (``nn.LSTMCell``, the master's
    ``forward``, every sub-policy head), the graph carried through the LSTM state."""
    h, c, out = steps[0].h_in, steps[0].c_in, []
    for t, s in enumerate(steps):
        keep = (~s.first).float().unsqueeze(-1)
        prev = prev_action_onehot(steps[0].prev_action if t == 0 else steps[t - 1].action, s.first)
        if isinstance(pol, HierarchicalPolicy):
            opt, done, value, (h, c) = pol.phi(s.x, s.goal, (h * keep, c * keep), prev)
            move = pol.theta["subpolicies"].selected(s.x, s.option)
            out.append(torch.cat([opt, done[:, None], value[:, None], move], -1))
        else:
            seen = pol.theta["obs_net"](s.x) if "obs_net" in pol.theta else s.x
            emb, gate = pol.phi(s.x, s.goal)
            h, c = pol.theta["lstm"](torch.cat([seen * gate, emb, prev], -1), (h * keep, c * keep))
            out.append(pol.theta["heads"](h))
    return torch.stack(out)


def _recomputed(pol, steps):
    """The same outputs as :func:`_per_step_reference`, from the batched recomputation
    (``MasterPolicy.sequence`` with ``SubPolicies.selected_grouped``, ``FlatLSTMPolicy.sequence``)."""
    T = len(steps)
    x, goal, first, prev = stack_inputs(steps)
    if isinstance(pol, HierarchicalPolicy):
        opt, done, value = pol.phi.sequence(x, goal, steps[0].h_in, steps[0].c_in, first, prev)
        option = torch.stack([s.option for s in steps])
        move = pol.theta["subpolicies"].selected_grouped(x.reshape(-1, x.shape[-1]), option.reshape(-1))
        return torch.cat([opt, done[..., None], value[..., None], move.view(T, -1, move.shape[-1])], -1)
    return pol.sequence(x, goal, steps[0].h_in, steps[0].c_in, first, prev)


@pytest.mark.parametrize("goal", ["image", "vector"])
@pytest.mark.parametrize("cls", [HierarchicalPolicy, FlatLSTMPolicy])
def test_recomputed_rollout_equals_a_per_step_pass(cls, goal):
    """``act_step`` draws without graph and ``step_terms`` recomputes the rollout in a batched
    pass (``lstm_sequence``, ``MasterPolicy.sequence``, ``SubPolicies.selected_grouped``): its
    outputs and its gradients, into every parameter, equal a per-step pass with the graph carried
    through the LSTM state (episodes end and restart inside the rollout)."""
    env = ToyCorridorEnv(num_envs=6, length=4, max_steps=5, task=None, seed=1)
    kw = dict(goal_dim=env.length) if goal == "vector" else {}  # the toy goal vector: a one-hot cell
    pol = cls(goal=goal, generator=torch.Generator().manual_seed(2), **kw)
    steps = _act_steps(env, pol, 9)
    assert 0 < int(torch.stack([s.first for s in steps[1:]]).sum()) < 6 * 8  # resets inside the rollout
    ref, new = _per_step_reference(pol, steps), _recomputed(pol, steps)
    assert ref.shape == new.shape
    assert torch.allclose(new, ref, atol=1e-5)
    w = torch.randn(ref.shape, generator=torch.Generator().manual_seed(4))
    params = [p for p in pol.parameters()]
    g_ref = torch.autograd.grad((ref * w).sum(), params, allow_unused=True)
    g_new = torch.autograd.grad((new * w).sum(), params, allow_unused=True)
    for p, a, b in zip(params, g_ref, g_new):
        assert (a is None) == (b is None)
        if a is not None:
            assert torch.allclose(a, b, atol=1e-4, rtol=1e-4), tuple(p.shape)
    assert sum(a is not None and a.abs().sum() > 0 for a in g_ref) > 5


def test_lstm_sequence_frozen_keeps_the_cell_out_of_the_graph():
    cell = torch.nn.LSTMCell(5, 4)
    x = torch.randn(3, 2, 5, requires_grad=True)
    first = torch.tensor([[True, True], [False, True], [False, False]])
    out = lstm_sequence(cell, x, torch.zeros(2, 4), torch.zeros(2, 4), first, frozen=True)
    out.sum().backward()
    assert all(p.grad is None for p in cell.parameters()) and x.grad.abs().sum() > 0
    # a reset cuts the recurrence: env 1's last step does not depend on its first input
    grad = torch.autograd.grad(lstm_sequence(cell, x, torch.zeros(2, 4), torch.zeros(2, 4), first)[2, 1].sum(), x)[0]
    assert grad[0, 1].abs().sum() == 0 and grad[2, 1].abs().sum() > 0


def test_theta_phi_partition_and_sizes():
    hier = HierarchicalPolicy(goal="vector", goal_dim=384)
    theta = {id(p) for p in hier.shared_parameters()}
    phi = {id(p) for p in hier.master_parameters()}
    assert not theta & phi
    assert theta | phi == {id(p) for p in hier.parameters()}
    assert theta == {id(p) for p in hier.theta["subpolicies"].parameters()}  # features: θ is the heads
    pixels = HierarchicalPolicy(goal="vector", goal_dim=384, perception="pixels")
    assert {id(p) for p in pixels.theta["encoder"].parameters()} <= {id(p) for p in pixels.shared_parameters()}
    for perception in ("features", "pixels"):
        flat = FlatLSTMPolicy(goal="vector", goal_dim=384, perception=perception)
        h = HierarchicalPolicy(goal="vector", goal_dim=384, perception=perception)
        assert 0.7 < n_params(flat) / n_params(h) < 1.4  # "of similar size"


def test_reset_master_is_seeded_and_leaves_theta():
    pol = HierarchicalPolicy(generator=torch.Generator().manual_seed(1))
    theta0 = {k: v.clone() for k, v in pol.theta.state_dict().items()}
    pol.reset_master(torch.Generator().manual_seed(7))
    a = {k: v.clone() for k, v in pol.phi.state_dict().items()}
    pol.reset_master(torch.Generator().manual_seed(7))
    b = pol.phi.state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert all(torch.equal(theta0[k], v) for k, v in pol.theta.state_dict().items())
    pol.reset_master(torch.Generator().manual_seed(8))
    assert not all(torch.equal(a[k], v) for k, v in pol.phi.state_dict().items())


def test_subpolicies_selected_matches_all():
    sp = SubPolicies(7, 16, hidden=8)
    sp.reset_parameters(torch.Generator().manual_seed(0))
    x = torch.randn(5, 16, generator=torch.Generator().manual_seed(1))
    opt = torch.tensor([0, 3, 6, 3, 1])
    assert torch.allclose(sp(x)[torch.arange(5), opt], sp.selected(x, opt), atol=1e-6)
    assert torch.allclose(sp.selected_grouped(x, opt), sp.selected(x, opt), atol=1e-6)  # heads 2, 4, 5 unused


def test_option_runs_exactly_n_steps_unless_episode_ends():
    N = 3
    env = ToyCorridorEnv(num_envs=6, length=6, max_steps=7, task=None, seed=0)
    pol = HierarchicalPolicy(num_options=4, option_len=N, goal="vector", goal_dim=6,
                             done_prior=0.15, generator=torch.Generator().manual_seed(0))
    runner = Runner.start(env, pol)
    r = collect_rollout(runner, pol, 60, torch.Generator().manual_seed(1))
    dec, opt, done = r.decision.numpy(), r.option.numpy(), r.done.numpy()
    assert dec[0].all()  # every env starts an episode, so the master decides
    checked_cut = checked_full = 0
    for b in range(env.num_envs):
        starts = np.flatnonzero(dec[:, b])
        for s, e in zip(starts[:-1], starts[1:]):
            assert (opt[s:e, b] == opt[s, b]).all()  # the option does not change inside
            if done[s:e, b].any():
                assert done[e - 1, b] and e - s <= N  # cut short only by the end of an episode
                checked_cut += 1
            else:
                assert e - s == N
                checked_full += 1
    assert checked_cut > 0 and checked_full > 0


def test_done_comes_from_the_master_only():
    env = ToyCorridorEnv(num_envs=8, length=6, task=None)
    pol = HierarchicalPolicy(goal="vector", goal_dim=6, generator=torch.Generator().manual_seed(0))
    r = collect_rollout(Runner.start(env, pol), pol, 30, torch.Generator().manual_seed(2))
    # A Done step is exactly a step where no sub-policy acted; sub-policies only emit moves.
    steps = r.done & ~r.sub_acted
    assert steps.any()
    assert torch.equal(r.logp_sub[~r.sub_acted], torch.zeros(int((~r.sub_acted).sum())))


@pytest.mark.parametrize("cls", [HierarchicalPolicy, FlatLSTMPolicy])
def test_train_shared_false_gives_theta_no_gradient(cls):
    env = ToyCorridorEnv(num_envs=4, length=6)
    pol = cls(goal="image", generator=torch.Generator().manual_seed(0))
    pol.train_shared = False
    r = collect_rollout(Runner.start(env, pol), pol, 5, torch.Generator().manual_seed(0))
    (r.logp_step.sum() + r.logp_option.sum() + r.value.sum()).backward()
    assert all(p.grad is None for p in pol.shared_parameters())
    assert any(p.grad is not None for p in pol.master_parameters())


@pytest.mark.parametrize("perception, views", [("features", torch.rand(4, FEATURE_DIM)),
                                               ("pixels", torch.zeros(4, 3, 64, 64))])
def test_generator_policy_shapes(perception, views):
    mu = GeneratorPolicy(max_steps=10, perception=perception)
    logits, value = mu(views, torch.zeros(4))
    assert logits.shape == (4, 6) and value.shape == (4,)
    assert torch.allclose(logits.softmax(-1), torch.full((4, 6), 1 / 6), atol=0.02)  # starts near uniform
    assert bool(list(mu.encoder.parameters())) == (perception == "pixels")


def test_actions_are_valid():
    env = ToyCorridorEnv(num_envs=4, length=6)
    for pol in (HierarchicalPolicy(goal="image"), FlatLSTMPolicy(goal="image")):
        r = collect_rollout(Runner.start(env, pol), pol, 10, torch.Generator().manual_seed(0))
        assert r.reward.shape == (10, 4)
    out, _ = pol.act(env.reset(), pol.initial_state(4), torch.ones(4, dtype=torch.bool),
                     torch.Generator().manual_seed(0))
    assert ((out.action >= 0) & (out.action <= DONE)).all()


def test_done_prior_and_done_kl():
    import math

    import torch

    from ultra_lite.agents import FlatLSTMPolicy, HierarchicalPolicy
    from ultra_lite.agents.core import bernoulli_kl

    flat = FlatLSTMPolicy(goal="vector", goal_dim=8, height=64, width=64, done_prior=0.05)
    logits = flat._logits(flat.theta["heads"].bias.detach()[:DONE + 1].unsqueeze(0))
    assert math.isclose(float(torch.softmax(logits, -1)[0, DONE]), 0.05, rel_tol=1e-5)
    assert float(bernoulli_kl(torch.tensor([0.05]), 0.05)) < 1e-6
    assert float(bernoulli_kl(torch.tensor([0.5]), 0.05)) > 0.5
    hier = HierarchicalPolicy(3, 2, goal="vector", goal_dim=8, height=64, width=64, done_prior=0.05)
    obs = {"features": torch.zeros(2, FEATURE_DIM), "goal_vector": torch.zeros(2, 8)}
    first = torch.ones(2, dtype=torch.bool)
    for pol in (flat, hier):
        out, _ = pol.act(obs, pol.initial_state(2), first, torch.Generator().manual_seed(0))
        assert out.done_kl.shape == (2,) and float(out.done_kl.detach().max()) < 1e-3


# ------------------------------------------------------------------ Done, previous action, goal (2026-12-16)


def _rollout_terms(pol, B=6, T=8, seed=0):
    env = ToyCorridorEnv(num_envs=B, length=6, task=None, seed=seed)
    return collect_rollout(Runner.start(env, pol), pol, T, torch.Generator().manual_seed(seed))


def test_move_entropy_ignores_the_done_logit():
    """The flat policy's per-step entropy is the moves' given no Done: its gradient with respect to
    Done's logit is exactly zero (the six-way entropy's is not: it pulls P(Done) towards 1/6)."""
    logits = torch.randn(7, 6, generator=torch.Generator().manual_seed(0)).requires_grad_()
    move_entropy(logits).sum().backward()
    assert torch.equal(logits.grad[:, DONE], torch.zeros(7))
    assert logits.grad[:, :DONE].abs().sum() > 0  # it still explores the moves
    full = logits.detach().clone().requires_grad_()
    p = torch.softmax(full, -1)
    (-(p * p.log()).sum(-1)).sum().backward()
    assert full.grad[:, DONE].abs().sum() > 1e-3  # what the old term did


@pytest.mark.parametrize("cls", [HierarchicalPolicy, FlatLSTMPolicy])
def test_entropy_bonus_gives_the_done_decision_no_gradient(cls):
    """On a real rollout, the entropy terms that ``a2c_loss`` rewards (per step and per option)
    give no gradient to whatever sets P(Done): the hierarchical master's Done head, or the flat
    head's Done row; and P(Done) does not depend on the move logits' normaliser."""
    pol = cls(goal="image", generator=torch.Generator().manual_seed(0))
    r = _rollout_terms(pol)
    (r.entropy_step.sum() + r.entropy_option.sum()).backward()
    if cls is HierarchicalPolicy:
        K = pol.num_options  # the master's heads: rows 0..K-1 options, K Done, K+1 value
        assert pol.phi.heads.weight.grad is None or not pol.phi.heads.weight.grad[K:].any()
        assert any(p.grad is not None and p.grad.any() for p in pol.theta["subpolicies"].parameters())
    else:
        head = pol.theta["heads"]  # rows 0..4 moves, 5 Done, 6 value
        assert not head.weight.grad[DONE].any() and not head.bias.grad[DONE].any()
        assert head.weight.grad[:DONE].any()
        raw = torch.randn(4, 6, generator=torch.Generator().manual_seed(1))
        shifted = raw.clone()
        shifted[:, :DONE] += torch.randn(4, DONE, generator=torch.Generator().manual_seed(2))
        p_done = torch.softmax(pol._logits(raw), -1)[:, DONE]
        assert torch.allclose(p_done, torch.sigmoid(raw[:, DONE]), atol=1e-6)  # P(Done) = sigmoid(Done's output)
        assert torch.allclose(torch.softmax(pol._logits(shifted), -1)[:, DONE], p_done, atol=1e-6)


def test_a2c_loss_with_zero_advantage_leaves_p_done_alone():
    """With every advantage zero (a perfect critic on a zero reward), the whole loss gives the
    hierarchical Done head no gradient: nothing but the advantage moves P(Done). (Before
    2026-12-16 the Bernoulli entropy pushed it towards 0.5 here.)"""
    pol = HierarchicalPolicy(num_options=3, goal="image", generator=torch.Generator().manual_seed(0))
    r = _rollout_terms(pol)
    r.reward = torch.zeros_like(r.reward)
    r.value = r.value * 0.0  # keeps the graph; V = 0 = every return
    r.bootstrap_value = torch.zeros_like(r.bootstrap_value)
    loss, _ = a2c_loss(r, A2CConfig(), num_options=3)
    loss.backward()
    heads = pol.phi.heads  # rows 0..K-1 options, K Done, K+1 value
    assert not heads.weight.grad[3].any() and not heads.bias.grad[3].any()
    assert heads.weight.grad[:3].any()  # the option entropy still trains the option logits


@pytest.mark.parametrize("cls", [HierarchicalPolicy, FlatLSTMPolicy])
def test_previous_action_is_an_input_and_zero_at_episode_starts(cls):
    pol = cls(goal="vector", goal_dim=8, generator=torch.Generator().manual_seed(0))
    B = 6
    obs = _features_obs(B)
    gen = torch.Generator().manual_seed(0)
    first, cont = torch.ones(B, dtype=torch.bool), torch.zeros(B, dtype=torch.bool)
    step, state = pol.act_step(obs, pol.initial_state(B), first, gen)
    assert torch.equal(state.prev_action, step.action)  # the state carries the action just taken
    assert torch.equal(state.detach().prev_action, step.action)  # and keeps it across a rollout boundary
    a, b = copy.copy(state.detach()), copy.copy(state.detach())
    a.prev_action = torch.zeros(B, dtype=torch.int64)
    b.prev_action = torch.full((B,), DONE, dtype=torch.int64)
    # Mid-episode the previous action changes what the policy computes ...
    va, vb = pol.value(obs, a, cont), pol.value(obs, b, cont)
    assert (va - vb).abs().min() > 1e-6
    # ... at an episode's first step it is not seen (the one-hot is all zeros).
    assert torch.equal(pol.value(obs, a, first), pol.value(obs, b, first))
    assert torch.equal(prev_action_onehot(torch.tensor([2, 5]), torch.tensor([False, True])),
                       torch.tensor([[0.0, 0, 1, 0, 0, 0], [0, 0, 0, 0, 0, 0]]))


@pytest.mark.parametrize("cls", [HierarchicalPolicy, FlatLSTMPolicy])
def test_initial_policy_depends_on_the_goal_as_much_as_on_the_view(cls):
    """With the word vectors (unit norm, 384-d) as goals, the fresh policy's LSTM state varies
    across the 18 goals (one view) about as much as across 18 views (one goal): the goal path
    is normalised to the observation stream's scale and gates it. Before 2026-12-16 the ratio
    was about 0.13."""
    from ultra_lite.envs.scene_cache import word_vectors

    vectors = torch.as_tensor(word_vectors()[0])
    n, g = len(vectors), torch.Generator().manual_seed(0)
    x = torch.rand(n, FEATURE_DIM, generator=g) * (torch.rand(n, FEATURE_DIM, generator=g) < 0.5)
    first = torch.ones(n, dtype=torch.bool)
    ratios = []
    for seed in range(3):
        pol = cls(goal="vector", goal_dim=vectors.shape[1], generator=torch.Generator().manual_seed(seed))

        def hidden(view, goal, pol=pol):
            return pol.act_step({"features": view, "goal_vector": goal}, pol.initial_state(n), first,
                                torch.Generator().manual_seed(0))[1].h

        with torch.no_grad():
            across_goals = hidden(x[:1].expand(n, -1), vectors).std(0).mean()
            across_views = hidden(x, vectors[:1].expand(n, -1)).std(0).mean()
        ratios.append(float(across_goals / across_views))
    assert min(ratios) > 0.5, ratios


def test_flat_sampler_draws_the_softmax_of_its_logits():
    """The flat policy draws Done with probability sigmoid(Done's output), else a Gumbel-max move:
    the same distribution as the six-way softmax of its centred logits (what ``step_terms`` scores)."""
    pol = FlatLSTMPolicy(goal="vector", goal_dim=8, generator=torch.Generator().manual_seed(0))
    raw = torch.tensor([0.3, -1.0, 1.2, 0.0, -0.4, -1.5])
    with torch.no_grad():
        pol.theta["heads"].weight.zero_()
        pol.theta["heads"].bias[:DONE + 1] = raw
    B = 40000
    obs = {"features": torch.zeros(B, FEATURE_DIM), "goal_vector": torch.zeros(B, 8)}
    step, _ = pol.act_step(obs, pol.initial_state(B), torch.ones(B, dtype=torch.bool), torch.Generator().manual_seed(1))
    freq = torch.bincount(step.action, minlength=DONE + 1).float() / B
    expected = torch.softmax(pol._logits(raw), -1)
    assert torch.allclose(freq, expected, atol=0.01), (freq, expected)
    assert abs(float(expected[DONE]) - float(torch.sigmoid(raw[DONE]))) < 1e-6
