"""CLI: ``ultra-lite demo``. (``ultra-lite bench`` lives in ``cli/bench.py``: it times the learner too.)"""

from __future__ import annotations

import json
from pathlib import Path


def register(sub) -> None:
    p = sub.add_parser("demo", help="walk one object-goal episode along its shortest path; print L and SPL; write PNGs")
    p.add_argument("--scene", default="kitchen_00")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=Path("runs/demo"))
    p.set_defaults(func=_demo)


def _demo(args) -> int:
    from ultra_lite.envs.demo import run_demo

    res = run_demo(args.scene, seed=args.seed, out_dir=args.out)
    print(json.dumps({k: v for k, v in res.items() if k != "images"}, indent=1))
    return 0
