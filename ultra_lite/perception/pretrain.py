"""The pretraining world, ImageNet's stand-in, and the supervised training of the frozen encoder
(docs/design.md, "The raster camera and perception").

SAVN's agents read ImageNet ResNet-18 features, trained on images no navigation split contains.
The kit's stand-in is a *pretraining world*: single rooms made by the scene generator
(:func:`ultra_lite.world.scene_generator.generate_scene`) at indices :data:`PRETRAIN_FIRST_INDEX` and
above, so at seeds (``1000 * (category + 1) + index``) that none of the 130 committed scenes has;
no split (meta_train, train, val, test, apartments) holds any of them. Scene ``k`` of the world is
category ``CATEGORIES[k % 4]``, index ``PRETRAIN_FIRST_INDEX + k // 4``: every category has the
same number of scenes.

Frames come from reachable lattice poses of those scenes (every heading and horizon), drawn by a
``numpy.random.default_rng(seed)``: a share :data:`NEAR_SHARE` near a target object (a reachable
position within :data:`NEAR_DISTANCE` of an instance, heading towards it give or take 45 degrees)
so that "a Done would succeed here" is not a rare label, the rest uniform over the scene's poses.
Each frame is labelled from the camera's own label render (the same pass as the RGB):

==============  ==================  ==========================================================
label           shape, dtype        meaning
==============  ==================  ==========================================================
``presence``    (N, C, 4, 4) bool   class c covers at least one pixel of that cell of the image
``success``     (N, C) bool         a Done here would succeed for class c (the env's rule,
                                    :func:`ultra_lite.render.labels.class_success`)
``depth``       (N, 8, 8) float32   mean log depth (metres) of each 8x8-pixel cell
==============  ==================  ==========================================================

(C = ``len(ALL_TARGETS)``.) A :class:`~ultra_lite.perception.encoder.PerceptionNet` is trained on
them (BCE for presence and success, MSE for depth; Adam; a seeded ``torch.Generator`` orders the
minibatches), then frozen. Held out: every pose of the val-split scenes (never trained on) gives
the per-class ROC AUC of the success label. ``ultra-lite pretrain-encoder`` runs it all
(:func:`pretrain_encoder`).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from torch.nn import functional as F

from ..render.camera import Camera
from ..render.labels import class_success
from ..world.graph import NUM_HORIZONS, POSES_PER_POSITION, PoseGraph
from ..world.lattice import GRID, NUM_HEADINGS
from ..world.scene import ALL_TARGETS, CATEGORIES, DATA_DIR, Scene, load_scene
from .encoder import GRID_CELLS, PerceptionNet, images_to_input, save_encoder

__all__ = [
    "PRETRAIN_FIRST_INDEX",
    "DEFAULT_OUT",
    "PretrainConfig",
    "PretrainError",
    "FrameSet",
    "pretrain_specs",
    "pretrain_scene",
    "sample_poses",
    "frame_labels",
    "render_frames",
    "build_frames",
    "train_net",
    "evaluate_split",
    "score_frames",
    "roc_auc",
    "pretrain_encoder",
]

PRETRAIN_FIRST_INDEX = 500
"""Generator index of the pretraining world's first scene of each category. The committed scenes
use indices 0..29 (seeds 1000-1029, ..., 4000-4029) and the apartments seeds 5000-5009; indices
500..999 give seeds 1500-1999, 2500-2999, ... that no committed scene has."""
MAX_SCENES = 4 * (1000 - PRETRAIN_FIRST_INDEX)
"""Indices stop below 1000, where a category's seeds would run into the next category's."""
NEAR_SHARE = 0.5
"""Share of the frames drawn near a target object (the rest: uniform over reachable poses)."""
NEAR_DISTANCE = 2.0
"""Metres: how close to an instance a "near" frame's position is."""
DEPTH_CELLS = 8
NUM_CLASSES = len(ALL_TARGETS)
DEFAULT_OUT = DATA_DIR / "perception"
HOLDOUT_SCENES = 8
"""Extra pretraining scenes (after the training ones, two per category) whose frames the training
log scores each epoch; the val split is scored only once, at the end."""


class PretrainError(ValueError):
    """A bad pretraining setting (the message names the field and the value)."""


@dataclass(frozen=True)
class PretrainConfig:
    """Everything a pretraining run depends on besides the code and the generator."""

    scenes: int = 400
    frames: int = 80000
    epochs: int = 15
    seed: int = 0
    batch: int = 128
    lr: float = 2e-3
    weight_decay: float = 0.0
    near_share: float = NEAR_SHARE
    success_weight: float = 4.0
    depth_weight: float = 0.5
    val_poses_per_scene: int = 0
    """0: every pose of each val scene; otherwise a seeded sample of this many."""
    holdout_frames: int = 2000
    """Frames (uniform poses) of the :data:`HOLDOUT_SCENES` extra pretraining scenes the log scores each epoch."""
    channels: tuple = (32, 64, 128)
    """The trunk's conv channels (:class:`PerceptionNet`)."""

    def check(self) -> PretrainConfig:
        def need(ok: bool, field: str, what: str):
            if not ok:
                raise PretrainError(f"pretrain: {field}={getattr(self, field)!r}: {what}")

        for f in ("scenes", "frames", "epochs", "seed", "batch", "val_poses_per_scene", "holdout_frames"):
            v = getattr(self, f)
            need(isinstance(v, int) and not isinstance(v, bool), f, "expected a whole number")
        need(self.scenes >= len(CATEGORIES) and self.scenes % len(CATEGORIES) == 0, "scenes",
             f"expected a positive multiple of {len(CATEGORIES)} (the same number of rooms per category)")
        need(self.scenes + HOLDOUT_SCENES <= MAX_SCENES, "scenes", f"at most {MAX_SCENES - HOLDOUT_SCENES}")
        need(self.frames >= self.scenes, "frames", f"expected at least one frame per scene ({self.scenes})")
        need(self.epochs >= 1, "epochs", "expected >= 1")
        need(self.seed >= 0, "seed", "expected >= 0")
        need(self.batch >= 2, "batch", "expected >= 2")
        need(self.val_poses_per_scene >= 0, "val_poses_per_scene", "expected >= 0")
        need(self.holdout_frames >= 0, "holdout_frames", "expected >= 0")
        need(len(self.channels) == 3 and all(isinstance(c, int) and c >= 1 for c in self.channels), "channels",
             "expected three whole numbers >= 1")
        need(0.0 <= self.near_share <= 1.0, "near_share", "expected a share in [0, 1]")
        need(self.lr > 0 and math.isfinite(self.lr), "lr", "expected a positive number")
        return self


# --------------------------------------------------------------------------- the world


def pretrain_specs(n_scenes: int, start: int = 0) -> list[tuple[str, int]]:
    """``(category, generator index)`` of pretraining scenes ``start .. start + n_scenes - 1``."""
    out = []
    for k in range(start, start + n_scenes):
        out.append((CATEGORIES[k % len(CATEGORIES)], PRETRAIN_FIRST_INDEX + k // len(CATEGORIES)))
    return out


def pretrain_scene(category: str, index: int) -> Scene:
    """One pretraining scene (the generator's; deterministic)."""
    from ..world.scene_generator import generate_scene

    if index < PRETRAIN_FIRST_INDEX:
        raise PretrainError(f"pretrain_scene: index={index!r} is below {PRETRAIN_FIRST_INDEX} (the committed scenes' range)")
    return generate_scene(category, index)


def sample_poses(graph: PoseGraph, n: int, rng: np.random.Generator, near_share: float = NEAR_SHARE) -> np.ndarray:
    """``n`` pose indices of ``graph``: ``round(n * near_share)`` near target objects, the rest uniform."""
    n_near = int(round(n * near_share)) if graph.scene.objects else 0
    uniform = rng.integers(0, graph.num_poses, n - n_near)
    if n_near == 0:
        return uniform
    pos = graph.positions.astype(np.float64) * GRID  # (P, 2) metres
    centers = np.array([o.center for o in graph.scene.objects], dtype=np.float64)
    obj = rng.integers(0, len(centers), n_near)
    d = np.hypot(pos[None, :, 0] - centers[:, None, 0], pos[None, :, 1] - centers[:, None, 1])  # (O, P)
    near = np.empty(n_near, dtype=np.int64)
    for o in range(len(centers)):
        sel = np.flatnonzero(obj == o)
        if not len(sel):
            continue
        cand = np.flatnonzero(d[o] <= NEAR_DISTANCE)
        if not len(cand):
            cand = np.argsort(d[o])[:8]
        near[sel] = rng.choice(cand, len(sel))
    dx, dy = centers[obj, 0] - pos[near, 0], centers[obj, 1] - pos[near, 1]
    heading = (np.round(np.arctan2(dy, dx) / (math.pi / 4)).astype(np.int64) + rng.integers(-1, 2, n_near)) % NUM_HEADINGS
    horizon = rng.integers(0, NUM_HORIZONS, n_near)
    idx = near * POSES_PER_POSITION + heading * NUM_HORIZONS + horizon
    return np.concatenate([idx, uniform])


def frame_labels(instance: np.ndarray, depth: np.ndarray, box_class: np.ndarray):
    """``(presence (N, C, 4, 4) bool, success (N, C) bool, depth (N, 8, 8) float32)`` of frames
    from the camera's label render (see the module docstring)."""
    n, h, w = instance.shape
    cls = np.append(np.asarray(box_class, dtype=np.int64), -1)[instance]  # -1 indexes the appended -1
    ch, cw = h // GRID_CELLS, w // GRID_CELLS
    cell = (np.arange(h)[:, None] // ch) * GRID_CELLS + np.arange(w)[None, :] // cw  # (H, W)
    g2 = GRID_CELLS * GRID_CELLS
    keep = cls >= 0
    key = (np.arange(n)[:, None, None] * NUM_CLASSES + cls) * g2 + cell[None]
    counts = np.bincount(key[keep], minlength=n * NUM_CLASSES * g2)
    presence = (counts > 0).reshape(n, NUM_CLASSES, GRID_CELLS, GRID_CELLS)
    success = class_success(instance, depth, box_class)
    dh, dw = h // DEPTH_CELLS, w // DEPTH_CELLS
    logd = np.log(np.maximum(depth, 1e-3)).reshape(n, DEPTH_CELLS, dh, DEPTH_CELLS, dw).mean(axis=(2, 4))
    return presence, success, logd.astype(np.float32)


@dataclass
class FrameSet:
    """Rendered, labelled frames (see the module docstring); ``scene`` (N,) int32 indexes
    ``scene_ids``; ``holds`` (n_scenes, C) bool: the scene has an instance of the class."""

    rgb: np.ndarray
    presence: np.ndarray
    success: np.ndarray
    depth: np.ndarray
    scene: np.ndarray
    scene_ids: list
    holds: np.ndarray

    def __len__(self) -> int:
        return len(self.rgb)


def _holds(scene: Scene) -> np.ndarray:
    out = np.zeros(NUM_CLASSES, dtype=bool)
    for o in scene.objects:
        out[ALL_TARGETS.index(o.kind)] = True
    return out


def render_frames(scene: Scene, pose_idx: np.ndarray, graph: PoseGraph | None = None, camera: Camera | None = None):
    """``(rgb, presence, success, depth)`` of poses ``pose_idx`` of ``scene`` (one render pass)."""
    graph = graph or PoseGraph(scene)
    camera = camera or Camera(scene)
    rgb, inst, dep = camera.render_batch(graph.poses[np.asarray(pose_idx)], labels=True)
    return (rgb, *frame_labels(inst, dep, camera.box_class))


def _stack(parts: list, ids: list, holds: list) -> FrameSet:
    cat = [np.concatenate([p[k] for p in parts]) for k in range(4)]
    scene = np.concatenate([np.full(len(p[0]), s, dtype=np.int32) for s, p in enumerate(parts)])
    return FrameSet(*cat, scene, list(ids), np.array(holds, dtype=bool).reshape(len(ids), NUM_CLASSES))


def build_frames(specs, frames: int, seed: int, near_share: float = NEAR_SHARE, progress=None) -> FrameSet:
    """Frames of the pretraining scenes ``specs`` (``frames`` in all, as equal per scene as
    possible), poses from ``default_rng(seed)``."""
    rng = np.random.default_rng(seed)
    per = np.full(len(specs), frames // len(specs))
    per[: frames % len(specs)] += 1
    parts, ids, holds = [], [], []
    for (category, index), n in zip(specs, per):
        scene = pretrain_scene(category, index)
        graph = PoseGraph(scene)
        parts.append(render_frames(scene, sample_poses(graph, int(n), rng, near_share), graph))
        ids.append(scene.id)
        holds.append(_holds(scene))
        if progress is not None:
            progress(1)
    return _stack(parts, ids, holds)


# --------------------------------------------------------------------------- training


def _loss(out: dict, presence, success, depth, cfg: PretrainConfig):
    lp = F.binary_cross_entropy_with_logits(out["presence"], presence)
    ls = F.binary_cross_entropy_with_logits(out["success"], success)
    ld = F.mse_loss(out["depth"], depth)
    return lp + cfg.success_weight * ls + cfg.depth_weight * ld, (lp.item(), ls.item(), ld.item())


def _batch_tensors(fs: FrameSet, idx: np.ndarray):
    return (
        images_to_input(fs.rgb[idx]),
        torch.from_numpy(fs.presence[idx]).float(),
        torch.from_numpy(fs.success[idx]).float(),
        torch.from_numpy(fs.depth[idx]),
    )


def train_net(fs: FrameSet, cfg: PretrainConfig, holdout: FrameSet | None = None, log=None, progress=None,
              net: PerceptionNet | None = None) -> PerceptionNet:
    """Train a :class:`PerceptionNet` on ``fs``: ``cfg.epochs`` shuffled passes in minibatches of
    ``cfg.batch`` (Adam, a one-cycle learning rate peaking at ``cfg.lr``). The initial weights
    (He-normal, zero biases) and the minibatch orders come from one
    ``torch.Generator().manual_seed(cfg.seed)``, never torch's global generator. ``log(record)``
    gets one dict per epoch (mean losses; with ``holdout``, its success and presence AUC)."""
    gen = torch.Generator().manual_seed(cfg.seed)
    net = net or PerceptionNet()
    with torch.no_grad():  # initial weights from the run's generator, not torch's global state
        for p in net.parameters():
            if p.ndim > 1:
                fan_in = p[0].numel()
                p.copy_(torch.randn(p.shape, generator=gen) * math.sqrt(2.0 / fan_in))
            else:
                p.zero_()
    net.train()
    opt = torch.optim.Adam(net.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    steps_per_epoch = max(1, len(fs) // cfg.batch)
    total = steps_per_epoch * cfg.epochs
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=cfg.lr, total_steps=total, pct_start=0.15)
    t0 = time.time()
    for epoch in range(1, cfg.epochs + 1):
        order = torch.randperm(len(fs), generator=gen).numpy()
        sums = np.zeros(3)
        for s in range(steps_per_epoch):
            idx = np.sort(order[s * cfg.batch : (s + 1) * cfg.batch])
            x, pres, succ, dep = _batch_tensors(fs, idx)
            loss, parts = _loss(net(x), pres, succ, dep, cfg)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            sched.step()
            sums += parts
            if progress is not None:
                progress(1)
        rec = {
            "epoch": epoch,
            "steps": epoch * steps_per_epoch,
            "loss_presence": round(float(sums[0]) / steps_per_epoch, 5),
            "loss_success": round(float(sums[1]) / steps_per_epoch, 5),
            "loss_depth": round(float(sums[2]) / steps_per_epoch, 5),
            "lr": sched.get_last_lr()[0],
            "wall_s": round(time.time() - t0, 1),
        }
        if holdout is not None and len(holdout):
            m = score_frames(net, holdout)
            rec["holdout_success_auc_mean"] = m["success_auc_mean"]
            rec["holdout_presence_auc_mean"] = m["presence_auc_mean"]
            net.train()
        if log is not None:
            log(rec)
    return net.eval()


# --------------------------------------------------------------------------- evaluation


def roc_auc(score: np.ndarray, label: np.ndarray) -> float:
    """ROC AUC (ties count half); NaN when ``label`` has only one class."""
    score, label = np.asarray(score, dtype=np.float64), np.asarray(label, dtype=bool)
    pos = int(label.sum())
    neg = len(label) - pos
    if pos == 0 or neg == 0:
        return float("nan")
    order = np.argsort(score, kind="mergesort")
    s = score[order]
    ranks = np.empty(len(s))
    # average rank over runs of ties
    starts = np.flatnonzero(np.r_[True, s[1:] != s[:-1]])
    ends = np.r_[starts[1:], len(s)]
    avg = (starts + ends + 1) / 2.0
    ranks[order] = np.repeat(avg, ends - starts)
    return float((ranks[label].sum() - pos * (pos + 1) / 2) / (pos * neg))


def _predict(net: PerceptionNet, rgb: np.ndarray, batch: int = 512):
    net.eval()
    succ, pres, dep = [], [], []
    with torch.inference_mode():
        for s in range(0, len(rgb), batch):
            out = net(images_to_input(rgb[s : s + batch]))
            succ.append(out["success"].numpy())
            pres.append(out["presence"].numpy())
            dep.append(out["depth"].numpy())
    return np.concatenate(succ), np.concatenate(pres), np.concatenate(dep)


def _summarise(succ_score, succ, holds_f, pres_score, pres, dep_pred, dep) -> dict:
    """Per-class success AUC over the frames of scenes holding the class; presence AUC; depth RMSE."""
    per_class, per_class_all, positives = {}, {}, {}
    for c, name in enumerate(ALL_TARGETS):
        m = holds_f[:, c]
        if m.any():
            a = roc_auc(succ_score[m, c], succ[m, c])
            if not math.isnan(a):
                per_class[name] = round(a, 4)
                positives[name] = round(float(succ[m, c].mean()), 4)
        a = roc_auc(succ_score[:, c], succ[:, c])
        if not math.isnan(a):
            per_class_all[name] = round(a, 4)
    pres_auc = [roc_auc(pres_score[:, c].ravel(), pres[:, c].ravel()) for c in range(NUM_CLASSES)]
    pres_auc = [a for a in pres_auc if not math.isnan(a)]
    return {
        "frames": int(len(succ)),
        "success_auc": per_class,
        "success_auc_mean": round(float(np.mean(list(per_class.values()))), 4) if per_class else float("nan"),
        "success_positive_rate": positives,
        "success_auc_all_frames": per_class_all,
        "success_auc_all_frames_mean": round(float(np.mean(list(per_class_all.values()))), 4) if per_class_all else float("nan"),
        "presence_auc_mean": round(float(np.mean(pres_auc)), 4) if pres_auc else float("nan"),
        "depth_rmse_log": round(float(np.sqrt(np.mean((dep_pred - dep) ** 2))), 4),
    }


def score_frames(net: PerceptionNet, fs: FrameSet) -> dict:
    succ_score, pres_score, dep_pred = _predict(net, fs.rgb)
    return _summarise(succ_score, fs.success, fs.holds[fs.scene], pres_score, fs.presence, dep_pred, fs.depth)


def evaluate_split(net: PerceptionNet, split: str = "val", poses_per_scene: int = 0, seed: int = 0,
                   progress=None) -> dict:
    """Held-out metrics on the committed scenes of ``split`` (all their poses, or a seeded sample
    of ``poses_per_scene`` each): per-class success ROC AUC over the frames of the scenes that
    hold the class (``success_auc``; the env only asks for a target its scene holds), and over
    all frames (``success_auc_all_frames``)."""
    from ..world.splits import split_scenes

    rng = np.random.default_rng(seed)
    acc = [[] for _ in range(7)]
    ids = split_scenes(split)
    for sid in ids:
        scene = load_scene(sid)
        graph = PoseGraph(scene)
        idx = np.arange(graph.num_poses)
        if poses_per_scene and poses_per_scene < len(idx):
            idx = np.sort(rng.choice(len(idx), poses_per_scene, replace=False))
        for s in range(0, len(idx), 2048):
            rgb, pres, succ, dep = render_frames(scene, idx[s : s + 2048], graph)
            ss, ps, dp = _predict(net, rgb)
            for a, v in zip(acc, (ss, succ, np.broadcast_to(_holds(scene), succ.shape), ps, pres, dp, dep)):
                a.append(v)
        if progress is not None:
            progress(1)
    out = _summarise(*[np.concatenate(a) for a in acc])
    out["split"] = split
    out["scenes"] = ids
    return out


# --------------------------------------------------------------------------- the command


def _generator_commit() -> str:
    """The last commit that changed the scene generator (the world the encoder was trained on)."""
    import subprocess

    from ..provenance import ROOT

    try:
        r = subprocess.run(["git", "log", "-1", "--format=%H %s", "--", "ultra_lite/world/scene_generator.py"],
                           cwd=ROOT, capture_output=True, text=True, check=True)
        dirty = subprocess.run(["git", "--no-optional-locks", "status", "--porcelain", "--", "ultra_lite/world/scene_generator.py"],
                               cwd=ROOT, capture_output=True, text=True).stdout.strip()
        return r.stdout.strip()[:120] + (" (+ uncommitted changes)" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _generator_hash() -> str:
    import hashlib

    from ..world import scene_generator

    return hashlib.sha256(Path(scene_generator.__file__).read_bytes()).hexdigest()[:16]


def pretrain_encoder(out=DEFAULT_OUT, cfg: PretrainConfig | None = None, show_progress: bool = True,
                     echo=print) -> dict:
    """Build the pretraining frames, train, score on the val split, and write ``out/encoder.pt``,
    ``config.json``, ``train_log.jsonl`` and ``metrics.json``. All four are written into a
    temporary directory beside ``out`` first and moved in only when everything succeeded, so a
    failed or interrupted run leaves the old files as they were. Returns the metrics."""
    from tqdm import tqdm

    from ..provenance import atomic_write_json, provenance
    from ..world.splits import split_scenes

    cfg = (cfg or PretrainConfig()).check()
    out = Path(out)
    t_start = time.time()
    specs = pretrain_specs(cfg.scenes)
    hold_specs = pretrain_specs(HOLDOUT_SCENES, start=cfg.scenes)
    steps = max(1, cfg.frames // cfg.batch) * cfg.epochs
    n_val = len(split_scenes("val"))
    n_hold = HOLDOUT_SCENES if cfg.holdout_frames else 0
    bar = tqdm(total=cfg.scenes + n_hold + steps + n_val, disable=not show_progress,
               desc="pretrain-encoder", unit="step", dynamic_ncols=True)
    log_records: list[dict] = []
    try:
        bar.set_description("rendering the pretraining world")
        fs = build_frames(specs, cfg.frames, cfg.seed, cfg.near_share, progress=bar.update)
        holdout = (build_frames(hold_specs, cfg.holdout_frames, cfg.seed + 1, near_share=0.0, progress=bar.update)
                   if cfg.holdout_frames else None)
        t_frames = time.time() - t_start
        data = {
            "frames": len(fs),
            "scenes": len(fs.scene_ids),
            "success_positive_rate": round(float(fs.success[fs.holds[fs.scene]].mean()), 4),
            "success_positive_rate_per_class": {
                name: round(float(fs.success[fs.holds[fs.scene][:, c], c].mean()), 4)
                for c, name in enumerate(ALL_TARGETS) if fs.holds[:, c].any()
            },
            "frames_with_any_success": round(float(fs.success.any(1).mean()), 4),
            "render_s": round(t_frames, 1),
        }
        bar.set_description("training")

        def log(rec):
            log_records.append(rec)
            bar.set_postfix(epoch=rec["epoch"], succ=rec["loss_success"], auc=rec.get("holdout_success_auc_mean"))

        net = train_net(fs, cfg, holdout, log=log, progress=bar.update, net=PerceptionNet(channels=cfg.channels))
        t_train = time.time() - t_start - t_frames
        del fs
        bar.set_description("scoring the val split")
        val = evaluate_split(net, "val", cfg.val_poses_per_scene, cfg.seed, progress=bar.update)
    finally:
        bar.close()
    prov = provenance()
    world = {
        "first_index": PRETRAIN_FIRST_INDEX,
        "specs": f"{cfg.scenes} scenes, CATEGORIES[k % 4] at index {PRETRAIN_FIRST_INDEX} + k // 4",
        "holdout_scenes": HOLDOUT_SCENES,
        "near_share": cfg.near_share,
        "near_distance_m": NEAR_DISTANCE,
        "generator_commit": _generator_commit(),
        "generator_sha256_16": _generator_hash(),
    }
    metrics = {
        "val": val,
        "holdout_pretrain": log_records[-1] if log_records else {},
        "train_data": data,
        "wall_s": {"render": round(t_frames, 1), "train": round(t_train, 1), "total": round(time.time() - t_start, 1)},
    }
    config = {"config": asdict(cfg), "world": world, "arch": net.arch(), "provenance": prov}
    meta = {"config": asdict(cfg), "world": world, "provenance": prov,
            "val_success_auc_mean": val["success_auc_mean"], "val_success_auc": val["success_auc"],
            "image_size": list(net.image_size)}
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.tmp-"))
    try:
        save_encoder(net, tmp / "encoder.pt", meta)
        atomic_write_json(tmp / "config.json", config)
        atomic_write_json(tmp / "metrics.json", {**metrics, "provenance": prov})
        (tmp / "train_log.jsonl").write_text("".join(json.dumps(r) + "\n" for r in log_records))
        out.mkdir(parents=True, exist_ok=True)
        for name in ("config.json", "metrics.json", "train_log.jsonl", "encoder.pt"):
            os.replace(tmp / name, out / name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    echo(f"wrote {out}/encoder.pt ({(out / 'encoder.pt').stat().st_size / 1e6:.2f} MB), config.json, "
         f"train_log.jsonl, metrics.json in {metrics['wall_s']['total']:.0f} s")
    echo(f"val split ({val['frames']} frames): success ROC AUC mean {val['success_auc_mean']:.4f}; "
         + ", ".join(f"{k} {v:.3f}" for k, v in val["success_auc"].items()))
    return metrics
