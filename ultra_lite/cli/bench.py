"""CLI: ``ultra-lite bench env|train|all`` (the simulator, ``envs.bench``, and the learner,
``algos.bench``). ``train``, ``transfer`` and ``evaluate`` act on a job of the sweep and are
``cli/experiments.py``'s.
"""

from __future__ import annotations

import argparse
from pathlib import Path


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"--num-envs={text!r}: expected a whole number >= 1")
    return value


def _bench(args) -> int:
    from ultra_lite.provenance import provenance, setup_torch, write_output_json

    setup_torch(1)
    results = {}
    if args.what in ("env", "all"):
        from ultra_lite.envs.bench import bench_env, format_report

        results["env"] = bench_env(args.scene, quick=args.quick)
        print(format_report(results["env"]))
    if args.what in ("train", "all"):
        from ultra_lite.algos.bench import bench_train
        from ultra_lite.algos.bench import format_report as fmt_train

        kw = {"perception": args.perception}
        if args.num_envs is not None:
            kw["num_envs"] = args.num_envs
        results["train"] = bench_train(quick=args.quick, **kw)
        print(fmt_train(results["train"]))
    if args.json:
        write_output_json(args.json, {"results": results, "provenance": provenance()})
    return 0


def register(sub) -> None:
    p = sub.add_parser("bench", help="speed benchmarks (env: the simulator; train: the learner)")
    p.add_argument("what", choices=["env", "train", "all"])
    p.add_argument("--scene", default=None, help="scene id (default: the largest training scene)")
    p.add_argument("--quick", action="store_true", help="shorter timings")
    p.add_argument("--json", type=Path, default=None, help="also write the figures to this JSON file")
    p.add_argument("--num-envs", type=_positive_int, default=None,
                   help="train: envs per update, B (default 32, what every training profile uses)")
    p.add_argument("--perception", choices=["features", "pixels"], default="features",
                   help="train: the learner on the frozen features (default) or on pixels through a conv encoder")
    p.set_defaults(func=_bench)
