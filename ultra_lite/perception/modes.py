"""The perception vocabulary, owned here: what a network sees (:data:`PERCEPTIONS`), and the env
observation each needs (:func:`observation_mode`). Every config's ``perception`` field, every
checkpoint's record and every env built for a network speak these words; the other layers import
them from here (``agents.core`` re-exports them). This module imports nothing."""

from __future__ import annotations

FEATURES, PIXELS = "features", "pixels"
PERCEPTIONS = (FEATURES, PIXELS)
"""What a network sees: the frozen pretrained features, or pixels through a conv encoder it learns."""

OBSERVATION = {FEATURES: "features", PIXELS: "rgb"}
"""Perception -> the env ``observation=`` that serves it."""


def check_perception(perception: str) -> str:
    """``perception`` if it is one of :data:`PERCEPTIONS`, else a ``ValueError`` naming it."""
    if perception not in PERCEPTIONS:
        raise ValueError(f"perception={perception!r}: expected 'features' (the frozen pretrained encoder's "
                         "per-pose features) or 'pixels' (a conv encoder learned from the RGB image)")
    return perception


def observation_mode(perception: str) -> str:
    """The env ``observation=`` a network of ``perception`` needs ("features" or "rgb")."""
    return OBSERVATION[check_perception(perception)]
