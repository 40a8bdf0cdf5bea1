"""Building blocks shared by every network: the two perceptions (frozen pretrained features, or
the convolutional encoder learned from pixels), seeded initialisation, observation conversion
and a few distribution helpers.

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

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from ultra_lite.perception.encoder import FEATURE_DIM
from ultra_lite.world.lattice import Action

MOVE_ACTIONS = (Action.MoveAhead, Action.RotateLeft, Action.RotateRight, Action.LookUp, Action.LookDown)
"""The five movement actions (everything but Done), in ``Action`` order: index i is ``Action(i)``."""
NUM_MOVES = len(MOVE_ACTIONS)
DONE = int(Action.Done)

PERCEPTIONS = ("features", "pixels")
"""What a network sees: the frozen pretrained features, or pixels through a conv encoder it learns."""


def check_perception(perception: str) -> str:
    """``perception`` if it is one of :data:`PERCEPTIONS`, else a ``ValueError`` naming it."""
    if perception not in PERCEPTIONS:
        raise ValueError(f"perception={perception!r}: expected 'features' (the frozen pretrained encoder's "
                         "per-pose features) or 'pixels' (a conv encoder learned from the RGB image)")
    return perception


def observation_mode(perception: str) -> str:
    """The env ``observation=`` a network of ``perception`` needs ("features" or "rgb")."""
    return "features" if check_perception(perception) == "features" else "rgb"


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
    their scale through the layers); LSTMs uniform ±1/sqrt(H) as torch's default."""
    for m in module.modules():
        if isinstance(m, (nn.Linear, nn.Conv2d)):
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


def categorical_sample(logits: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
    """One draw per row of ``logits (B, n)`` -> ``(B,) int64``, from ``generator`` (Gumbel-max)."""
    u = torch.rand(logits.shape, generator=generator).clamp_(1e-10, 1.0)
    return (logits.detach() - torch.log(-torch.log(u))).argmax(dim=-1)


def categorical_logp_entropy(logits: torch.Tensor, index: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Log-probability of ``index (B,)`` and entropy under ``logits (B, n)``; both ``(B,)``."""
    logp = F.log_softmax(logits, dim=-1)
    return logp.gather(-1, index.unsqueeze(-1)).squeeze(-1), -(logp.exp() * logp).sum(-1)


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
