"""``ultra-lite targets RESULTS_DIR ...``: Algorithm 1's settings against the kit's targets.

For the rows "ULTRA" and "ULTRA (Algorithm 1 as first written)" of each results directory: how
many seeds meet the skill target (two movers, a left and a right turner: ``skills.json``), the
curriculum target (r in [0.2, 0.8] on 30 % of the tasks, r = 0 on at most 25 %, the distance
rising: the jobs' ``meta_train.jsonl``), the 80 % of targets elsewhere and Reptile's drift, and
test Success against the same seed's untrained θ_0 (``--null``, a results directory of the same
meta-testing over θ_0) and against the hand-written skills (``--ceiling``, a results directory
with the row "Hand-written skills (frozen)"); then one line a job (``experiments.targets``).
Prints the two tables; ``--readme FILE --section NAME`` writes them between the README's
``<!-- NAME:start -->`` and ``<!-- NAME:end -->`` instead (``--check``: only say whether it is
up to date, exit 1 if not). ``--plot FILE`` (with ``--null``) also draws every setting's paired
differences from θ_0 in test Success and SPL, seed by seed, with the frozen-θ controls of
``--control DIR`` beside them (``viz.plots.plot_paired_differences``); ``--check`` draws nothing.
"""

from __future__ import annotations

from pathlib import Path


def cmd_targets(args) -> int:
    from ultra_lite.experiments.report import replace_section
    from ultra_lite.experiments.targets import paired_rows, settings_rows, targets_markdown

    if (args.plot or args.control) and not args.null:
        raise ValueError("--plot and --control need --null (the θ_0 results the differences are taken from)")
    if args.control and not args.plot:
        raise ValueError("--control is drawn by --plot FILE only")

    rows = settings_rows([Path(d) for d in args.results], null=Path(args.null) if args.null else None,
                         keys=[k.strip() for k in args.rows.split(",") if k.strip()])

    def text() -> str:
        return targets_markdown(rows, ceiling=Path(args.ceiling) if args.ceiling else None)

    if args.plot and not args.check:
        from ultra_lite.viz import plot_paired_differences, save_figure

        paired = paired_rows(rows, Path(args.null), [Path(c) for c in args.control])
        path = save_figure(plot_paired_differences(paired), args.plot, dpi=110, close=True)
        print(f"wrote {path}")

    if args.readme is None:
        if args.check:
            raise ValueError("--check needs --readme (and --section): it compares the README's section")
        print(text(), end="")
        return 0
    changed = replace_section(Path(args.readme), args.section, text, check=args.check)
    if args.check:
        print(f"{args.readme} ({args.section}): {'out of date' if changed else 'up to date'}")
        return 1 if changed else 0
    print(f"{'rewrote' if changed else 'unchanged'}: the {args.section} section of {args.readme}")
    return 0


def register(subparsers) -> None:
    from ultra_lite.experiments.targets import ALGORITHM1_ROWS

    p = subparsers.add_parser("targets", help="Algorithm 1's settings against the kit's targets (skills, curriculum, "
                                              "transfer), beside the untrained θ_0", description=__doc__)
    p.add_argument("results", nargs="+", metavar="RESULTS_DIR", help="results directories of `ultra-lite reproduce`")
    p.add_argument("--null", default=None, metavar="DIR",
                   help="a results directory of the same meta-testing over θ_0 (e.g. data/results/ref2m_theta0)")
    p.add_argument("--ceiling", default=None, metavar="DIR",
                   help="a results directory with the row 'Hand-written skills (frozen)' (e.g. data/results/ref2m)")
    p.add_argument("--rows", default=",".join(ALGORITHM1_ROWS),
                   help=f"comma-separated row keys to judge (default {','.join(ALGORITHM1_ROWS)})")
    p.add_argument("--readme", default=None, help="write the tables into this README's section instead of printing")
    p.add_argument("--section", default="targets", help="the README section (default targets)")
    p.add_argument("--check", action="store_true", help="with --readme: only say whether the section is up to date")
    p.add_argument("--plot", default=None, metavar="FILE",
                   help="also draw each setting's paired differences from --null in Success and SPL (PNG)")
    p.add_argument("--control", action="append", default=[], metavar="DIR",
                   help="a frozen-θ control to draw beside the settings (seed*/result.json; repeatable)")
    p.set_defaults(func=cmd_targets)
