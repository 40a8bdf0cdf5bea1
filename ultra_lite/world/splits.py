"""The scene splits of the paper (Section 4.1; docs/design.md, "The world"), frozen in data/splits.json.

Per category the 30 rooms are shuffled with a fixed seed, then dealt out: 15 to ``meta_train``
(no object labels are used there), 5 each to ``train``, ``val`` and ``test``. The 10 apartments
form their own split, ``apartments``, for long-horizon exercises beyond the paper.
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import numpy as np

from .scene import CATEGORIES, DATA_DIR

SPLITS_PATH = DATA_DIR / "splits.json"
SPLIT_SEED = 2020
SPLIT_SIZES = (("meta_train", 15), ("train", 5), ("val", 5), ("test", 5))
"""Scenes per category in each split, in dealing order."""
SPLIT_NAMES = tuple(name for name, _ in SPLIT_SIZES) + ("apartments",)
_PER_CATEGORY = 30
_APARTMENTS = 10


class SplitError(ValueError):
    """An unknown split name or a malformed splits file."""


def make_splits(seed: int = SPLIT_SEED) -> dict[str, list[str]]:
    """The splits as ``{name: [scene id, ...]}``; ids sorted within each split."""
    rng = np.random.default_rng(seed)
    out: dict[str, list[str]] = {name: [] for name in SPLIT_NAMES}
    for category in CATEGORIES:
        order = rng.permutation(_PER_CATEGORY)
        start = 0
        for name, size in SPLIT_SIZES:
            out[name] += [f"{category}_{int(k):02d}" for k in order[start : start + size]]
            start += size
    out["apartments"] = [f"apartment_{k:02d}" for k in range(_APARTMENTS)]
    return {name: sorted(ids) for name, ids in out.items()}


def splits_json(splits: dict[str, list[str]]) -> str:
    """Canonical text of data/splits.json."""
    return json.dumps(splits, indent=1) + "\n"


def write_splits(path: Path = SPLITS_PATH) -> Path:
    path = Path(path)
    path.write_text(splits_json(make_splits()))
    return path


@lru_cache(maxsize=4)
def load_splits(path: Path = SPLITS_PATH) -> dict[str, tuple[str, ...]]:
    """Read and check data/splits.json: every split present, a list of scene-id strings."""
    path = Path(path)
    if not path.is_file():
        raise SplitError(f"{path}: splits file not found")
    try:
        raw = json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise SplitError(f"{path}: not valid JSON (line {e.lineno}: {e.msg})") from None
    if not isinstance(raw, dict):
        raise SplitError(f"{path}: expected an object of splits, got {type(raw).__name__}")
    out = {}
    for name in SPLIT_NAMES:
        ids = raw.get(name)
        if not isinstance(ids, list) or not all(isinstance(s, str) for s in ids):
            raise SplitError(f"{path}: field {name!r}: expected a list of scene ids, got {ids!r}")
        out[name] = tuple(ids)
    return out


def split_scenes(name: str, path: Path = SPLITS_PATH) -> list[str]:
    """Scene ids of split ``name`` (one of SPLIT_NAMES)."""
    splits = load_splits(Path(path))
    if name not in splits:
        raise SplitError(f"unknown split {name!r}: expected one of {', '.join(SPLIT_NAMES)}")
    return list(splits[name])


if __name__ == "__main__":
    print(f"wrote {write_splits()}")
