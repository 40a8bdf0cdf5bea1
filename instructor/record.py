"""Record the visible checks' expected values: every check run once on its reference solution
with the solutions live, what they returned kept per notebook in
``ultra_lite/exercises/expected/nbNN.pt`` (the checks' inputs are fixed, so these are values, not
code)."""

from __future__ import annotations

import importlib
import inspect
import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def record(modules: list[str] | None = None) -> list[Path]:
    import torch

    from ultra_lite.exercises import reference

    torch.set_num_threads(1)
    names = modules or sorted(p.stem for p in (ROOT / "instructor" / "solutions").glob("nb[0-9][0-9]*.py"))
    written = []
    previous = os.environ.pop("ULTRA_LITE_STRICT_CHECKS", None)
    reference.set_mode("record")
    try:
        for module in names:
            checks = importlib.import_module(f"ultra_lite.exercises.{module}")
            solutions = importlib.import_module(f"instructor.solutions.{module}")
            for name, check in inspect.getmembers(checks, inspect.isfunction):
                if not name.startswith("check_") or check.__module__ != checks.__name__:
                    continue
                answer = getattr(solutions, name[len("check_"):], None)
                if answer is None:
                    raise SystemExit(f"instructor/solutions/{module}.py has no {name[len('check_'):]} for {name}")
                result = check(answer)
                if not result:
                    raise SystemExit(f"the reference solution fails its own check while recording: {result}")
            written.append(reference.save_recorded(module))
    finally:
        reference.set_mode("replay")
        if previous is not None:
            os.environ["ULTRA_LITE_STRICT_CHECKS"] = previous
    return written
