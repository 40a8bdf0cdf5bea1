"""``ultra-lite skills RUN_OR_RESULTS_DIR``: the skill report (``experiments.skills``).

For each job's θ under the directory (a sweep's results directory or one job's run directory),
each sub-policy run alone on fixed poses of the meta-test scenes: its action mix, its
displacement, net rotation and blocked moves over N and 40 steps, and which are movers, left and
right turners and lookers, beside the same for the run's untrained θ_0. Prints one line a θ and
writes ``DIR/skills.json`` and ``DIR/skills.md`` (``--no-write``: print only; ``--json FILE``:
the report to another file as well; ``--out OTHER``: the two files into the directory OTHER
instead, e.g. the committed copy of a sweep whose checkpoints stay in the sweep's own directory).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ultra_lite.cli import out_dir_arg, out_file_arg


def _positive(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"{n}: must be at least 1")
    return n


def cmd_skills(args) -> int:
    from ultra_lite.experiments.skills import console_summary, skill_report, write_skill_report
    from ultra_lite.provenance import atomic_write_json, setup_torch

    if args.out is not None and args.no_write:
        raise ValueError(f"--out {args.out} with --no-write: the one writes skills.json / skills.md, the other does not")
    setup_torch()
    t0 = time.perf_counter()
    report = skill_report(Path(args.path), scenes=args.scenes, starts_per_scene=args.starts_per_scene,
                          probes_per_scene=args.probes_per_scene, long_steps=args.steps, progress=not args.no_progress)
    wall = time.perf_counter() - t0
    print(console_summary(report) or "no job with sub-policies to measure")
    p = report["probe"]
    if p:
        print(f"measured on {len(p['scenes'])} scenes, {p['probe_poses']} probe poses, {p['starts']} level starts "
              f"in {wall:.1f} s")
    if args.out is not None:
        Path(args.out).mkdir(parents=True, exist_ok=True)
    written = [] if args.no_write else write_skill_report(Path(args.out or args.path), report)
    if args.json:
        atomic_write_json(args.json, report)
        written.append(args.json)
    for path in written:
        print(f"wrote {path}")
    return 0


def register(subparsers) -> None:
    from ultra_lite.algos.skills import LONG_STEPS, PROBES_PER_SCENE, SKILL_SCENES, STARTS_PER_SCENE

    p = subparsers.add_parser("skills", help="what each sub-policy of each job's θ does run alone (skills.json, skills.md)",
                              description=__doc__)
    p.add_argument("path", metavar="RUN_OR_RESULTS_DIR",
                   help="a results directory of `ultra-lite reproduce` (jobs/, runs/) or a job's run directory")
    p.add_argument("--scenes", default=",".join(SKILL_SCENES),
                   help="comma-separated splits or scene ids (default: the meta-test scenes, "
                        f"{','.join(SKILL_SCENES)})")
    p.add_argument("--starts-per-scene", type=_positive, default=STARTS_PER_SCENE,
                   help=f"level starts per scene (default {STARTS_PER_SCENE})")
    p.add_argument("--probes-per-scene", type=_positive, default=PROBES_PER_SCENE,
                   help=f"probe poses per scene for the action mix (default {PROBES_PER_SCENE})")
    p.add_argument("--steps", type=_positive, default=LONG_STEPS, help=f"length of the long run (default {LONG_STEPS})")
    p.add_argument("--no-write", action="store_true", help="print only; do not write skills.json / skills.md")
    p.add_argument("--out", type=out_dir_arg, default=None,
                   help="write skills.json / skills.md into this directory instead of RUN_OR_RESULTS_DIR")
    p.add_argument("--json", type=out_file_arg, default=None, help="also write the report to this file")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_skills)
