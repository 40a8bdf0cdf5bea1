"""CLI: ``ultra-lite train ultra``, ``ultra-lite transfer``, ``ultra-lite evaluate`` and
``ultra-lite bench env|train|all`` (the simulator, ``envs.bench``, and the learner, ``algos.bench``).
"""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict
from pathlib import Path

from ultra_lite.cli import out_dir_arg, out_file_arg, seed_arg
from ultra_lite.runs import PROFILES


def _run_dir_arg(text: str) -> Path:
    """argparse type of ``transfer --from``: a run directory of ``ultra-lite train ultra``."""
    path = out_dir_arg(text)
    if not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r}: no such run directory")
    if not (path / "config.json").is_file():
        raise argparse.ArgumentTypeError(f"{text!r}: not a run directory (no config.json; make one with "
                                         "`ultra-lite train ultra --out DIR`)")
    return path


def _count_arg(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if n < 0:
        raise argparse.ArgumentTypeError(f"{n}: must be at least 0")
    return n


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"--num-envs={text!r}: expected a whole number >= 1")
    return value


def _bench(args) -> int:
    from ultra_lite.provenance import atomic_write_json, provenance, setup_torch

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
        atomic_write_json(args.json, {"results": results, "provenance": provenance()})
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


    p = sub.add_parser("train", help="meta-train ULTRA (Algorithm 1), then transfer to object-goal navigation")
    p.add_argument("method", choices=["ultra"], help="what to train")
    p.add_argument("--profile", choices=sorted(PROFILES), default="quick", help="smoke: seconds; quick: minutes; full: tens of minutes")
    p.add_argument("--seed", type=seed_arg, default=0, help="the run's seed (0 to 2**32 - 1; default 0)")
    p.add_argument("--out", type=out_dir_arg, default=None,
                   help="run directory (default runs/ultra_PROFILE_sSEED); an existing one is resumed")
    p.add_argument("--no-transfer", action="store_true", help="stop after meta-training")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=_train)

    p = sub.add_parser("transfer", help="freeze θ of a meta-trained run, train a new master on object goals, evaluate")
    p.add_argument("--from", dest="source", type=_run_dir_arg, required=True, help="run directory of `ultra-lite train ultra`")
    p.add_argument("--profile", choices=sorted(PROFILES), default=None, help="transfer settings (default: the run's)")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=_transfer)

    p = sub.add_parser("evaluate", help="score a policy checkpoint on the fixed episodes of a split")
    p.add_argument("--checkpoint", type=Path, required=True, help="a policy checkpoint (e.g. DIR/checkpoints/transfer_best.pt)")
    p.add_argument("--split", choices=["val", "test"], default="val")
    p.add_argument("--seed", type=seed_arg, default=0, help="seed of the action sampling (0 to 2**32 - 1; default 0)")
    p.add_argument("--limit", type=_count_arg, default=0, help="evaluate an evenly spaced subset of this many episodes")
    p.add_argument("--json", type=out_file_arg, default=None, help="write summary, per-category figures and records here")
    p.set_defaults(func=_evaluate)


def _print_summary(name: str, ev: dict) -> None:
    s = ev["summary"]
    print(f"{name}: Success {s['success_all']:.2f}  SPL {s['spl_all']:.2f}  |  L>=5: Success {s['success_l5']:.2f}  "
          f"SPL {s['spl_l5']:.2f}  (n={s['n_all']}, n_L>=5={s['n_l5']})")
    for cat, c in ev["by_category"].items():
        print(f"  {cat:12s} Success {c['success_all']:6.2f}  SPL {c['spl_all']:6.2f}  (n={c['n_all']})")


def _run_transfer(out: Path, transfer_cfg, progress: bool) -> dict:
    from ultra_lite.algos.transfer import evaluate, load_policy, train_master, write_results
    from ultra_lite.algos.ultra import load_meta_theta, make_learner, meta_checkpoint_path
    from ultra_lite.runs import MetaTrainConfig, config_from_dict, seeded

    body = json.loads((out / "config.json").read_text())
    mcfg = config_from_dict(MetaTrainConfig, body["meta_train"])
    ckpt = meta_checkpoint_path(out)
    if ckpt is None:
        raise FileNotFoundError(f"{out}: no meta-training checkpoint (run `ultra-lite train ultra --out {out}` first)")
    policy = make_learner(mcfg, seeded(mcfg.seed, 0)[1])
    load_meta_theta(ckpt, policy)
    train_master(policy, transfer_cfg, out, progress=progress)
    best, _ = load_policy(out / "checkpoints" / "transfer_best.pt")
    results = {}
    for split in ("val", "test"):
        ev = evaluate(best, split, num_envs=transfer_cfg.eval_envs, seed=transfer_cfg.seed, progress=progress)
        write_results(out, split, ev)
        _print_summary(split, ev)
        results[split] = ev["summary"]
    return results


def _train(args) -> int:
    from ultra_lite.algos.ultra import meta_train
    from ultra_lite.provenance import check_output_path
    from ultra_lite.runs import RunDir, check_run_dir, locked, make_config

    cfg = make_config(args.profile, args.seed)
    out = check_run_dir(check_output_path(args.out or Path("runs") / f"ultra_{args.profile}_s{args.seed}"))
    run, extra = RunDir(out), {"profile": cfg.profile, "seed": cfg.seed}
    with locked(out):  # one writer at a time (runs.acquire_lock)
        # Every stage this command runs is checked before the first write: a refused resume changes nothing.
        run.check("transfer_settings", cfg.transfer, extra)
        run.check("meta_train", cfg.meta_train)
        if not args.no_transfer:
            run.check("transfer", cfg.transfer)
        run.init("transfer_settings", cfg.transfer, extra=extra)
        print(json.dumps(asdict(cfg.meta_train), indent=1))
        meta_train(cfg.meta_train, out, progress=not args.quiet)
        _print_curriculum(run.read_log("meta_train"))
        if not args.no_transfer:
            _run_transfer(out, cfg.transfer, progress=not args.quiet)
    print(f"run directory: {out}")
    return 0


def _print_curriculum(log: list[dict], chunks: int = 5) -> None:
    """Generator steps, distance and r over the run, in a few chunks (the curriculum)."""
    if not log:
        return
    import numpy as np

    print("curriculum (tasks: generator steps / distance s0->s* / learner success rate r):")
    for part in np.array_split(np.arange(len(log)), min(chunks, len(log))):
        recs = [log[i] for i in part]
        print(f"  tasks {part[0]:4d}-{part[-1]:4d}: steps {np.mean([r['generator/steps'] for r in recs]):5.1f}  "
              f"distance {np.mean([r['generator/distance'] for r in recs]):5.1f}  "
              f"r {np.mean([r['learner/success_rate'] for r in recs]):.2f}")


def _transfer(args) -> int:
    from ultra_lite.runs import RunDir, TransferConfig, config_from_dict, locked, make_config

    run = RunDir(args.source)
    with locked(args.source):  # one writer at a time (runs.acquire_lock)
        body = run.read_config()
        if "meta_train" not in body:
            raise ValueError(f"{args.source}: not a run of `ultra-lite train ultra` (its config.json has no meta_train "
                             "settings)")
        if args.profile:
            cfg = make_config(args.profile, body.get("seed", 0)).transfer
        elif "transfer_settings" in body:
            cfg = config_from_dict(TransferConfig, body["transfer_settings"])
        else:
            cfg = make_config(body.get("profile", "quick"), body.get("seed", 0)).transfer
        run.check("transfer", cfg)  # before any work: a refused resume changes nothing
        _run_transfer(args.source, cfg, progress=not args.quiet)
    return 0


def _evaluate(args) -> int:
    from ultra_lite.algos.transfer import evaluate, load_policy
    from ultra_lite.provenance import atomic_write_json, provenance, setup_torch

    setup_torch()
    policy, meta = load_policy(args.checkpoint)
    ev = evaluate(policy, args.split, seed=args.seed, limit=args.limit, progress=True)
    _print_summary(args.split, ev)
    if args.json:
        atomic_write_json(args.json, {**ev, "checkpoint": str(args.checkpoint), "provenance": provenance()})
    return 0
