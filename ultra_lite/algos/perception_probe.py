"""A small supervised probe: can a head on these features tell "a Done here would succeed"?

The same labelled frames (:mod:`ultra_lite.perception.pretrain`'s ``success`` label, the env's
image-space rule) feed two probes trained alike (Adam, minibatches, one linear head over C
classes, BCE), scored by ROC AUC on frames of scenes never trained on:

* ``"features"``: a linear head on the frozen pretrained encoder's features;
* ``"pixels"``: the same head on a :class:`~ultra_lite.agents.core.ConvEncoder` learned from the
  images with it (what an agent with ``perception="pixels"`` must learn, here with a label at
  every frame instead of a rare reward).

It sits in ``algos`` because it trains a network on both perceptions, the pixels one being
``agents.core.ConvEncoder`` (``perception`` stays below ``agents``).

The score of a class counts only the frames of scenes that hold it (the env asks only for a
target its scene holds), as the encoder's own held-out metrics do (``data/perception/metrics.json``,
``success_auc``). ``scripts/tuning/probe.py`` is the archived, larger probe with word-vector goals.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from ..agents.core import ConvEncoder
from ..perception.encoder import FrozenEncoder, images_to_input
from ..perception.pretrain import (
    NEAR_SHARE,
    NUM_CLASSES,
    FrameSet,
    _holds,
    _stack,
    render_frames,
    roc_auc,
    sample_poses,
)
from ..world.graph import pose_graph
from ..world.scene import load_scene

__all__ = ["PROBES", "encoder_head_scores", "probe_frames", "success_auc", "train_probe"]

PROBES = ("features", "pixels")


def probe_frames(scene_ids, poses_per_scene: int, seed: int = 0, near_share: float = NEAR_SHARE) -> FrameSet:
    """Labelled frames of committed scenes: ``poses_per_scene`` poses of each (a share
    ``near_share`` near a target object, as in pre-training), from ``default_rng(seed)``."""
    rng = np.random.default_rng(seed)
    parts, ids, holds = [], [], []
    for sid in scene_ids:
        graph = pose_graph(sid)
        parts.append(render_frames(graph.scene, sample_poses(graph, poses_per_scene, rng, near_share), graph))
        ids.append(sid)
        holds.append(_holds(load_scene(sid)))
    return _stack(parts, ids, holds)


def success_auc(scores: np.ndarray, frames: FrameSet) -> float:
    """Mean over classes of the ROC AUC of ``scores`` (N, C) against ``frames.success``, each class
    on the frames of the scenes that hold it (classes with one label only are left out)."""
    holds = frames.holds[frames.scene]
    aucs = [roc_auc(scores[holds[:, c], c], frames.success[holds[:, c], c]) for c in range(NUM_CLASSES)
            if holds[:, c].any()]
    aucs = [a for a in aucs if not math.isnan(a)]
    return float(np.mean(aucs)) if aucs else float("nan")


def encoder_head_scores(encoder: FrozenEncoder, rgb: np.ndarray, batch: int = 512) -> np.ndarray:
    """``(N, C)`` logits of the frozen encoder's own success head (trained in pre-training only)."""
    with torch.inference_mode():
        return np.concatenate([encoder.net(images_to_input(rgb[s : s + batch]))["success"].numpy()
                               for s in range(0, len(rgb), batch)])


class _Probe(nn.Module):
    def __init__(self, perception: str, feature_dim: int, generator: torch.Generator):
        super().__init__()
        self.encoder = ConvEncoder(64, 64, 256) if perception == "pixels" else None
        if self.encoder is not None:
            self.encoder.reset_parameters(generator)
            feature_dim = self.encoder.feature_dim
        self.head = nn.Linear(feature_dim, NUM_CLASSES)

    def forward(self, x):
        if self.encoder is not None:
            x = self.encoder.encode(x)
        return self.head(torch.as_tensor(x))


def train_probe(perception: str, train: FrameSet, val: FrameSet, encoder: FrozenEncoder | None = None, *,
                steps: int = 300, batch: int = 64, lr: float = 1e-3, seed: int = 0, eval_every: int = 0) -> dict:
    """Train one probe (``"features"`` needs ``encoder``) -> ``{"perception", "steps", "auc",
    "curve": [(step, val AUC), ...], "parameters"}``; minibatches half positive (a frame with any
    success label) from ``default_rng(seed)``, weights from ``torch.Generator().manual_seed(seed)``."""
    if perception not in PROBES:
        raise ValueError(f"perception: {perception!r} is not one of {PROBES}")
    if perception == "features" and encoder is None:
        raise ValueError("perception='features' needs the frozen encoder (encoder=load_encoder())")
    gen = torch.Generator().manual_seed(seed)
    if perception == "features":
        x_tr, x_va = encoder.features(train.rgb), encoder.features(val.rgb)
        dim = encoder.feature_dim
    else:
        x_tr, x_va, dim = train.rgb, val.rgb, 0
    torch.manual_seed(seed)  # nn.Linear's default initialisation of the head
    net = _Probe(perception, dim, gen)
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    rng = np.random.default_rng(seed)
    anyp = train.success.any(axis=1)
    pos, neg = np.flatnonzero(anyp), np.flatnonzero(~anyp)
    y_all = torch.from_numpy(train.success.astype(np.float32))

    def score() -> float:
        with torch.no_grad():
            s = np.concatenate([net(x_va[i : i + 512]).numpy() for i in range(0, len(x_va), 512)])
        return success_auc(s, val)

    curve = []
    for step in range(1, steps + 1):
        half = batch // 2
        idx = np.concatenate([rng.choice(pos, half), rng.choice(neg, batch - half)]) if len(pos) else \
            rng.choice(len(anyp), batch)
        loss = F.binary_cross_entropy_with_logits(net(x_tr[idx]), y_all[idx])
        opt.zero_grad()
        loss.backward()
        opt.step()
        if (eval_every and step % eval_every == 0) or step == steps:
            curve.append((step, score()))
    return {"perception": perception, "steps": steps, "auc": curve[-1][1], "curve": curve,
            "parameters": sum(p.numel() for p in net.parameters())}
