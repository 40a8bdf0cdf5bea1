"""Building blocks shared by every network: the two perceptions (frozen pretrained features, or
the convolutional encoder learned from pixels), seeded initialisation, observation conversion
a few distribution helpers, and :class:`PolicyOutput`, what every policy returns for one step.

Perception (``perception=`` of every network)
---------------------------------------------
* ``"features"`` (the default): the network reads ``obs["features"]`` (and ``obs["goal_features"]``
  for image goals), the frozen pretrained encoder's ``FEATURE_DIM``-d vector of each lattice pose
  (``ultra_lite.perception.encoder``), precomputed by the envs. :class:`FrozenFeatures` stands where
  the conv encoder stood: it has no parameters, nothing it returns carries a gradient, and every
  head's own first layer is its projection of the features (module docstring of
  ``agents.hierarchical``: why no shared trainable projection).
* ``"pixels"``: :class:`ConvEncoder` on ``obs["rgb"]`` / ``obs["goal_rgb"]``, learned with the
  policy (the kit's original learner; the "learned from pixels" ablation).

Both expose ``obs_key`` / ``goal_key`` (the observation keys they read), ``encode(array)``
(observation array -> ``(B, feature_dim)`` float32 tensor) and ``feature_dim``.

All randomness is explicit: every ``reset_parameters(generator)`` draws from the
``torch.Generator`` it is given (never from torch's global RNG), so a run's seed fixes every
initial weight, including the master policy re-initialised for every meta-training task.

=======================  ===========================  ========================================
tensor                   shape, dtype                 meaning
=======================  ===========================  ========================================
``rgb``                  (B, H, W, 3) uint8           camera images as the envs return them
``images_to_tensor(x)``  (B, 3, H, W) float32 [0, 1]  what :class:`ConvEncoder` reads
``ConvEncoder(x)``       (B, feature_dim) float32     observation features (ReLU outputs)
``features``             (B, FEATURE_DIM) float32     frozen features, what :class:`FrozenFeatures` reads
=======================  ===========================  ========================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from ultra_lite.perception.encoder import FEATURE_DIM
from ultra_lite.perception.modes import PERCEPTIONS, check_perception, observation_mode  # noqa: F401 - re-exported
from ultra_lite.world.lattice import NUM_ACTIONS, Action


@dataclass
class PolicyOutput:
    """What a policy returns for one primitive step of B envs (every field ``(B,)``).

    The per-step terms (``logp_step``, ``entropy_step``) are trained with the per-step advantage;
    the option terms (zero where ``decision`` is False) with the option-level advantage.
    """

    action: torch.Tensor
    """int64: the primitive action sent to the env (0..5, ``Action``)."""
    value: torch.Tensor
    """V(s_t, g), the critic."""
    logp_step: torch.Tensor
    """log-probability of the per-step choices: Done head + sub-policy move (flat: the action)."""
    entropy_step: torch.Tensor
    logp_option: torch.Tensor
    """log π_φ(o_t | s_t, g) where a new option was chosen, else 0."""
    entropy_option: torch.Tensor
    option: torch.Tensor
    """int64: the sub-policy in control at this step (-1 for a flat policy)."""
    decision: torch.Tensor
    """bool: the master chose ``option`` at this step."""
    sub_acted: torch.Tensor
    """bool: a sub-policy chose the primitive action (False when the master issued Done)."""
    logp_sub: torch.Tensor
    """log π_θ_o(a_t | s_t) where ``sub_acted``, else 0."""
    done_kl: torch.Tensor | None = None
    """KL(π(Done | s_t) ‖ Bernoulli(done_prior)) of this step's Done probability against the
    policy's prior (``algos.a2c``'s ``done_kl_coef`` penalises it); None: not available."""

@dataclass
class StepInputs:
    """What a recurrent policy's ``act_step`` keeps of one step's inputs (every field ``(B,)``
    unless noted), so that its ``step_terms`` can recompute a whole rollout with graph (the
    choices themselves are drawn without one): the subclasses add the choices
    (``agents.hierarchical.HierStep``, ``agents.flat.FlatStep``)."""

    x: torch.Tensor
    """(B, F) the observation's features (with the conv encoder's graph on pixels)."""
    goal: torch.Tensor
    """(B, goal_dim) the goal's features or word vector."""
    first: torch.Tensor
    """bool: the step starts an episode (the LSTM state is reset)."""
    h_in: torch.Tensor
    """(B, H) the LSTM state entering the step (before the reset where ``first``)."""
    c_in: torch.Tensor
    prev_action: torch.Tensor
    """int64: the previous step's action (read where not ``first``)."""


def stack_inputs(steps: list) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """A rollout's T consecutive steps (:class:`StepInputs` with an ``action``) -> ``x (T, B, F)``,
    ``goal (T, B, goal_dim)``, ``first (T, B)`` and each step's previous action ``(T, B)`` (step
    t's is step t-1's action; the first step's came with its state)."""
    x, goal = torch.stack([s.x for s in steps]), torch.stack([s.goal for s in steps])
    first = torch.stack([s.first for s in steps])
    prev = torch.stack([steps[0].prev_action] + [s.action for s in steps[:-1]])
    return x, goal, first, prev


MOVE_ACTIONS = (Action.MoveAhead, Action.RotateLeft, Action.RotateRight, Action.LookUp, Action.LookDown)
"""The five movement actions (everything but Done), in ``Action`` order: index i is ``Action(i)``."""
NUM_MOVES = len(MOVE_ACTIONS)
DONE = int(Action.Done)
assert DONE == NUM_ACTIONS - 1  # six-action logits are (moves..., Done): move_entropy slices them so


def obs_array(obs: dict, key: str):
    """``obs[key]``, or a ``KeyError`` that says which perception needs it and how to get it."""
    try:
        return obs[key]
    except KeyError:
        mode = "features" if "features" in key else "rgb"
        raise KeyError(f"the network reads obs[{key!r}] but the observation has only {sorted(obs)}: "
                       f"create the env with observation={mode!r} (or 'both')") from None


def images_to_tensor(rgb) -> torch.Tensor:
    """``(B, H, W, 3) uint8`` (numpy or torch) -> ``(B, 3, H, W) float32`` in [0, 1]."""
    x = torch.as_tensor(np.asarray(rgb) if not isinstance(rgb, torch.Tensor) else rgb)
    return x.permute(0, 3, 1, 2).float().div_(255.0)


def default_init_(module: nn.Module, generator: torch.Generator) -> None:
    """Re-draw every Linear/Conv/LSTM parameter of ``module`` from ``generator``: orthogonal
    weights with the ReLU gain sqrt(2) and zero biases (CleanRL's ``layer_init``: activations keep
    their scale through the layers); LSTMs uniform ±1/sqrt(H) as torch's default; LayerNorms back
    to gain 1 and bias 0 (so that a re-initialised master forgets its normalisation too)."""
    for m in module.modules():
        if isinstance(m, nn.LayerNorm):
            m.reset_parameters()
        elif isinstance(m, (nn.Linear, nn.Conv2d)):
            nn.init.orthogonal_(m.weight, gain=math.sqrt(2), generator=generator)
            if m.bias is not None:
                nn.init.zeros_(m.bias)
        elif isinstance(m, (nn.LSTMCell, nn.LSTM)):
            bound = 1 / math.sqrt(m.hidden_size)
            for p in m.parameters():
                nn.init.uniform_(p, -bound, bound, generator=generator)


def head_init_(layer: nn.Linear, generator: torch.Generator, gain: float, bias: float = 0.0) -> None:
    """Orthogonal weights with ``gain`` (0.01 for policy logits: a near-uniform first policy;
    1.0 for values) and a constant bias."""
    nn.init.orthogonal_(layer.weight, gain=gain, generator=generator)
    nn.init.constant_(layer.bias, bias)


class ConvEncoder(nn.Module):
    """Three conv layers and a linear layer, for 64x64 RGB (any size works; the linear layer is
    sized from a dummy pass). About 0.17M parameters at 64x64; forward+backward runs at ~5k
    frames/s on one CPU thread.

    ``(B, 3, H, W) float -> (B, feature_dim)``.
    """

    def __init__(self, height: int = 64, width: int = 64, feature_dim: int = 256, channels=(16, 32, 32)):
        super().__init__()
        c1, c2, c3 = channels
        self.convs = nn.Sequential(
            nn.Conv2d(3, c1, kernel_size=8, stride=4), nn.ReLU(),
            nn.Conv2d(c1, c2, kernel_size=4, stride=2), nn.ReLU(),
            nn.Conv2d(c2, c3, kernel_size=3, stride=1), nn.ReLU(),
            nn.Flatten(),
        )
        with torch.no_grad():
            n = self.convs(torch.zeros(1, 3, height, width)).shape[1]
        self.fc = nn.Linear(n, feature_dim)
        self.feature_dim = feature_dim
        self.image_size = height if height == width else (height, width)

    def reset_parameters(self, generator: torch.Generator) -> None:
        default_init_(self, generator)

    obs_key, goal_key = "rgb", "goal_rgb"
    perception = "pixels"

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.relu(self.fc(self.convs(x)))

    def encode(self, rgb) -> torch.Tensor:
        """``(B, H, W, 3) uint8`` camera images -> ``(B, feature_dim)``."""
        return self(images_to_tensor(rgb))


class FrozenFeatures(nn.Module):
    """The ``"features"`` perception: the frozen pretrained encoder's per-pose features as they
    come from the env, as a float32 tensor (zero-copy from a float32 numpy array; the envs return
    fresh arrays every step). No parameters, and the result is detached: no gradient can reach
    the encoder, which was trained once on the pretraining scenes and is shared by every run.

    ``(B, FEATURE_DIM) -> (B, FEATURE_DIM)``; ``forward`` is the identity on a tensor.
    ``image_size`` only records the camera resolution the features were made at (checkpoint specs).
    """

    obs_key, goal_key = "features", "goal_features"
    perception = "features"

    def __init__(self, feature_dim: int = FEATURE_DIM, image_size: int = 64):
        super().__init__()
        self.feature_dim, self.image_size = int(feature_dim), image_size

    def reset_parameters(self, generator: torch.Generator) -> None:
        pass

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x

    def encode(self, features) -> torch.Tensor:
        """``(B, FEATURE_DIM)`` float32 (numpy or torch) -> a detached float32 tensor."""
        if isinstance(features, torch.Tensor):
            x = features.detach()
        else:
            a = np.asarray(features)
            x = torch.from_numpy(a) if a.flags.writeable else torch.tensor(a)  # read-only (a memory map): copy
        if x.dtype != torch.float32:
            x = x.float()
        if x.shape[-1] != self.feature_dim:
            raise ValueError(f"features of width {x.shape[-1]}, expected {self.feature_dim} (FEATURE_DIM of the "
                             "frozen encoder; were the features made by another encoder?)")
        return x


def make_perception(perception: str, height: int = 64, width: int = 64, feature_dim: int = 256) -> nn.Module:
    """The observation encoder of a network: :class:`FrozenFeatures` (``"features"``; reads
    :data:`FEATURE_DIM`-d features, ``feature_dim`` is unused) or :class:`ConvEncoder`
    (``"pixels"``, ``height x width`` images -> ``feature_dim``)."""
    if check_perception(perception) == "features":
        return FrozenFeatures(FEATURE_DIM, height if height == width else (height, width))
    return ConvEncoder(height, width, feature_dim)


class GoalEmbedding(nn.Module):
    """The goal path of a recurrent policy (the master φ and the flat LSTM's φ): an embedding of the
    goal and a gate on the observation stream, from one layer-normalised projection.

    * ``goal="image"``: the goal is features g of the goal view, embedded together with x ⊙ g (a
      cheap "does what I see match the goal" signal); ``goal="vector"``: a word vector.
    * The **embedding** ``e = ReLU(LayerNorm(W z))`` and the **gate** ``2·sigmoid(W_gate e)``
      (the gate reads the 64-d embedding, not the 384-d word vector: the goal's projection is
      the largest matmul of the master's step, and it is not widened).
    * **Scale.** Whatever the goal's own scale (the word vectors have unit norm over 384
      dimensions, about 0.05 a component; the trained encoder's features about 2.3 a unit), each
      unit of the embedding starts at about the scale of the observation stream's (normalised the
      same way, :class:`ObsProjection`). Before commit e096233 the plain ``ReLU(W z)`` of a word vector
      was 6x (random encoder) to 50x (trained encoder) weaker a unit than the image features and
      joined only additively.
    * **Gate** (gated attention, Chaplot et al. 2018): ``(B, gate_dim)``, multiplied into the
      observation stream before the LSTM, so the goal chooses which of the projected features
      matter (a class-specific detector of the frozen features can be read as "the *goal's* class
      is in view"); at initialisation it spans about 0.5–1.5 and already differs between goals.

    ``forward(x (B, F), goal (B, goal_dim)) -> (embedding (B, embed), gate (B, gate_dim))``.
    """

    def __init__(self, feature_dim: int, goal: str, goal_dim: int | None, embed: int = 64, gate_dim: int = 64):
        super().__init__()
        if goal not in ("image", "vector"):
            raise ValueError(f"goal={goal!r}: expected 'image' or 'vector'")
        if goal == "vector" and not goal_dim:
            raise ValueError("goal='vector' needs goal_dim (the word vectors' dimension)")
        self.goal = goal
        self.goal_dim = feature_dim if goal == "image" else int(goal_dim)
        self.net = nn.Linear(2 * feature_dim if goal == "image" else self.goal_dim, embed)
        self.norm = nn.LayerNorm(embed)
        self.gate = nn.Linear(embed, gate_dim)

    def forward(self, x: torch.Tensor, goal: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        z = torch.cat([goal, x * goal], dim=-1) if self.goal == "image" else goal
        e = F.relu(self.norm(self.net(z)))
        return e, 2.0 * torch.sigmoid(self.gate(e))


class ObsProjection(nn.Module):
    """A recurrent policy's projection of the frozen features before its LSTM:
    ``ReLU(LayerNorm(W x))``, ``(B, F) -> (B, out)``. The normalisation puts the observation
    stream at the goal embedding's scale (:class:`GoalEmbedding`) whatever the encoder's output
    scale."""

    def __init__(self, feature_dim: int, out: int):
        super().__init__()
        self.net = nn.Linear(feature_dim, out)
        self.norm = nn.LayerNorm(out)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.relu(self.norm(self.net(x)))


_ONE_HOT = torch.cat([torch.eye(NUM_ACTIONS), torch.zeros(1, NUM_ACTIONS)])
"""Row a: the one-hot of action a; the last row (index NUM_ACTIONS): no previous action."""


def prev_action_onehot(prev_action: torch.Tensor, first: torch.Tensor) -> torch.Tensor:
    """The previous action as an input (SAVN feeds the last action's probabilities; here its
    one-hot): ``prev_action (B,) int64`` in 0..5 (anything where ``first``), ``first (B,) bool`` ->
    ``(B, NUM_ACTIONS) float32``, all zeros at an episode's first step."""
    return _ONE_HOT[torch.where(first, NUM_ACTIONS, prev_action)]


def lstm_sequence(cell: nn.LSTMCell, inputs: torch.Tensor, h: torch.Tensor, c: torch.Tensor,
                  first: torch.Tensor, frozen: bool = False) -> torch.Tensor:
    """``cell`` run over a rollout's ``inputs (T, B, I)`` from the state ``h, c (B, H)`` that entered
    its first step, the state zeroed before every step where ``first (T, B)`` (an episode starts)
    -> the hidden states ``(T, B, H)``. The same arithmetic as ``T`` calls of ``cell`` (PyTorch's
    gate order i, f, g, o), arranged for one CPU thread: the input weights act on all ``T·B`` rows
    in one matmul, and only the recurrent matmul and the gates run step by step. (``nn.LSTM``
    would run the whole sequence in one call but cannot reset the state mid-sequence.) ``frozen``:
    on the weights detached (gradients reach ``inputs`` but not the cell)."""
    w_ih, w_hh, b_ih, b_hh = cell.weight_ih, cell.weight_hh, cell.bias_ih, cell.bias_hh
    if frozen:
        w_ih, w_hh, b_ih, b_hh = w_ih.detach(), w_hh.detach(), b_ih.detach(), b_hh.detach()
    T, B = first.shape
    gx = torch.addmm(b_ih + b_hh, inputs.reshape(T * B, -1), w_ih.t()).view(T, B, -1)
    keep = (~first).unsqueeze(-1).to(gx.dtype).unbind(0)
    w_hh = w_hh.t()
    out = []
    # unbind and chunk, not indexing: their backward is one stack/cat, where each index's would
    # fill a zero tensor of the whole input.
    for t, gx_t in enumerate(gx.unbind(0)):
        gates = torch.addmm(gx_t, h * keep[t], w_hh)
        i, f, g, o = gates.chunk(4, 1)
        c = torch.addcmul(torch.sigmoid(f) * (c * keep[t]), torch.sigmoid(i), torch.tanh(g))
        h = torch.sigmoid(o) * torch.tanh(c)
        out.append(h)
    return torch.stack(out)


def categorical_sample(logits: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
    """One draw per row of ``logits (B, n)`` -> ``(B,) int64``, from ``generator`` (Gumbel-max)."""
    u = torch.rand(logits.shape, generator=generator).clamp_(1e-10, 1.0)
    return (logits.detach() - torch.log(-torch.log(u))).argmax(dim=-1)


def categorical_logp_entropy(logits: torch.Tensor, index: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Log-probability of ``index (B,)`` and entropy under ``logits (B, n)``; both ``(B,)``."""
    logp = F.log_softmax(logits, dim=-1)
    return logp.gather(-1, index.unsqueeze(-1)).squeeze(-1), -(logp.exp() * logp).sum(-1)


def move_entropy(logits: torch.Tensor) -> torch.Tensor:
    """Entropy of the five moves *given* that the agent does not stop, under six-action
    ``logits (..., 6)`` (Done last): the softmax over the move logits alone -> ``(...)``. It does not
    depend on Done's logit, so an entropy bonus on it explores the moves without pulling P(Done)
    anywhere (the whole six-way entropy pulls P(Done) towards 1/6: ``algos.a2c``, "Entropy")."""
    logp = F.log_softmax(logits[..., :DONE], dim=-1)
    return -(logp.exp() * logp).sum(-1)


def bernoulli_logp_entropy(logit: torch.Tensor, value: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Log-probability of ``value (B,) bool`` and entropy of Bernoulli(sigmoid(logit)); ``(B,)``."""
    logp1, logp0 = F.logsigmoid(logit), F.logsigmoid(-logit)
    p1 = torch.sigmoid(logit)
    return torch.where(value, logp1, logp0), -(p1 * logp1 + (1 - p1) * logp0)


def bernoulli_kl(p: torch.Tensor, prior: float) -> torch.Tensor:
    """KL(Bernoulli(p) ‖ Bernoulli(prior)) elementwise (p a tensor of probabilities)."""
    p = p.clamp(1e-6, 1 - 1e-6)
    return p * (torch.log(p) - math.log(prior)) + (1 - p) * (torch.log1p(-p) - math.log1p(-prior))


def categorical_kl(logits_p: torch.Tensor, logits_q: torch.Tensor) -> torch.Tensor:
    """KL(p || q) per row of two ``(..., n)`` logit tensors -> ``(...)``."""
    lp, lq = F.log_softmax(logits_p, dim=-1), F.log_softmax(logits_q, dim=-1)
    return (lp.exp() * (lp - lq)).sum(-1)
