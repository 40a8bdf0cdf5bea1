"""The shared hierarchical policy of Section 3.4: a master policy φ and K sub-policies θ_1..θ_K.

Who owns which parameters
-------------------------
* **θ (shared, meta-learned, frozen at meta-test)** = ``policy.theta`` (an ``nn.ModuleDict``
  with ``encoder`` and ``subpolicies``).

  - ``perception="features"`` (the default): θ is the K sub-policy heads alone. ``encoder`` is
    :class:`~ultra_lite.agents.core.FrozenFeatures`, the frozen pretrained encoder's per-pose
    features as the env gives them, with no parameters. There is no shared trainable projection
    of the features: each head's own first layer is its projection (the sub-policies' ``w1``,
    the master's ``obs_net``, a Linear + ReLU to 64 in φ, and its goal embedding). A projection in θ would be a second,
    learned trunk that Reptile moves and every fresh master has to read through (the frozen
    encoder is there to replace such a trunk); a projection in φ would have to be re-learned by
    every fresh master in its few warm-up updates. So Reptile moves the skills only, and the
    master reads the features directly.
  - ``perception="pixels"``: ``encoder`` is the convolutional encoder, learned from the 64x64
    image, and belongs to θ: the paper re-initialises φ for every task, and a master that had to
    learn its own conv encoder in a warm-up of a few rollouts could not see anything. Reptile
    moves the trunk and the heads together (the "learned from pixels" ablation).
* **φ (task-specific, re-initialised per task, new at meta-test)** = ``policy.phi``, a
  :class:`MasterPolicy`: the goal embedding and gate (goal image's features in meta-training,
  word vector in meta-testing; :class:`~ultra_lite.agents.core.GoalEmbedding`), an LSTM over
  [projected observation features ⊙ goal gate, goal embedding, one-hot of the previous action],
  and three heads: the option head (which sub-policy, every N steps), the Done head, and the
  critic V(s_t, g).

Who issues Done (the paper is silent)
-------------------------------------
Sub-policies cannot see the goal, so they cannot know when to stop: they act over the five
movement actions only. **The master issues Done**, through a Bernoulli "Done head" that it
evaluates at *every* primitive step (not only at option boundaries): when it fires, the agent
sends ``Done`` instead of the sub-policy's move and the episode ends (SAVN's semantics). A Done
that could only come at option boundaries would make the image-goal task (stop at an exact pose)
unreachable whenever the path length is not a multiple of N. The head's initial probability is
``done_prior`` (default 1/6, what a uniform flat policy over the six actions gives Done), so the
hierarchical and the flat agents start equally eager to stop. Options still run exactly N
primitive steps unless the episode ends (by Done or the cap).

**A Done that starts at the goal (image goals; ``done_init="goal_match"``, Algorithm 1's
default).** A master with the prior's P(Done) = 1/6 at every step ends an episode after 5.5
steps on average, whatever the task: in Algorithm 1, where φ is new for every task and has only
W = 4 warm-up updates, every target 5 or more actions away then had a success rate of zero, and θ
learnt to turn or look in place (tasks at the start position were 87-99 % of the successes).
The paper does not say how its fresh masters stop; this kit starts an image-goal master's Done
head at a steep function of the goal match it reads anyway, logit = 500 · (cos(x, g) − 0.995)
(:data:`GOAL_MATCH_GAIN`, :data:`GOAL_MATCH_AT`): near 0 away from the goal, 0.92 at it. The
weights stay trainable (the master may learn better). A word-vector master (meta-testing) has no
goal image to match and starts at the prior.

**No entropy bonus on the Done head** (since commit e096233). A Bernoulli's entropy peaks at
P(Done) = 0.5, and its gradient acts like adding ``c_ent · ln((1 − p)/p)`` to Done's advantage at
every step (+0.016 at p = 1/6, +0.039 at p = 0.02 with c_ent = 0.01: 1.6–4x the step cost), a
standing push to stop that collapsed training episodes to 2–5 steps. The joint entropy of the
six actions (P(Done) = p, P(move k) = (1 − p)·π_o(k)) would not remove it: its gradient in p is
``ln((1 − p)/p) − H(π_o)``, zero at p = 1/(1 + e^{H(π_o)}), which *rises* as the sub-policies
grow sure of their moves (p* = 0.38 at H(π_o) = 0.5 nats). So the per-step entropy term is the
sub-policy's move entropy alone, and P(Done) moves only with the advantage.

The master's LSTM reads every frame (so its Done head and critic are per step), but it picks a
new option only at episode starts and every N steps.

Shapes (B envs)
---------------
=========================  =====================  ==============================================
``obs["features"]``        (B, FEATURE_DIM) float  the view's frozen features (``perception="features"``)
``obs["goal_features"]``   (B, FEATURE_DIM) float  image goal's features (``goal="image"``)
``obs["rgb"]``             (B, H, W, 3) uint8      egocentric view (``perception="pixels"``)
``obs["goal_rgb"]``        (B, H, W, 3) uint8      image goal (``goal="image"``, pixels)
``obs["goal_vector"]``     (B, D) float32          word-vector goal (``goal="vector"``)
``first``                  (B,) bool               this obs starts an episode (resets φ's LSTM)
``SubPolicies(x)``         (B, K, 5) logits        every sub-policy's move logits (θ_1..θ_K)
``PolicyOutput.*``         (B,)                    see :class:`~ultra_lite.agents.core.PolicyOutput`
=========================  =====================  ==============================================
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass, field

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from ultra_lite.agents.core import (
    DONE,
    NUM_MOVES,
    GoalEmbedding,
    ObsProjection,
    PolicyOutput,
    StepInputs,
    bernoulli_kl,
    bernoulli_logp_entropy,
    categorical_logp_entropy,
    default_init_,
    lstm_sequence,
    make_perception,
    obs_array,
    prev_action_onehot,
    stack_inputs,
)
from ultra_lite.world.lattice import NUM_ACTIONS

NUM_OPTIONS = 7
"""K, the sub-policies of the hierarchical policy: the paper's default (Figure 5 sweeps 4..10).
Every default K of the kit is this one (``algos.ultra.MetaTrainConfig.num_options``, the baselines',
the method registry's)."""
OPTION_LEN = 4
"""N, primitive steps per option (``algos.ultra.MetaTrainConfig.option_len``: why 4)."""

MASTER_OBS_EMBED = 64
"""Width of the master's projection of the frozen features (``MasterPolicy(obs_embed=...)``)."""

DONE_INITS = ("prior", "goal_match")
"""How a master's Done head starts (``MasterPolicy(done_init=...)``): ``"prior"``, P(Done) =
``done_prior`` at every step; ``"goal_match"`` (image goals), P(Done) a steep function of the goal
match cos(x, g): :data:`GOAL_MATCH_GAIN` · (cos − :data:`GOAL_MATCH_AT`)."""
GOAL_MATCH_GAIN = 500.0
"""Slope of the goal-match Done logit in cos(x, g): the logit moves by 5 per 0.01 of cosine."""
GOAL_MATCH_AT = 0.995
"""The cosine at which a goal-match Done head starts at P(Done) = 0.5: at the goal itself
(cos = 1) P(Done) = 0.92, at cos = 0.99 it is 0.08, at cos = 0.98 it is 0.0006."""


@dataclass
class HierStep(StepInputs):
    """What :meth:`HierarchicalPolicy.act_step` keeps of one step (every field ``(B,)``): the
    choices, drawn without graph, and (:class:`~ultra_lite.agents.core.StepInputs`) the inputs
    and recurrent state they were drawn from, so that :meth:`HierarchicalPolicy.step_terms` can
    recompute the logits of a whole rollout with graph."""

    action: torch.Tensor
    option: torch.Tensor
    decision: torch.Tensor
    sub_acted: torch.Tensor
    """bool: no Done, so the sub-policy's ``move`` was sent."""
    move: torch.Tensor
    """int64: the move the sub-policy in control drew (0..4), sent where ``sub_acted``."""
    sub_x: torch.Tensor | None = None
    """What the sub-policies read when it is not ``x`` (:meth:`HierarchicalPolicy.subpolicy_input`)."""

    def output(self, terms: dict) -> PolicyOutput:
        """The :class:`PolicyOutput` of this one step from :meth:`HierarchicalPolicy.step_terms` ``([self])``."""
        return PolicyOutput(action=self.action, **{k: v[0] for k, v in terms.items()})


@dataclass
class GoalCache:
    """Goal features of the last goal seen, reused while the goal does not change (all B envs of
    a meta-training task share one goal image: it is encoded once per rollout, not B·T times)."""

    key: np.ndarray | None = None
    features: torch.Tensor | None = None


def encode_goal(encoder: nn.Module, goal: np.ndarray, cache: GoalCache) -> torch.Tensor:
    """The goal observation (``encoder.goal_key``: ``(B, H, W, 3) uint8`` goal images, or their
    ``(B, FEATURE_DIM)`` frozen features) -> ``(B, F)`` features, from ``cache`` when unchanged.
    Frozen features need no encoding and are returned as they are."""
    if encoder.perception == "features":
        return encoder.encode(goal)
    if cache.key is not None and cache.key.shape == goal.shape and np.array_equal(cache.key, goal):
        return cache.features
    if (goal == goal[:1]).all():
        feats = encoder.encode(goal[:1]).expand(len(goal), -1)
    else:
        feats = encoder.encode(goal)
    cache.key, cache.features = goal.copy(), feats
    return feats


def observe(encoder: nn.Module, goal: str, obs: dict, goal_cache: GoalCache, ctx) -> tuple[torch.Tensor, torch.Tensor]:
    """The observation's and the goal's features ``(B, F)``, ``(B, goal_dim)`` for either policy
    (hierarchical and flat): the view through ``encoder``, and the goal image's features
    (:func:`encode_goal`, through ``goal_cache``) or the word vector, all within ``ctx`` (no graph
    when θ is frozen)."""
    with ctx:
        x = encoder.encode(obs_array(obs, encoder.obs_key))
        if goal == "image":
            g = encode_goal(encoder, obs_array(obs, encoder.goal_key), goal_cache)
        else:
            g = torch.as_tensor(obs["goal_vector"], dtype=torch.float32)
    return x, g


@dataclass
class HierState:
    """Recurrent state of the hierarchical policy for B envs."""

    h: torch.Tensor
    """(B, H) master LSTM hidden."""
    c: torch.Tensor
    """(B, H) master LSTM cell."""
    option: torch.Tensor
    """(B,) int64 the option in control."""
    steps_in_option: torch.Tensor
    """(B,) int64 primitive steps the current option has run."""
    prev_action: torch.Tensor
    """(B,) int64 the primitive action sent at the previous step (read only where the step is not
    an episode's first)."""
    goal_cache: GoalCache = field(default_factory=GoalCache)

    def detach(self) -> HierState:
        """Cut the graph at a rollout boundary (truncated BPTT); the goal cache is dropped."""
        return HierState(self.h.detach(), self.c.detach(), self.option, self.steps_in_option, self.prev_action)


class SubPolicies(nn.Module):
    """K two-layer heads over the observation features θ_1..θ_K (hidden layer H each).

    ``init_gain`` scales the output layers' initial weights. It is 1, not the usual 0.01 of policy
    heads: with near-uniform heads all K sub-policies would start identical and the master's
    choice would not matter until θ had differentiated them; distinct random skills give the
    first masters something to choose between.

    The K first layers are stored side by side as one ``(F, K·H)`` matrix (one matmul for all
    heads), the second layers as ``(K, H, 5)`` (one batched matmul). ``forward(x) (B, F) -> (B, K, 5)``
    gives every head's move logits; ``selected(x, option)`` the heads in control ``(B, 5)``.
    """

    def __init__(self, num_options: int, feature_dim: int, hidden: int = 64, num_actions: int = NUM_MOVES,
                 init_gain: float = 1.0):
        super().__init__()
        self.num_options, self.hidden, self.num_actions = num_options, hidden, num_actions
        self.init_gain = init_gain
        self.w1 = nn.Parameter(torch.empty(feature_dim, num_options * hidden))
        self.b1 = nn.Parameter(torch.empty(num_options * hidden))
        self.w2 = nn.Parameter(torch.empty(num_options, hidden, num_actions))
        self.b2 = nn.Parameter(torch.empty(num_options, num_actions))

    def reset_parameters(self, generator: torch.Generator) -> None:
        H = self.hidden
        for k in range(self.num_options):
            nn.init.orthogonal_(self.w1.data[:, k * H:(k + 1) * H].T, gain=math.sqrt(2), generator=generator)
            nn.init.orthogonal_(self.w2.data[k].T, gain=self.init_gain, generator=generator)
        nn.init.zeros_(self.b1)
        nn.init.zeros_(self.b2)

    def _hidden(self, x: torch.Tensor) -> torch.Tensor:
        return F.relu(torch.addmm(self.b1, x, self.w1)).view(x.shape[0], self.num_options, self.hidden)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        # The K second layers as one batched matmul over the heads: (K, B, H) @ (K, H, 5).
        return torch.bmm(self._hidden(x).transpose(0, 1), self.w2).transpose(0, 1) + self.b2

    def selected(self, x: torch.Tensor, option: torch.Tensor) -> torch.Tensor:
        """Logits of sub-policy ``option[b]`` for each row: ``(B, F), (B,) -> (B, 5)``. All K
        heads are evaluated (two matmuls) and the rows' heads gathered: on one CPU thread that is
        cheaper, forward and backward, than gathering each row's weights."""
        index = option.view(-1, 1, 1).expand(-1, 1, self.num_actions)
        return self.forward(x).gather(1, index).squeeze(1)

    def selected_grouped(self, x: torch.Tensor, option: torch.Tensor) -> torch.Tensor:
        """:meth:`selected`, evaluating each row's own head only: the rows are grouped by option
        into a zero-padded ``(K, M, F)`` batch (M the largest group) and pass the K heads as two
        batched matmuls. On a rollout's T·B rows this is a seventh of the arithmetic of all K
        heads, forward and backward (``step_terms``); on one step's B rows the bookkeeping costs
        more than it saves."""
        N, K, H = x.shape[0], self.num_options, self.hidden
        counts = torch.bincount(option, minlength=K)
        M = int(counts.max())
        order = torch.argsort(option, stable=True)
        grouped = option[order]
        slot = grouped * M + torch.arange(N) - (torch.cumsum(counts, 0) - counts)[grouped]
        rows = torch.full((K * M,), N, dtype=torch.int64).index_put_((slot,), order)  # N: the zero row
        xs = torch.cat([x, x.new_zeros(1, x.shape[1])])[rows].view(K, M, -1)
        hidden = F.relu(torch.baddbmm(self.b1.view(K, 1, H), xs, self.w1.view(-1, K, H).transpose(0, 1)))
        logits = torch.baddbmm(self.b2.view(K, 1, -1), hidden, self.w2).view(K * M, -1)
        return logits[torch.empty_like(order).index_put_((order,), slot)]


class MasterPolicy(nn.Module):
    """φ: goal embedding and gate, an LSTM over [features ⊙ gate, goal embedding, previous
    action], option/Done/value heads.

    ``goal="image"``: the goal is the features g of the goal image (the frozen features of the goal
    pose, or the conv encoder's), embedded together with x ⊙ g (a cheap "does what I see match the
    goal" signal); ``goal="vector"``: a word vector. :class:`~ultra_lite.agents.core.GoalEmbedding`
    normalises the embedding to the observation stream's scale and gates that stream by the goal.

    ``obs_embed``: the width of φ's own projection ``ReLU(LayerNorm(W x))`` of the observation
    features before the LSTM (:class:`~ultra_lite.agents.core.ObsProjection`; None: the LSTM reads
    the features as they are). The hierarchical policy uses 64 on the frozen features: φ's first
    layer is then its projection of them (module docstring), and the LSTM, whose input weights
    are most of an update's arithmetic, reads 64 + ``goal_embed`` + 6 inputs instead of 256 +
    ``goal_embed`` + 6. The goal match (x ⊙ g and cos(x, g)) is always taken on the features
    themselves, where it is exact.

    ``done_init``: ``"prior"`` (P(Done) = ``done_prior`` at every step) or ``"goal_match"`` (image
    goals: the Done logit starts as 500 · (cos(x, g) − 0.995); module docstring). A vector-goal
    master always starts at the prior.
    """

    def __init__(self, num_options: int, feature_dim: int, goal: str = "image", goal_dim: int | None = None,
                 hidden: int = 128, goal_embed: int = 64, done_prior: float = 1 / NUM_ACTIONS,
                 obs_embed: int | None = None, done_init: str = "prior"):
        super().__init__()
        if done_init not in DONE_INITS:
            raise ValueError(f"done_init={done_init!r}: expected one of {', '.join(DONE_INITS)}")
        if goal not in ("image", "vector"):
            raise ValueError(f"goal={goal!r}: expected 'image' or 'vector'")
        if goal == "vector" and not goal_dim:
            raise ValueError("goal='vector' needs goal_dim (the word vectors' dimension)")
        if not 0.0 < done_prior < 1.0:
            raise ValueError(f"done_prior={done_prior}: must lie in (0, 1)")
        self.goal, self.done_prior, self.num_options = goal, done_prior, num_options
        # A word-vector goal has no image to match: its master starts at the prior (module docstring).
        self.done_init = done_init if goal == "image" else "prior"
        self.goal_dim = feature_dim if goal == "image" else int(goal_dim)
        self.goal_net = GoalEmbedding(feature_dim, goal, goal_dim, goal_embed, gate_dim=obs_embed or feature_dim)
        self.obs_net = ObsProjection(feature_dim, obs_embed) if obs_embed else None
        self.lstm = nn.LSTMCell((obs_embed or feature_dim) + goal_embed + NUM_ACTIONS, hidden)
        # The three heads as one layer (one matmul a step): rows 0..K-1 the option logits, row K
        # the Done logit, row K+1 the value. Image goals: they also read cos(x, g), which is
        # exactly 1 when the view is the goal image; a fresh master can learn "stop on a match"
        # in a few updates.
        extra = 1 if goal == "image" else 0
        self.heads = nn.Linear(hidden + extra, num_options + 2)
        self.hidden = hidden

    def reset_parameters(self, generator: torch.Generator) -> None:
        default_init_(self, generator)
        K, w = self.num_options, self.heads.weight.data
        nn.init.orthogonal_(w[:K], gain=0.01, generator=generator)  # options: near uniform
        nn.init.orthogonal_(w[K:K + 1], gain=0.01, generator=generator)  # Done: P(Done) = done_prior
        nn.init.orthogonal_(w[K + 1:], gain=1.0, generator=generator)  # value
        nn.init.zeros_(self.heads.bias)
        self.heads.bias.data[K] = math.log(self.done_prior / (1 - self.done_prior))
        if self.done_init == "goal_match":  # the last input column is cos(x, g) (_heads)
            w[K, -1] = GOAL_MATCH_GAIN
            self.heads.bias.data[K] = -GOAL_MATCH_GAIN * GOAL_MATCH_AT

    def embed_goal(self, x: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
        """``x (B, F)`` features, ``goal (B, goal_dim)`` -> the goal embedding ``(B, goal_embed)``."""
        return self.goal_net(x, goal)[0]

    def forward(self, x, goal, hc, prev_action: torch.Tensor | None = None):
        """One step: ``x (B, F)``, ``goal (B, goal_dim)``, ``hc`` = (h, c) ``(B, H)`` each,
        ``prev_action (B, 6)`` the previous action's one-hot (``agents.core.prev_action_onehot``;
        None: zeros, an episode's first step) -> option logits ``(B, K)``, Done logit ``(B,)``,
        value ``(B,)``, new (h, c)."""
        if prev_action is None:
            prev_action = torch.zeros(x.shape[0], NUM_ACTIONS)
        h, c = self.lstm(self._lstm_input(x, goal, prev_action), hc)
        out, K = self._heads(h, x, goal), self.num_options
        return out[:, :K], out[:, K], out[:, K + 1], (h, c)

    def _lstm_input(self, x, goal, prev_action):
        """[projected features ⊙ gate, goal embedding, previous action's one-hot] of any rows."""
        seen = self.obs_net(x) if self.obs_net is not None else x
        embedding, gate = self.goal_net(x, goal)
        return torch.cat([seen * gate, embedding, prev_action], dim=-1)

    def _heads(self, h, x, goal):
        """The three heads on the LSTM's ``h`` (and, for image goals, cos(x, g)) of any rows."""
        z = torch.cat([h, F.cosine_similarity(x, goal, dim=-1).unsqueeze(-1)], dim=-1) if self.goal == "image" else h
        return self.heads(z)

    def sequence(self, x, goal, h, c, first, prev_action):
        """:meth:`forward` over a rollout's T consecutive steps at once: ``x (T, B, F)``, ``goal
        (T, B, goal_dim)``, ``h, c (B, H)`` the state entering the first step, ``first (T, B)``
        bool (reset the state before the step), ``prev_action (T, B)`` int64 each step's previous
        action -> option logits ``(T, B, K)``, Done logit ``(T, B)``, value ``(T, B)``. Everything
        but the LSTM's recurrence acts on all T·B rows at once (``agents.core.lstm_sequence``)."""
        T, B = first.shape
        X, G = x.reshape(T * B, -1), goal.reshape(T * B, -1)
        inputs = self._lstm_input(X, G, prev_action_onehot(prev_action.reshape(-1), first.reshape(-1)))
        hs = lstm_sequence(self.lstm, inputs.view(T, B, -1), h, c, first).view(T * B, -1)
        options, done, value = self._heads(hs, X, G).view(T, B, -1).split([self.num_options, 1, 1], dim=-1)
        return options, done.squeeze(-1), value.squeeze(-1)


class HierarchicalPolicy(nn.Module):
    """Master φ + K sub-policies θ (module docstring: parameter ownership and Done).

    ``perception``: ``"features"`` (the frozen pretrained features, ``obs["features"]``) or
    ``"pixels"`` (a conv encoder of ``height x width`` images to ``feature_dim``, part of θ).
    ``train_shared=False`` runs θ under ``torch.no_grad()`` (warm-up period, meta-testing): no
    gradient reaches θ (with pixels the encoder's backward pass is skipped, about 3x cheaper).
    """

    def __init__(self, num_options: int = NUM_OPTIONS, option_len: int = OPTION_LEN, goal: str = "image",
                 goal_dim: int | None = None,
                 height: int = 64, width: int = 64, feature_dim: int = 256, master_hidden: int = 128,
                 sub_hidden: int = 64, done_prior: float = 1 / NUM_ACTIONS, sub_init_gain: float = 1.0,
                 generator: torch.Generator | None = None, perception: str = "features", done_init: str = "prior"):
        super().__init__()
        if option_len < 1:
            raise ValueError(f"option_len={option_len}: an option runs at least one step")
        self.num_options, self.option_len = num_options, option_len
        self.init_args = dict(num_options=num_options, option_len=option_len, goal=goal, goal_dim=goal_dim,
                              height=height, width=width, feature_dim=feature_dim, master_hidden=master_hidden,
                              sub_hidden=sub_hidden, done_prior=done_prior, sub_init_gain=sub_init_gain,
                              perception=perception, done_init=done_init)
        """Every constructor argument but the generator (``agents.policies.policy_spec``)."""
        encoder = make_perception(perception, height, width, feature_dim)
        # φ's own projection of the frozen features (MasterPolicy: obs_embed); none on pixels,
        # whose conv encoder (in θ) already is a learned projection.
        obs_embed = MASTER_OBS_EMBED if encoder.perception == "features" else None
        self.master_kwargs = dict(hidden=master_hidden, done_prior=done_prior, obs_embed=obs_embed, done_init=done_init)
        self.perception = encoder.perception
        self.theta = nn.ModuleDict({
            "encoder": encoder,
            "subpolicies": SubPolicies(num_options, encoder.feature_dim, sub_hidden, init_gain=sub_init_gain),
        })
        self.phi = MasterPolicy(num_options, encoder.feature_dim, goal, goal_dim, **self.master_kwargs)
        self.train_shared = True
        generator = generator if generator is not None else torch.Generator().manual_seed(0)
        self.theta["encoder"].reset_parameters(generator)
        self.theta["subpolicies"].reset_parameters(generator)
        self.phi.reset_parameters(generator)

    # ---------------------------------------------------------------- parameter groups
    def shared_parameters(self) -> list[nn.Parameter]:
        """θ: the sub-policies (and, with ``perception="pixels"``, the conv encoder)."""
        return list(self.theta.parameters())

    def master_parameters(self) -> list[nn.Parameter]:
        """φ: the master."""
        return list(self.phi.parameters())

    def reset_master(self, generator: torch.Generator, goal: str | None = None, goal_dim: int | None = None) -> None:
        """Re-initialise φ from ``generator`` (Algorithm 1: a fresh master for every task); with
        ``goal``/``goal_dim`` a new master for another goal type (meta-testing's word vectors)."""
        if goal is not None:
            self.phi = MasterPolicy(self.num_options, self.theta["encoder"].feature_dim, goal, goal_dim,
                                    **self.master_kwargs)
        self.phi.reset_parameters(generator)

    @property
    def goal(self) -> str:
        return self.phi.goal

    # ---------------------------------------------------------------- acting
    def initial_state(self, batch_size: int) -> HierState:
        z = torch.zeros(batch_size, self.phi.hidden)
        zi = torch.zeros(batch_size, dtype=torch.int64)
        return HierState(z, z.clone(), zi, zi.clone(), zi.clone())

    def _shared_ctx(self):
        return contextlib.nullcontext() if self.train_shared else torch.no_grad()

    def _features(self, obs: dict, state: HierState):
        return observe(self.theta["encoder"], self.phi.goal, obs, state.goal_cache, self._shared_ctx())

    def _master(self, x, g, state: HierState, first: torch.Tensor):
        keep = (~first).float().unsqueeze(-1)
        return self.phi(x, g, (state.h * keep, state.c * keep), prev_action_onehot(state.prev_action, first))

    def subpolicy_input(self, obs: dict, x: torch.Tensor) -> torch.Tensor:
        """What the sub-policies read at a step: the features ``x``. A subclass may give them other
        inputs from ``obs`` (``agents.skills.HandwrittenSkillsPolicy``: the env's true state)."""
        return x

    def act_step(self, obs: dict, state: HierState, first: torch.Tensor, generator: torch.Generator):
        """One primitive step for B envs -> (:class:`HierStep`, new :class:`HierState`): the
        sampled choices, drawn without graph, and what they were drawn from. The logits,
        log-probabilities and entropies are left to :meth:`step_terms`, which recomputes a whole
        rollout's at once with graph (``algos.a2c.collect_rollout``): the same numbers as a
        per-step pass, but the batched arithmetic and its one backward pass cost less than T small
        graphs' on one CPU thread (``docs/tuning.md``, "Throughput on the frozen features")."""
        x, g = self._features(obs, state)
        K = self.num_options
        with torch.no_grad():
            opt_logits, done_logit, _, (h, c) = self._master(x, g, state, first)
            # One uniform draw per choice: Gumbel-max for the option (K) and the move (5), and
            # u < P(Done) for the master's Done head.
            u = torch.rand(x.shape[0], K + NUM_MOVES + 1, generator=generator)
            gumbel = u[:, :-1].clamp(1e-10, 1.0).log_().neg_().log_().neg_()
            # The master picks an option at episode starts and every N steps (MLSH's fixed-length options).
            decision = first | (state.steps_in_option >= self.option_len)
            option = torch.where(decision, (opt_logits + gumbel[:, :K]).argmax(-1), state.option)
            # The master's Done head, every step (module docstring: who issues Done).
            done = u[:, -1] < torch.sigmoid(done_logit)
            # The sub-policy in control picks a move; it is sent unless the master said Done.
            sub_x = self.subpolicy_input(obs, x)
            logits = self.theta["subpolicies"].selected(sub_x, option)  # (B, 5)
            move = (logits + gumbel[:, K:]).argmax(-1)
            action = torch.where(done, DONE, move)
            steps = torch.where(decision, 1, state.steps_in_option + 1)
        step = HierStep(action=action, option=option, decision=decision, sub_acted=~done, move=move, x=x, goal=g,
                        first=first, h_in=state.h, c_in=state.c, prev_action=state.prev_action,
                        sub_x=None if sub_x is x else sub_x)
        return step, HierState(h, c, option, steps, action, state.goal_cache)

    def step_terms(self, steps: list) -> dict:
        """The :class:`PolicyOutput` fields of a rollout's :class:`HierStep` s (T consecutive
        steps), stacked ``(T, B)`` with graph: the master's and the sub-policies' logits recomputed
        from the steps' inputs and the recurrent state that entered the first step
        (:meth:`MasterPolicy.sequence`), then the log-probabilities of the option (at decisions),
        the Done head and the move (where a sub-policy acted); entropies of the option (at
        decisions) and of the sub-policy's moves (every step; none of the Done head: module
        docstring); the value, and Done's KL to its prior."""
        T = len(steps)
        x, goal, first, prev = stack_inputs(steps)
        option = torch.stack([s.option for s in steps])
        decision = torch.stack([s.decision for s in steps])
        sub_acted = torch.stack([s.sub_acted for s in steps])
        opt_logits, done_logit, value = self.phi.sequence(x, goal, steps[0].h_in, steps[0].c_in, first, prev)
        sub_x = x if steps[0].sub_x is None else torch.stack([s.sub_x for s in steps])
        with self._shared_ctx():
            move_logits = self.theta["subpolicies"].selected_grouped(sub_x.reshape(T * x.shape[1], -1),
                                                                     option.reshape(-1))
        logp_opt, ent_opt = categorical_logp_entropy(opt_logits, option)
        logp_done, _ = bernoulli_logp_entropy(done_logit, ~sub_acted)
        logp_move, ent_move = categorical_logp_entropy(move_logits.view(T, -1, NUM_MOVES),
                                                       torch.stack([s.move for s in steps]))
        zero = torch.zeros_like(value)
        logp_sub = torch.where(sub_acted, logp_move, zero)
        return {
            "value": value, "logp_step": logp_done + logp_sub,
            "entropy_step": ent_move,
            "logp_option": torch.where(decision, logp_opt, zero), "entropy_option": torch.where(decision, ent_opt, zero),
            "option": option, "decision": decision, "sub_acted": sub_acted, "logp_sub": logp_sub,
            "done_kl": bernoulli_kl(torch.sigmoid(done_logit), self.phi.done_prior),
        }

    def act(self, obs: dict, state: HierState, first: torch.Tensor, generator: torch.Generator):
        """One primitive step for B envs -> (:class:`PolicyOutput`, new :class:`HierState`)."""
        step, state = self.act_step(obs, state, first, generator)
        return step.output(self.step_terms([step])), state

    @torch.no_grad()
    def value(self, obs: dict, state: HierState, first: torch.Tensor) -> torch.Tensor:
        """V(s, g) ``(B,)`` without advancing the state (the bootstrap value at a rollout's end)."""
        x, g = self._features(obs, state)
        return self._master(x, g, state, first)[2]
