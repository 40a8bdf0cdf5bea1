"""A flat LSTM actor-critic of about the hierarchical policy's size (~0.3M parameters on frozen
features, ~0.6M with the pixel encoder): the
A3C-from-scratch baseline and the "ULTRA − hierarchical policy" ablation.

Parameter groups, so that the same algorithms apply: ``theta`` = encoder + observation projection
+ LSTM + heads (all that can carry over between goal types; with ``perception="features"`` the
encoder is the frozen features, without parameters, as in ``agents.hierarchical``), ``phi`` = the
goal embedding and its gate (:class:`~ultra_lite.agents.core.GoalEmbedding`; it must be replaced
when the goal changes from an image to a word vector). In the ablation, Reptile moves ``theta``.

The LSTM reads [projected features ⊙ goal gate, goal embedding, one-hot of the previous action]
(the previous action: zeros at an episode's first step; SAVN feeds the last action's
probabilities). The policy is one softmax over the six actions, Done included; its per-step
entropy term is the entropy of the five moves given no Done (``agents.core.move_entropy``), so
that the entropy bonus does not pull P(Done) towards 1/6 (``algos.a2c``, "Entropy").

Done on a goal match (``done_init="goal_match"``, image goals; as the hierarchical master's,
``agents.hierarchical``, "A Done that starts at the goal"): a term of φ's own,
:class:`GoalMatchDone`, adds ``gain · cos(x, g) + offset`` to Done's output, starting at
500 · (cos − 0.995) in all with θ's Done bias at the prior (so that a policy met with a word vector,
which has no such term, starts at the prior again).

``act`` has the same interface and :class:`~ultra_lite.agents.core.PolicyOutput` as the
hierarchical policy, with ``option = -1``, ``decision = False`` and ``sub_acted = False``.
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass, field

import torch
from torch import nn
from torch.nn import functional as F

from ultra_lite.agents.core import (
    DONE,
    GoalEmbedding,
    ObsProjection,
    PolicyOutput,
    StepInputs,
    bernoulli_kl,
    categorical_logp_entropy,
    default_init_,
    lstm_sequence,
    make_perception,
    move_entropy,
    prev_action_onehot,
    stack_inputs,
)
from ultra_lite.agents.hierarchical import (
    DONE_INITS,
    GOAL_MATCH_AT,
    GOAL_MATCH_GAIN,
    MASTER_OBS_EMBED,
    GoalCache,
    observe,
)
from ultra_lite.world.lattice import NUM_ACTIONS

__all__ = ["FlatLSTMPolicy", "FlatState", "FlatStep", "GoalEmbedding"]


@dataclass
class FlatState:
    h: torch.Tensor
    """(B, H) LSTM hidden."""
    c: torch.Tensor
    """(B, H) LSTM cell."""
    prev_action: torch.Tensor
    """(B,) int64 the action taken at the previous step (read only where the step is not an
    episode's first)."""
    goal_cache: GoalCache = field(default_factory=GoalCache)

    def detach(self) -> FlatState:
        return FlatState(self.h.detach(), self.c.detach(), self.prev_action)


@dataclass
class FlatStep(StepInputs):
    """What :meth:`FlatLSTMPolicy.act_step` keeps of one step: the action, drawn without graph, and
    (:class:`~ultra_lite.agents.core.StepInputs`) the inputs and recurrent state it was drawn
    from, from which :meth:`FlatLSTMPolicy.step_terms` recomputes a rollout's outputs with graph."""

    action: torch.Tensor


class GoalMatchDone(nn.Module):
    """φ's goal-match term of a flat policy's Done output for image goals: ``gain · cos(x, g) +
    offset``, both trainable, initialised so that Done's output (θ's Done bias included) is
    ``GOAL_MATCH_GAIN · (cos − GOAL_MATCH_AT)``."""

    def __init__(self, prior_logit: float):
        super().__init__()
        self.prior_logit = prior_logit
        self.gain = nn.Parameter(torch.empty(()))
        self.offset = nn.Parameter(torch.empty(()))
        self.reset_parameters()

    def reset_parameters(self) -> None:
        with torch.no_grad():
            self.gain.fill_(GOAL_MATCH_GAIN)
            self.offset.fill_(-GOAL_MATCH_GAIN * GOAL_MATCH_AT - self.prior_logit)

    def forward(self, x: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
        return self.gain * F.cosine_similarity(x, goal, dim=-1) + self.offset


class FlatLSTMPolicy(nn.Module):
    """Encoder -> [projected features ⊙ goal gate, goal embedding, previous action] -> LSTM ->
    six-action logits and a value (module docstring).

    ``perception``: ``"features"`` (frozen features, ``obs["features"]``) or ``"pixels"`` (a conv
    encoder learned from ``obs["rgb"]``), as :class:`~ultra_lite.agents.hierarchical.HierarchicalPolicy`."""

    def __init__(self, goal: str = "image", goal_dim: int | None = None, height: int = 64, width: int = 64,
                 feature_dim: int = 256, hidden: int = 192, goal_embed: int = 64,
                 done_prior: float = 1 / NUM_ACTIONS, generator: torch.Generator | None = None,
                 perception: str = "features", done_init: str = "prior"):
        super().__init__()
        if not 0.0 < done_prior < 1.0:
            raise ValueError(f"done_prior={done_prior}: must lie in (0, 1)")
        if done_init not in DONE_INITS:
            raise ValueError(f"done_init={done_init!r}: expected one of {', '.join(DONE_INITS)}")
        self.done_init = done_init
        self.goal_embed_dim, self.hidden, self.done_prior = goal_embed, hidden, done_prior
        self.init_args = dict(goal=goal, goal_dim=goal_dim, height=height, width=width, feature_dim=feature_dim,
                              hidden=hidden, goal_embed=goal_embed, done_prior=done_prior, perception=perception,
                              done_init=done_init)
        """Every constructor argument but the generator (``agents.policies.policy_spec``)."""
        encoder = make_perception(perception, height, width, feature_dim)
        self.perception = encoder.perception
        feature_dim = encoder.feature_dim
        # On the frozen features the LSTM reads a projection of them (``ObsProjection``, in θ), as
        # the hierarchical master does (``MASTER_OBS_EMBED``): the two agents stay of a size.
        obs_in = MASTER_OBS_EMBED if self.perception == "features" else feature_dim
        self.obs_in = obs_in
        self.theta = nn.ModuleDict({
            "encoder": encoder,
            "lstm": nn.LSTMCell(obs_in + goal_embed + NUM_ACTIONS, hidden),
            # The policy and value heads as one layer (one matmul a step): rows 0..5 the six
            # action outputs (moves, then Done), row 6 the value.
            "heads": nn.Linear(hidden, NUM_ACTIONS + 1),
        })
        if self.perception == "features":
            self.theta["obs_net"] = ObsProjection(feature_dim, obs_in)
        self.phi = GoalEmbedding(feature_dim, goal, goal_dim, goal_embed, gate_dim=obs_in)
        self.train_shared = True
        generator = generator if generator is not None else torch.Generator().manual_seed(0)
        default_init_(self, generator)
        # Done's initial probability is ``done_prior`` (the moves share the rest evenly), as the
        # hierarchical master's Done head: both agents start equally eager to stop. The move
        # logits are centred (:meth:`_logits`), so Done's output alone sets P(Done).
        w = self.theta["heads"].weight.data
        nn.init.orthogonal_(w[:NUM_ACTIONS], gain=0.01, generator=generator)  # near-uniform moves
        nn.init.orthogonal_(w[NUM_ACTIONS:], gain=1.0, generator=generator)  # value
        nn.init.zeros_(self.theta["heads"].bias)
        self.theta["heads"].bias.data[DONE] = math.log(done_prior / (1 - done_prior))
        self.done_match = self._done_match(goal)

    def _done_match(self, goal: str) -> GoalMatchDone | None:
        """φ's goal-match Done term for image goals with ``done_init="goal_match"``, else None."""
        if goal == "image" and self.done_init == "goal_match":
            return GoalMatchDone(math.log(self.done_prior / (1 - self.done_prior)))
        return None

    def _done_term(self, x: torch.Tensor, g: torch.Tensor) -> torch.Tensor | float:
        """What φ adds to Done's output (:class:`GoalMatchDone`; 0 without one)."""
        return self.done_match(x, g) if self.done_match is not None else 0.0

    def shared_parameters(self) -> list[nn.Parameter]:
        return list(self.theta.parameters())

    def master_parameters(self) -> list[nn.Parameter]:
        """φ: the goal embedding (and, for image goals with ``done_init="goal_match"``, the goal-match Done term)."""
        extra = list(self.done_match.parameters()) if self.done_match is not None else []
        return list(self.phi.parameters()) + extra

    def reset_master(self, generator: torch.Generator, goal: str | None = None, goal_dim: int | None = None) -> None:
        """A fresh goal embedding (for a new goal type when ``goal`` is given)."""
        if goal is not None:
            self.phi = GoalEmbedding(self.theta["encoder"].feature_dim, goal, goal_dim, self.goal_embed_dim,
                                     gate_dim=self.obs_in)
            self.done_match = self._done_match(goal)
        default_init_(self.phi, generator)
        if self.done_match is not None:
            self.done_match.reset_parameters()

    @property
    def goal(self) -> str:
        return self.phi.goal

    def _shared_ctx(self):
        return contextlib.nullcontext() if self.train_shared else torch.no_grad()

    def initial_state(self, batch_size: int) -> FlatState:
        z = torch.zeros(batch_size, self.hidden)
        return FlatState(z, z.clone(), torch.zeros(batch_size, dtype=torch.int64))

    def _theta(self, name: str, *args):
        """Run θ's module ``name``; with ``train_shared=False`` on detached weights, so that
        gradients still reach φ (the goal embedding feeds the LSTM) but never θ."""
        m = self.theta[name]
        if self.train_shared:
            return m(*args)
        return torch.func.functional_call(m, {k: v.detach() for k, v in m.named_parameters()}, args)

    def _inputs(self, obs: dict, state: FlatState):
        """The observation's and the goal's features ``(B, F)``, ``(B, goal_dim)`` (``agents.hierarchical.observe``)."""
        return observe(self.theta["encoder"], self.phi.goal, obs, state.goal_cache, self._shared_ctx())

    def _lstm_input(self, x, g, prev_action, first):
        with self._shared_ctx():
            # θ's projection needs no graph when θ is frozen: its input is the frozen features.
            seen = self.theta["obs_net"](x) if "obs_net" in self.theta else x
        embedding, gate = self.phi(x, g)
        return torch.cat([seen * gate, embedding, prev_action_onehot(prev_action, first)], dim=-1)

    def _cell(self, x, g, state: FlatState, first):
        """One LSTM step (no graph is needed: acting and the bootstrap value) -> new (h, c)."""
        keep = (~first).float().unsqueeze(-1)
        return self.theta["lstm"](self._lstm_input(x, g, state.prev_action, first), (state.h * keep, state.c * keep))

    @staticmethod
    def _logits(raw: torch.Tensor) -> torch.Tensor:
        """The head's ``(..., 6)`` action outputs -> the six logits: the five move logits minus
        their logsumexp, and Done's as it is. Then P(Done) = sigmoid(Done's output) exactly and the
        moves' own distribution does not touch it, as the hierarchical policy's Bernoulli Done head
        and its sub-policies' moves: an entropy bonus on the moves (module docstring) cannot change
        P(Done) through their normaliser. Any six-way softmax can be written so."""
        moves = raw[..., :DONE]
        return torch.cat([moves - moves.logsumexp(-1, keepdim=True), raw[..., DONE:]], dim=-1)

    def act_step(self, obs: dict, state: FlatState, first: torch.Tensor, generator: torch.Generator):
        """One step -> (:class:`FlatStep`, new state), drawn without graph; the rollout's
        log-probabilities come from :meth:`step_terms` (as :meth:`HierarchicalPolicy.act_step
        <ultra_lite.agents.hierarchical.HierarchicalPolicy.act_step>`)."""
        x, g = self._inputs(obs, state)
        with torch.no_grad():
            h, c = self._cell(x, g, state, first)
            raw = self.theta["heads"](h)[:, :NUM_ACTIONS]
            raw[:, DONE] += self._done_term(x, g)
            # The six-way policy of :meth:`_logits` drawn as the hierarchical policy draws its own:
            # Done with probability sigmoid(Done's output), else a move by Gumbel-max over the
            # move outputs (no per-step normalisation; one uniform draw per choice).
            u = torch.rand(raw.shape[0], NUM_ACTIONS, generator=generator)
            gumbel = u[:, :DONE].clamp(1e-10, 1.0).log_().neg_().log_().neg_()
            move = (raw[:, :DONE] + gumbel).argmax(-1)
            action = torch.where(u[:, DONE] < torch.sigmoid(raw[:, DONE]), DONE, move)
        step = FlatStep(action=action, x=x, goal=g, first=first, h_in=state.h, c_in=state.c,
                        prev_action=state.prev_action)
        return step, FlatState(h, c, action, state.goal_cache)

    def step_terms(self, steps: list) -> dict:
        """The ``PolicyOutput`` fields of a rollout's steps (T consecutive ones), stacked ``(T, B)``
        with graph, recomputed from the steps' inputs and the state that entered the first (the
        input weights on all T·B rows at once, ``agents.core.lstm_sequence``): the action's
        log-probability and the moves' entropy given no Done (module docstring) are the per-step
        terms; no options."""
        x, goal, first, prev = stack_inputs(steps)
        action = torch.stack([s.action for s in steps])
        raw, value = self.sequence(x, goal, steps[0].h_in, steps[0].c_in, first, prev).split([NUM_ACTIONS, 1], dim=-1)
        logits, value = self._logits(raw), value.squeeze(-1)
        logp, _ = categorical_logp_entropy(logits, action)
        ent = move_entropy(logits)
        zero, false = torch.zeros_like(value), torch.zeros(value.shape, dtype=torch.bool)
        return {
            "value": value, "logp_step": logp, "entropy_step": ent, "logp_option": zero, "entropy_option": zero,
            "option": torch.full_like(action, -1), "decision": false, "sub_acted": false, "logp_sub": zero,
            "done_kl": bernoulli_kl(torch.softmax(logits, dim=-1)[..., DONE], self.done_prior),
        }

    def sequence(self, x, goal, h, c, first, prev_action) -> torch.Tensor:
        """The heads' outputs over a rollout's T consecutive steps at once: ``x (T, B, F)``, ``goal
        (T, B, goal_dim)``, ``h, c (B, H)`` the state entering the first step, ``first (T, B)``,
        ``prev_action (T, B)`` -> ``(T, B, 7)`` (the six action outputs, then the value); everything
        but the LSTM's recurrence on all T·B rows at once (``agents.core.lstm_sequence``)."""
        T, B = first.shape
        inputs = self._lstm_input(x.reshape(T * B, -1), goal.reshape(T * B, -1), prev_action.reshape(-1),
                                  first.reshape(-1))
        hs = lstm_sequence(self.theta["lstm"], inputs.view(T, B, -1), h, c, first, frozen=not self.train_shared)
        out = self._theta("heads", hs)
        if self.done_match is None:
            return out
        match = self.done_match(x.reshape(T * B, -1), goal.reshape(T * B, -1)).view(T, B, 1)
        return torch.cat([out[..., :DONE], out[..., DONE:DONE + 1] + match, out[..., DONE + 1:]], dim=-1)

    def act(self, obs: dict, state: FlatState, first: torch.Tensor, generator: torch.Generator):
        step, state = self.act_step(obs, state, first, generator)
        terms = self.step_terms([step])
        return PolicyOutput(action=step.action, **{k: v[0] for k, v in terms.items()}), state

    @torch.no_grad()
    def value(self, obs: dict, state: FlatState, first: torch.Tensor) -> torch.Tensor:
        """V(s, g) ``(B,)`` without advancing the state (the bootstrap value at a rollout's end)."""
        x, g = self._inputs(obs, state)
        return self.theta["heads"](self._cell(x, g, state, first)[0])[:, NUM_ACTIONS]
