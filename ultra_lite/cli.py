"""The ``ultra-lite`` command line.

Each layer contributes its sub-commands through a ``register(subparsers)`` function in its
``commands`` module, so that the CLI stays one thin file.
"""

from __future__ import annotations

import argparse
import importlib
import sys

COMMAND_MODULES = (
    "ultra_lite.envs.commands",  # bench env, demo
    "ultra_lite.algos.commands",  # train, transfer, evaluate, bench train
    "ultra_lite.experiments.commands",  # reproduce, report
    "ultra_lite.viz.commands",  # view, figures
    "ultra_lite.perception.commands",  # pretrain-encoder
)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="ultra-lite", description="ULTRA (CVPR 2020) on a laptop CPU.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as e:
            if e.name != name:
                raise
            continue
        module.register(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
