"""``python -m instructor record | grade``: see :mod:`instructor`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m instructor", description=__doc__)
    sub = p.add_subparsers(dest="cmd", required=True)
    rp = sub.add_parser("record", help="the visible checks' expected values for their fixed inputs")
    rp.add_argument("modules", nargs="*", help="nb01 ... nb12 (default: all)")
    gp = sub.add_parser("grade", help="grade a folder of submitted notebooks with the hidden tests")
    gp.add_argument("submissions", type=Path, help="a folder holding the submitted .ipynb files (any depth)")
    gp.add_argument("--out", type=Path, default=Path("grades.csv"), help="the table (CSV; default grades.csv)")
    gp.add_argument("--seed", type=int, default=None, help="the hidden inputs' seed (default: drawn afresh)")
    gp.add_argument("--timeout", type=float, default=120.0, help="seconds one exercise's hidden test may take")
    args = p.parse_args(argv)
    if args.cmd == "record":
        from instructor.record import record

        for path in record(args.modules or None):
            print(f"wrote {path}")
        return 0
    from instructor.grade import grade_folder

    table = grade_folder(args.submissions, args.out, seed=args.seed, timeout=args.timeout)
    print(table.summary())
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
