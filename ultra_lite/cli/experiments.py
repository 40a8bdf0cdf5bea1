"""``ultra-lite train``, ``transfer``, ``evaluate``, ``reproduce`` and ``report``: one pipeline.

``train METHOD --profile P --seed S --out DIR`` runs exactly one job of the sweep
(``experiments.methods.run_method``: pre-train, meta-test, test) into DIR, laid out as a
``reproduce`` job's ``OUT/runs/<method>__seed<S>/`` (``ultra_lite.records``); METHOD is any
registered key (every row of Tables 1 and 2, the K sweep, the perception ablation), P any
profile of ``experiments/profiles.py``. An existing DIR is resumed; ``--no-transfer`` stops after
pre-training. ``transfer DIR`` runs (or resumes) the meta-test and test phases of such a
directory whose pre-training is done. ``evaluate DIR --split val|test`` scores its
``transfer_best`` checkpoint on the job's own fixed episodes and sampling seed, so it prints the
figures of ``transfer_best.json`` (val) and ``test.json`` (test); ``--limit`` and ``--seed``
change them, and ``--checkpoint FILE`` scores a bare policy checkpoint instead.

``reproduce TABLE --profile P --seeds N --workers W --backend local|dask [--scheduler ADDR] --out DIR``
runs one job per (method, seed) (``experiments.runner``; resumable: rerun the same command after an
interruption; a job finished by other code or data is run again, its old files kept in
``DIR/stale/``), then writes into DIR: ``jobs/*.json`` (per-job results), ``table1.md``/``.csv`` and
``table2.md``/``.csv`` (for the tables whose rows were run), ``fig3_learning_curves.png``,
``fig5_k_sweep.png`` (when those jobs are there), ``summary.md`` and the skill report
(``skills.json``, ``skills.md``: ``ultra-lite skills``). It ends by printing the
tables beside the paper's numbers, the verdict on each of the paper's claims, the files it wrote,
and the sweep's wall time, the sum of its jobs' times and its parallel efficiency (the sum over
workers x wall time). With ``--backend dask`` the workers need the same code but no shared
filesystem: a worker that cannot see DIR runs its job in a scratch directory of its own and sends
the job's files back (``docs/cluster.md``).
``--pretrained-from SRC`` first copies each job's finished pre-training from the sweep SRC (the same
method and seed, made by this code with the same pre-training config: ``experiments.sharing``), so
that a profile with another meta-testing budget (``low``) meta-tests the θ that SRC's jobs did.

``report --results DIR --readme README.md`` rewrites the README's section between
``<!-- results:start -->`` and ``<!-- results:end -->`` from DIR (``experiments.report``);
``--section NAME`` writes between ``<!-- NAME:start -->`` and ``<!-- NAME:end -->`` instead, and
``--against OTHER`` adds each row's comparison with the same row in OTHER (another budget).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ultra_lite.cli import out_dir_arg, out_file_arg, seed_arg
from ultra_lite.configs import SET_HELP, overrides_dict, set_arg
from ultra_lite.experiments.profiles import PROFILES, get_profile
from ultra_lite.experiments.registry import METHODS, TABLES, get_method, methods_for


def _int_at_least(low: int):
    """argparse type of an integer ``>= low``."""
    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if n < low:
            raise argparse.ArgumentTypeError(f"{n}: must be at least {low}")
        return n

    return parse


_positive = _int_at_least(1)
_count = _int_at_least(0)


def _seed_count(text: str) -> tuple[int, ...]:
    """``--seeds N``: the seeds 0..N-1 (N >= 1); ``--seeds 3,4``: exactly those seeds (each >= 0,
    no repeats), e.g. to add seeds to a table whose first seeds were run by earlier code."""
    how = "--seeds N runs the seeds 0..N-1 (N >= 1); --seeds A,B,... runs exactly those"
    if "," in text:
        try:
            seeds = tuple(_count(part.strip()) for part in text.split(",") if part.strip())
        except argparse.ArgumentTypeError as e:
            raise argparse.ArgumentTypeError(f"--seeds {text!r}: {e}; {how}") from None
        if not seeds or len(set(seeds)) != len(seeds):
            raise argparse.ArgumentTypeError(f"--seeds {text!r}: give each seed once; {how}")
        return seeds
    try:
        return tuple(range(_positive(text)))
    except argparse.ArgumentTypeError as e:
        raise argparse.ArgumentTypeError(f"{e}; {how}") from None


def _run_dir_arg(text: str) -> Path:
    """argparse type of ``transfer DIR`` / ``evaluate DIR``: a run directory of ``ultra-lite train``."""
    path = out_dir_arg(text)
    if not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r}: no such run directory")
    if not (path / "config.json").is_file():
        raise argparse.ArgumentTypeError(f"{text!r}: not a run directory (no config.json; make one with "
                                         "`ultra-lite train METHOD --out DIR`)")
    return path


def _register_jobs(subparsers) -> None:
    p = subparsers.add_parser("train", help="run one job of the sweep: pre-train METHOD, meta-test, test",
                              description=__doc__.split("\n\n")[1])
    p.add_argument("method", choices=list(METHODS), metavar="METHOD",
                   help="a registered method key: " + ", ".join(METHODS))
    p.add_argument("--profile", choices=list(PROFILES), default="quick",
                   help="budget (experiments/profiles.py): " + ", ".join(PROFILES) + " (default quick)")
    p.add_argument("--seed", type=seed_arg, default=0, help="the job's seed (0 to 2**32 - 1; default 0)")
    p.add_argument("--out", type=out_dir_arg, default=None,
                   help="run directory (default runs/train/PROFILE/METHOD__seedSEED); an existing one is resumed")
    p.add_argument("--no-transfer", action="store_true", help="stop after pre-training")
    p.add_argument("--quiet", action="store_true", help="print only the result")
    p.add_argument("--set", dest="overrides", action="append", type=set_arg, default=[], metavar="S.F=V",
                   help=SET_HELP)
    p.set_defaults(func=cmd_train)

    p = subparsers.add_parser("transfer", help="meta-test (and test) a run directory whose pre-training is done")
    p.add_argument("run", type=_run_dir_arg, metavar="RUN_DIR", help="a run directory of `ultra-lite train`")
    p.add_argument("--quiet", action="store_true", help="print only the result")
    p.set_defaults(func=cmd_transfer)

    p = subparsers.add_parser("evaluate", help="score a run directory's transfer_best policy on val or test episodes")
    p.add_argument("run", type=_run_dir_arg, nargs="?", default=None, metavar="RUN_DIR",
                   help="a run directory of `ultra-lite train` or `reproduce` (its checkpoints/transfer_best.pt)")
    p.add_argument("--checkpoint", type=Path, default=None,
                   help="instead of RUN_DIR: a policy checkpoint (every episode of the split, seed 0 unless given)")
    p.add_argument("--split", choices=["val", "test"], default="val")
    p.add_argument("--seed", type=seed_arg, default=None,
                   help="seed of the action sampling (0 to 2**32 - 1; default: the job's, as in training)")
    p.add_argument("--limit", type=_count, default=0,
                   help="an evenly spaced subset of this many of the split's episodes (default: the job's)")
    p.add_argument("--json", type=out_file_arg, default=None, help="write summary, per-category figures and records here")
    p.set_defaults(func=cmd_evaluate)


def register(subparsers) -> None:
    _register_jobs(subparsers)
    p = subparsers.add_parser("reproduce", help="run a table's or figure's sweep and write its tables and figures",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("table", help=f"what to reproduce: {', '.join(TABLES)}")
    p.add_argument("--profile", default="quick", help=f"budget: {', '.join(PROFILES)} (default quick)")
    p.add_argument("--seeds", type=_seed_count, default=None, help="N: seeds 0..N-1; A,B,...: exactly those seeds (default: the profile's)")
    p.add_argument("--methods", default=None,
                   help="comma-separated method keys instead of the table's (valid: " + ", ".join(METHODS) + ")")
    p.add_argument("--workers", type=_positive, default=2,
                   help="parallel jobs: processes of the local pool or the dask LocalCluster (default 2; with "
                        "--scheduler the cluster has its own)")
    p.add_argument("--backend", default="local", help="local (process pool) or dask")
    p.add_argument("--scheduler", default=None, help="dask scheduler address (default: a LocalCluster)")
    p.add_argument("--out", type=out_dir_arg, default=None, help="output directory (default runs/<table>_<profile>)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--set", dest="overrides", action="append", type=set_arg, default=[], metavar="S.F=V",
                   help=SET_HELP)
    p.add_argument("--pretrained-from", default=None, metavar="SRC",
                   help="another reproduce directory whose jobs' finished pre-training (same method, seed, code and "
                        "pre-training config) this sweep's jobs meta-test instead of pre-training again "
                        "(experiments/sharing.py; e.g. --profile low from a ref2m sweep)")
    p.set_defaults(func=cmd_reproduce)

    r = subparsers.add_parser("report", help="write the README's Results section from a results directory")
    r.add_argument("--results", default="data/results/ref2m", help="a reproduce output directory")
    r.add_argument("--readme", default="README.md", help="the README to rewrite")
    r.add_argument("--check", action="store_true", help="only say whether the README is up to date (exit 1 if not)")
    r.add_argument("--section", default="results",
                   help="the README section to write, between <!-- SECTION:start --> and <!-- SECTION:end --> "
                        "(default results)")
    r.add_argument("--against", default=None, metavar="DIR",
                   help="another results directory (the same rows at another budget): compare each row both ran")
    r.set_defaults(func=cmd_report)


def _fail(msg: str) -> int:
    print(f"ultra-lite: error: {msg}", file=sys.stderr)
    return 2


def cmd_reproduce(args) -> int:
    from ultra_lite.experiments.methods import (
        check_sweep_overrides,
        job_encoder,
        overrides_tag,
        run_method,
        sweep_overrides,
    )
    from ultra_lite.experiments.report import console_report, write_outputs
    from ultra_lite.experiments.runner import Job, load_results, load_sweeps, run_sweep
    from ultra_lite.experiments.skills import write_sweep_skills
    from ultra_lite.provenance import check_output_path, code_fingerprint
    from ultra_lite.runs import check_run_dir, locked

    try:
        keys = methods_for(args.table)
        prof = get_profile(args.profile)
        if args.methods:
            keys = [get_method(k.strip()).key for k in args.methods.split(",") if k.strip()]
        if args.backend not in ("local", "dask"):
            raise ValueError(f"backend {args.backend!r} is not known; valid backends: local, dask")
        per_method = sweep_overrides(keys, prof, overrides_dict(args.overrides))
        tag = overrides_tag(overrides_dict(args.overrides)) and "_" + overrides_tag(overrides_dict(args.overrides))
        out = check_run_dir(check_output_path(args.out or f"runs/{args.table}_{prof.name}{tag}"), marker="jobs")
    except ValueError as e:
        return _fail(str(e))
    seeds = args.seeds or tuple(range(prof.default_seeds))
    # Longest first (pre-training, then meta-testing only, then Random), so that workers finish together.
    keys = sorted(keys, key=lambda k: (get_method(k).pretrain == "none", get_method(k).transfer == "none"))
    encoder = {k: job_encoder(get_method(k), prof) for k in keys}
    jobs = [Job(k, s, prof.name, tuple(per_method[k].items()), encoder[k]) for s in seeds for k in keys]
    named = "" if seeds == tuple(range(len(seeds))) else f" ({', '.join(map(str, seeds))})"
    print(f"reproduce {args.table}: {len(keys)} methods x {len(seeds)} seeds{named} = {len(jobs)} jobs, profile {prof.name}, "
          f"{args.workers} workers ({args.backend}), into {out}")
    with locked(out):  # one sweep at a time into `out` (experiments.runner, "One writer")
        check_sweep_overrides(out, jobs, code_fingerprint())
        if args.pretrained_from:
            err = _share_pretraining(Path(args.pretrained_from), out, jobs, code_fingerprint())
            if err:
                return err
        run_sweep(jobs, run_method, out, workers=args.workers, backend=args.backend, scheduler=args.scheduler,
                  progress=not args.no_progress)
        written = write_sweep_skills(out, progress=not args.no_progress)  # skills.json, skills.md (summary.md shows them)
        written += write_outputs(out, args.table)
    print()
    print(console_report(load_results(out)))
    print(f"files in {out}:")
    for path in written:
        print(f"  {path}")
    print(f"  {out / 'jobs'}/ (one result per job), {out / 'runs'}/ (their run directories)")
    print(sweep_timing(load_sweeps(out)[-1]))
    return 0


def _share_pretraining(src: Path, out: Path, jobs, fingerprint: str) -> int:
    """``--pretrained-from``: copy the jobs' pre-training from ``src`` (0, or the CLI's error code)."""
    from ultra_lite.experiments.sharing import share_pretraining

    try:
        copied = share_pretraining(src, out, jobs, fingerprint)
    except ValueError as e:
        return _fail(str(e))
    print(f"pre-training shared from {src}: {len(copied)} job(s){': ' + ', '.join(copied) if copied else ''}")
    return 0


def sweep_timing(record: dict) -> str:
    """The closing line of ``reproduce``: a sweep record's wall time, the sum of the times of the
    jobs it ran, and the parallel efficiency (``experiments.runner.efficiency``)."""
    from ultra_lite.experiments.runner import efficiency

    ran = record["jobs"] - record.get("already_done", 0)
    wall, n = record["wall_s"], record["workers"]
    if not ran:
        return f"sweep: {wall:.1f} s wall time; nothing to run, all {record['jobs']} jobs had finished earlier"
    eff = efficiency(record)
    job_s = record.get("job_s", 0.0)
    return (f"sweep: {wall / 60:.2f} min wall time; its {ran} jobs took {job_s / 60:.2f} min together on {n} "
            f"worker{'s' * (n != 1)}: parallel efficiency {eff:.0%}" if eff is not None else
            f"sweep: {wall / 60:.2f} min wall time, {ran} jobs (parallel efficiency: not recorded)")


def cmd_report(args) -> int:
    from ultra_lite.experiments.report import update_readme

    try:
        changed = update_readme(Path(args.results), Path(args.readme), check=args.check, section=args.section,
                                against=Path(args.against) if args.against else None)
    except (ValueError, FileNotFoundError) as e:
        return _fail(str(e))
    if args.check:
        print(f"{args.readme} ({args.section}): {'out of date' if changed else 'up to date'}")
        return 1 if changed else 0
    print(f"{'rewrote' if changed else 'unchanged'}: the {args.section} section of {args.readme}")
    return 0


# --------------------------------------------------------------------------- train, transfer, evaluate


def _print_summary(name: str, summary: dict, by_category: dict) -> None:
    s = summary
    print(f"{name}: Success {s['success_all']:.2f}  SPL {s['spl_all']:.2f}  |  L>=5: Success {s['success_l5']:.2f}  "
          f"SPL {s['spl_l5']:.2f}  (n={s['n_all']}, n_L>=5={s['n_l5']})")
    for cat, c in by_category.items():
        print(f"  {cat:12s} Success {c['success_all']:6.2f}  SPL {c['spl_all']:6.2f}  (n={c['n_all']})")


def _print_curriculum(log: list[dict], chunks: int = 5) -> None:
    """Generator steps, distance and r over Algorithm 1's tasks, in a few chunks (the curriculum)."""
    if not log:
        return
    import numpy as np

    print("curriculum (tasks: generator steps / distance s0->s* / learner success rate r):")
    for part in np.array_split(np.arange(len(log)), min(chunks, len(log))):
        recs = [log[i] for i in part]
        print(f"  tasks {part[0]:4d}-{part[-1]:4d}: steps {np.mean([r['generator/steps'] for r in recs]):5.1f}  "
              f"distance {np.mean([r['generator/distance'] for r in recs]):5.1f}  "
              f"r {np.mean([r['learner/success_rate'] for r in recs]):.2f}")


def _run_job(spec, prof, seed: int, out: Path, stop_after: str, quiet: bool, overrides=None) -> dict:
    """One job into ``out`` under its lock: every check before the first write (a refused resume
    changes nothing), then ``run_method``, as a ``reproduce`` job runs (``experiments.runner``)."""
    from ultra_lite.experiments.methods import job_config, run_method
    from ultra_lite.provenance import atomic_write_text, code_fingerprint
    from ultra_lite.records import FINGERPRINT, read_tasks
    from ultra_lite.runs import RunDir, locked

    config = job_config(spec, prof, seed, overrides)  # every check of the settings before the directory is made
    with locked(out):  # one writer at a time (runs.acquire_lock)
        body = RunDir(out).read_config()
        if body and "job" not in body:
            stages = sorted(k for k in body if k != "fingerprint")
            raise ValueError(f"{out / 'config.json'}: a run directory of another kind (its stages: {stages}), not "
                             "a job of `ultra-lite train` or `reproduce`; use a new --out")
        RunDir(out).check("job", config)
        if not quiet:
            print(f"{spec.key} ({spec.name}), profile {prof.name}, seed {seed}: pre-training "
                  f"{0 if spec.pretrain == 'none' else prof.pretrain_frames:,} frames, meta-testing "
                  f"{0 if spec.transfer == 'none' else prof.transfer_frames:,} frames, into {out}", flush=True)
        atomic_write_text(out / FINGERPRINT, code_fingerprint() + "\n")
        res = run_method(spec.key, seed, prof.name, out, stop_after=stop_after, overrides=overrides)
    if not quiet:
        _print_curriculum(read_tasks(out))
    if "metrics" in res:
        _print_summary("test", res["metrics"], res.get("per_category", {}))
    print(f"run directory: {out}")
    return res


def cmd_train(args) -> int:
    from ultra_lite.experiments.methods import job_profile, overrides_tag, resolve_overrides
    from ultra_lite.provenance import check_output_path
    from ultra_lite.runs import check_run_dir

    spec = get_method(args.method)
    prof = job_profile(spec, get_profile(args.profile))
    overrides = resolve_overrides(spec, prof, overrides_dict(args.overrides), args.seed)
    tag = overrides_tag(overrides) and "__" + overrides_tag(overrides)
    default = Path("runs") / "train" / prof.name / f"{spec.key}__seed{args.seed}{tag}"
    out = check_run_dir(check_output_path(args.out or default))
    _run_job(spec, prof, args.seed, out, "pretrain" if args.no_transfer else "test", args.quiet, overrides)
    return 0


def cmd_transfer(args) -> int:
    from ultra_lite.experiments.methods import job_of, job_overrides
    from ultra_lite.records import PRETRAIN_FINAL, checkpoint_path

    spec, prof, seed = job_of(args.run)
    if spec.pretrain != "none" and not checkpoint_path(args.run, PRETRAIN_FINAL).with_suffix(".json").is_file():
        raise FileNotFoundError(f"{args.run}: no pre-training checkpoint (checkpoints/{PRETRAIN_FINAL}.pt); run "
                                f"`ultra-lite train {spec.key} --profile {prof.name} --seed {seed} --out {args.run}` "
                                "first")
    _run_job(spec, prof, seed, Path(args.run), "test", args.quiet, job_overrides(args.run))
    return 0


def cmd_evaluate(args) -> int:
    from ultra_lite.algos.transfer import evaluate, fixed_subset, load_policy
    from ultra_lite.envs.tasks import load_episodes
    from ultra_lite.provenance import provenance, setup_torch, write_output_json

    setup_torch()
    if (args.run is None) == (args.checkpoint is None):
        raise ValueError("evaluate: give a run directory or --checkpoint FILE (one of the two)")
    if args.checkpoint is not None:
        policy, _ = load_policy(args.checkpoint)
        source, kw = str(args.checkpoint), {}
        episodes, seed = fixed_subset(load_episodes(args.split), args.limit), args.seed or 0
    else:
        from ultra_lite.experiments.methods import job_of, split_protocol
        from ultra_lite.records import TRANSFER_BEST, checkpoint_path

        spec, prof, job_seed = job_of(args.run)
        episodes, seed = split_protocol(prof, job_seed, args.split)
        if args.limit:
            episodes = fixed_subset(load_episodes(args.split), args.limit)
        if args.seed is not None:
            seed = args.seed
        kw = {"num_envs": prof.eval_envs, "image_size": prof.image_size}
        if spec.policy == "random":
            from ultra_lite.algos.baselines import RandomPolicy

            policy, source = RandomPolicy(), f"{args.run} (the random policy)"
        else:
            ckpt = checkpoint_path(args.run, TRANSFER_BEST)
            if not ckpt.is_file():
                raise FileNotFoundError(f"{args.run}: no {TRANSFER_BEST} checkpoint yet (meta-testing has not "
                                        f"validated; `ultra-lite transfer {args.run}` runs it)")
            policy, _ = load_policy(ckpt)
            source = str(ckpt)
    ev = evaluate(policy, episodes, seed=seed, progress=True, **kw)
    _print_summary(args.split, ev["summary"], ev["by_category"])
    if args.json:
        write_output_json(args.json, {**ev, "checkpoint": source, "split": args.split, "seed": seed,
                                      "provenance": provenance()})
    return 0
