"""The frozen perception encoder: ImageNet's stand-in (docs/design.md, "The raster camera and perception").

SAVN, whose protocol ULTRA follows, feeds its agents frozen ImageNet ResNet-18 features
precomputed for every pose of AI2-THOR's offline grid (the ULTRA paper does not say what it
used; that this is what ULTRA did is an inference). The kit does the same at its scale: a small
conv net trained once, supervised, on a *pretraining world* of generated rooms that no split
uses (:mod:`ultra_lite.perception.pretrain`), then frozen and shared by every method.

=======================  ===========================  ==========================================
tensor                   shape, dtype                 meaning
=======================  ===========================  ==========================================
``rgb``                  (N, H, W, 3) uint8           camera images (64x64)
``PerceptionNet.trunk``  (N, FEATURE_DIM) float32     the features every agent reads
``heads`` (training)     see :class:`PerceptionNet`   supervised targets from the camera's labels
=======================  ===========================  ==========================================

Files: the weights live in ``data/perception/encoder.pt`` (a ``torch.save`` of
``{"state": state_dict, "meta": {...}}``, read with ``weights_only=True``); ``meta`` records the
architecture, image size, training config and held-out metrics. :attr:`FrozenEncoder.fingerprint`
is the SHA-256 of the file's bytes: feature caches and checkpoints are keyed by it, so features
made by another encoder are never reused.
"""

from __future__ import annotations

import functools
import hashlib
import io
import json
import os
import tempfile
from pathlib import Path

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from ..world.scene import ALL_TARGETS, DATA_DIR

__all__ = [
    "FEATURE_DIM",
    "GRID_CELLS",
    "ENCODER_PATH",
    "REBUILD_COMMAND",
    "EncoderError",
    "PerceptionNet",
    "FrozenEncoder",
    "load_encoder",
    "save_encoder",
]

FEATURE_DIM = 256
"""Length of the frozen feature vector of one frame."""
GRID_CELLS = 4
"""The presence head predicts each class on a GRID_CELLS x GRID_CELLS grid of the image."""
NUM_CLASSES = len(ALL_TARGETS)
ENCODER_PATH = DATA_DIR / "perception" / "encoder.pt"
REBUILD_COMMAND = "ultra-lite pretrain-encoder"


class EncoderError(ValueError):
    """Missing, corrupt or mismatched encoder weights (the message names the file and the fix)."""


class PerceptionNet(nn.Module):
    """A small conv net: ``(N, 3, 64, 64) float [0, 1] -> (N, FEATURE_DIM)`` features, plus the
    training heads on top of them.

    Trunk: a 4x4 patchify convolution (3 -> 32, stride 4: 16x16), 2x2 (32 -> 64, stride 2: 8x8),
    3x3 (64 -> 128, stride 2: 4x4), then a linear layer to ``FEATURE_DIM`` with a ReLU: 2.6 M
    multiply-adds a frame, over 10k frames/s on one thread in channels_last layout at batch 128
    (``scripts/tuning/encoder_speed.py``), so a scene's 12k poses take about a second.

    Heads (read only in pre-training): ``presence`` (N, C, 4, 4) logits, class c visible in that
    cell of the image; ``success`` (N, C) logits, a Done here would succeed for class c (the
    image-space rule of :mod:`ultra_lite.render.labels`); ``depth`` (N, 8, 8) the mean log-depth
    of each cell (the room's layout: where the walls and furniture are).
    """

    def __init__(self, feature_dim: int = FEATURE_DIM, channels=(32, 64, 128), image_size=(64, 64)):
        super().__init__()
        c1, c2, c3 = channels
        self.image_size = tuple(image_size)
        self.feature_dim = int(feature_dim)
        self.channels = tuple(channels)
        self.convs = nn.Sequential(
            nn.Conv2d(3, c1, kernel_size=4, stride=4), nn.ReLU(),
            nn.Conv2d(c1, c2, kernel_size=2, stride=2), nn.ReLU(),
            nn.Conv2d(c2, c3, kernel_size=3, stride=2, padding=1), nn.ReLU(),
            nn.Flatten(),
        )
        with torch.no_grad():
            n = self.convs(torch.zeros(1, 3, *self.image_size)).shape[1]
        self.fc = nn.Linear(n, feature_dim)
        self.presence = nn.Linear(feature_dim, NUM_CLASSES * GRID_CELLS * GRID_CELLS)
        self.success = nn.Linear(feature_dim, NUM_CLASSES)
        self.depth = nn.Linear(feature_dim, 64)

    def arch(self) -> dict:
        return {"feature_dim": self.feature_dim, "channels": list(self.channels), "image_size": list(self.image_size)}

    def trunk(self, x: torch.Tensor) -> torch.Tensor:
        return F.relu(self.fc(self.convs(x)))

    def forward(self, x: torch.Tensor) -> dict[str, torch.Tensor]:
        z = self.trunk(x)
        n = len(z)
        return {
            "features": z,
            "presence": self.presence(z).view(n, NUM_CLASSES, GRID_CELLS, GRID_CELLS),
            "success": self.success(z),
            "depth": self.depth(z).view(n, 8, 8),
        }


def images_to_input(rgb) -> torch.Tensor:
    """``(N, H, W, 3) uint8`` -> ``(N, 3, H, W) float32`` in [0, 1], in channels_last memory
    layout (the permuted view of the HWC bytes; no transposing copy)."""
    x = torch.as_tensor(np.ascontiguousarray(rgb))
    return x.permute(0, 3, 1, 2).float().mul_(1.0 / 255.0)


class FrozenEncoder:
    """A loaded, frozen :class:`PerceptionNet`: ``features(rgb) -> (N, FEATURE_DIM) float32``."""

    def __init__(self, net: PerceptionNet, fingerprint: str, meta: dict, path: Path | None = None):
        # channels_last: the uint8 (N, H, W, 3) images are already in that layout, so the input
        # needs no transposing copy, and oneDNN's convolutions are fastest in it on one thread
        self.net = net.eval().to(memory_format=torch.channels_last)
        for p in self.net.parameters():
            p.requires_grad_(False)
        self.fingerprint = fingerprint
        self.meta = meta
        self.path = path
        self.feature_dim = net.feature_dim
        self.image_size = net.image_size

    def features(self, rgb: np.ndarray, batch: int = 128) -> np.ndarray:
        rgb = np.asarray(rgb)
        if rgb.ndim != 4 or rgb.shape[1:] != (*self.image_size, 3) or rgb.dtype != np.uint8:
            raise ValueError(
                f"FrozenEncoder.features: rgb must be uint8 (N, {self.image_size[0]}, {self.image_size[1]}, 3), "
                f"got {rgb.dtype} {rgb.shape}"
            )
        out = np.empty((len(rgb), self.feature_dim), dtype=np.float32)
        with torch.inference_mode():
            for s in range(0, len(rgb), batch):
                out[s : s + batch] = self.net.trunk(images_to_input(rgb[s : s + batch])).numpy()
        return out


def save_encoder(net: PerceptionNet, path, meta: dict | None = None) -> Path:
    """Write ``net``'s weights and ``meta`` (JSON-able) atomically (a temp file, then a rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    state = {k: v.detach().clone() for k, v in net.state_dict().items()}
    # through JSON: plain str/int/float/list/dict only, so that ``weights_only=True`` can read it
    # (``torch.__version__`` is a str subclass the safe unpickler refuses)
    plain = json.loads(json.dumps({**(meta or {}), "arch": net.arch()}, default=str))
    torch.save({"state": state, "meta": plain}, buf)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(buf.getvalue())
        os.chmod(tmp, 0o644)  # mkstemp makes 0600 files
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _fail(path: Path, why: str) -> EncoderError:
    return EncoderError(f"{path}: {why}; rebuild it with `{REBUILD_COMMAND}` (or restore it with git)")


def read_encoder(path) -> FrozenEncoder:
    """Load an encoder file (no process cache); every failure is an :class:`EncoderError`."""
    path = Path(path)
    if not path.is_file():
        raise _fail(path, "encoder weights missing")
    raw = path.read_bytes()
    try:
        blob = torch.load(io.BytesIO(raw), map_location="cpu", weights_only=True)
    except Exception as e:  # noqa: BLE001 - any unpickling failure means a corrupt file
        first = (str(e).strip().splitlines() or [""])[0][:160]
        raise _fail(path, f"not a readable encoder file ({type(e).__name__}: {first})") from None
    if not isinstance(blob, dict) or "state" not in blob or "meta" not in blob:
        raise _fail(path, "not an encoder file (expected the keys 'state' and 'meta')")
    arch = blob["meta"].get("arch", {}) if isinstance(blob["meta"], dict) else {}
    try:
        net = PerceptionNet(
            feature_dim=int(arch["feature_dim"]), channels=tuple(arch["channels"]), image_size=tuple(arch["image_size"])
        )
        net.load_state_dict(blob["state"])
    except (KeyError, TypeError, ValueError, RuntimeError) as e:
        raise _fail(path, f"weights do not fit the encoder's architecture ({e})") from None
    bad = [name for name, t in net.state_dict().items() if t.is_floating_point() and not torch.isfinite(t).all()]
    if bad:
        raise _fail(path, f"weights hold NaN or infinite values ({', '.join(bad[:3])}); its features would be NaN")
    return FrozenEncoder(net, hashlib.sha256(raw).hexdigest(), dict(blob["meta"]), path)


@functools.lru_cache(maxsize=4)
def _load_cached(path: str, mtime_ns: int, size: int) -> FrozenEncoder:
    return read_encoder(path)


def load_encoder(path=None) -> FrozenEncoder:
    """The frozen encoder at ``path`` (default :data:`ENCODER_PATH`), loaded once per process
    (reloaded if the file changes)."""
    p = Path(path) if path is not None else ENCODER_PATH
    try:
        st = p.stat()
    except OSError:
        raise _fail(p, "encoder weights missing") from None
    return _load_cached(str(p), st.st_mtime_ns, st.st_size)
