"""Frozen, pretrained perception: the encoder every agent shares, and the per-pose feature cache.

The layer sits between ``render`` (which it reads) and ``envs`` (which serve its features as
observations); see docs/design.md.
"""

from .encoder import (
    ENCODER_PATH,
    FEATURE_DIM,
    EncoderError,
    FrozenEncoder,
    PerceptionNet,
    load_encoder,
    read_encoder,
    save_encoder,
)

__all__ = [
    "ENCODER_PATH",
    "FEATURE_DIM",
    "EncoderError",
    "FrozenEncoder",
    "PerceptionNet",
    "load_encoder",
    "read_encoder",
    "save_encoder",
]
