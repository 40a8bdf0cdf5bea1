"""CLI: ``ultra-lite pretrain-encoder`` (rebuild the frozen encoder; :mod:`ultra_lite.perception.pretrain`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _whole(name: str, lo: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = lo - 1
        if value < lo:
            raise argparse.ArgumentTypeError(f"{name}={text!r}: expected a whole number >= {lo}")
        return value

    return parse


def register(sub) -> None:
    from ultra_lite.perception.pretrain import DEFAULT_OUT, PretrainConfig

    d = PretrainConfig()
    p = sub.add_parser(
        "pretrain-encoder",
        help="rebuild the frozen perception encoder (data/perception/) on the pretraining world",
        description="Render labelled frames of the pretraining world (generated rooms no split uses), train the "
        "perception encoder on them, score it on the val-split scenes, and write encoder.pt, config.json, "
        "train_log.jsonl and metrics.json atomically.",
    )
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output directory (default data/perception/)")
    p.add_argument("--scenes", type=_whole("--scenes", 4), default=d.scenes,
                   help=f"pretraining scenes, a multiple of 4 (default {d.scenes})")
    p.add_argument("--frames", type=_whole("--frames", 1), default=d.frames, help=f"training frames (default {d.frames})")
    p.add_argument("--epochs", type=_whole("--epochs", 1), default=d.epochs, help=f"passes over the frames (default {d.epochs})")
    p.add_argument("--seed", type=_whole("--seed", 0), default=d.seed, help=f"seed of poses, weights and minibatches (default {d.seed})")
    p.add_argument("--val-poses", type=_whole("--val-poses", 0), default=d.val_poses_per_scene,
                   help="poses scored per val scene (default 0: every pose)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_pretrain)


def _pretrain(args) -> int:
    from ultra_lite.perception.pretrain import PretrainConfig, PretrainError, pretrain_encoder
    from ultra_lite.provenance import setup_torch

    setup_torch(1)
    try:
        cfg = PretrainConfig(scenes=args.scenes, frames=args.frames, epochs=args.epochs, seed=args.seed,
                             val_poses_per_scene=args.val_poses).check()
    except PretrainError as e:
        print(f"ultra-lite pretrain-encoder: error: {e}", file=sys.stderr)
        return 2
    pretrain_encoder(args.out, cfg, show_progress=not args.quiet)
    return 0
