"""Task and episode specifications: small frozen dataclasses handed to the envs."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

from ultra_lite.world.scene import DATA_DIR

Pose = tuple[float, float, int, int]
"""``(x, y, heading, horizon)`` in metres and degrees."""

TRAIN_MAX_STEPS = 50
"""Episode cap in training (meta-training and meta-testing), about SAVN's 50-step rollouts."""
EVAL_MAX_STEPS = 100
"""Episode cap in evaluation (SAVN: 100; its 200 for living rooms is not used: our rooms are small)."""
REWARD_SUCCESS = 5.0
REWARD_STEP = -0.01

EPISODES_DIR = DATA_DIR / "episodes"


@dataclass(frozen=True)
class ImageGoalTask:
    """A meta-training task (s_0, s*, o*): start pose, target pose; the goal is the image at s*."""

    scene: str
    start: Pose
    target: Pose


@dataclass(frozen=True)
class ObjectGoalEpisode:
    """A fixed object-goal evaluation episode: start pose, target class, L (poses, start included)."""

    scene: str
    category: str
    start: Pose
    target: str
    L: int


def save_episodes(path: str | Path, episodes: list[ObjectGoalEpisode], meta: dict) -> None:
    from ultra_lite.provenance import atomic_write_text

    body = {"meta": meta, "episodes": [asdict(e) for e in episodes]}
    atomic_write_text(path, json.dumps(body, indent=0) + "\n")


def load_episodes(split: str, episodes_dir: Path = EPISODES_DIR) -> list[ObjectGoalEpisode]:
    """The fixed evaluation episodes of ``val`` or ``test``."""
    path = Path(episodes_dir) / f"{split}.json"
    if not path.is_file():
        known = sorted(p.stem for p in Path(episodes_dir).glob("*.json"))
        raise ValueError(f"split={split!r}: no fixed episodes (have: {known})")
    out = []
    for k, e in enumerate(json.loads(path.read_text())["episodes"]):
        try:
            out.append(ObjectGoalEpisode(e["scene"], e["category"], tuple(e["start"]), e["target"], int(e["L"])))
        except (KeyError, TypeError) as err:
            raise ValueError(f"{path}: episodes[{k}]: malformed ({err!r})") from None
    return out
