"""The hidden tests: what decides the grade.

Each exercise has a :class:`Spec`: the test (a function of the student's function and a seed),
the names the answer cell may assume (``preamble``), what in ``ultra_lite`` the answer may call
(:class:`Policy`), and its ``kind``:

* ``randomized`` — new inputs drawn from the seed each grading run (shapes, sizes and values), the
  reference solution run on them *after* the student's call; a value copied from a message, or
  hard-coded for the visible check's fixed inputs, does not pass;
* ``exhaustive`` — a design whose every input is checked (notebook 3's reach schedule, judged at
  each of the experiment's tasks): nothing is left to draw, and any function with the properties
  is an answer;
* ``fixed`` — the visible check's own cases, run here with the solutions live and the same guard
  (no delegation, no re-compiled reference): the fallback for an exercise that has no hidden test
  of its own (none has, today);
* ``manual`` — free text (notebook 3's interpretation): graded by a person, reported as such.

They run only in :mod:`instructor.sandbox`'s process (``python -m instructor grade``), never in
the student's kernel.
"""

from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import ultra_lite

KIT = str(Path(ultra_lite.__file__).resolve().parent)
PREAMBLE = "import copy\nimport math\nimport numpy as np\nimport torch\nfrom torch import nn\n"

ENV_CODE = ("envs/", "world/", "render/", "perception/")
"""What an answer that steps an env or walks a graph goes through."""


@dataclass(frozen=True)
class Policy:
    """What an answer may call in ``ultra_lite``: ``kit`` is a tuple of paths under ``ultra_lite/``
    (files or folders); everything else there is refused, and always ``ultra_lite/exercises/``.
    ``refuse`` names functions refused even inside the allowed paths (``"graph.py:distance_to"``);
    ``forbid_c`` names C functions refused wherever they are reached from (``"lerp"``)."""

    kit: tuple[str, ...] = ()
    refuse: tuple[str, ...] = ()
    forbid_c: tuple[str, ...] = ()

    def refuses(self, code) -> str | None:
        filename = code.co_filename
        if not filename.startswith(KIT):
            return None
        rel = filename[len(KIT) + 1:]
        what = f"{code.co_name} (ultra_lite/{rel})"
        if any(_names(rel, code.co_name, r) for r in self.refuse):
            return f"the answer calls {what}, which computes what the exercise asks — write it yourself"
        if any(_names(rel, code.co_name, k) for k in self.kit):
            return None
        if rel.startswith("exercises/"):
            return f"the answer calls {what}: the course's own checks and references are off limits"
        return f"the answer calls {what}; this exercise is answered without the kit's functions"

    def refuses_c(self, fn) -> str | None:
        name = getattr(fn, "__name__", "")
        if name in self.forbid_c:
            return f"the answer calls {name}, which computes what the exercise asks — write it yourself"
        return None


def _names(rel: str, name: str, entry: str) -> bool:
    """``entry`` is a path prefix (``"world/"``) or ``"file.py:function"``."""
    if ":" in entry:
        path, fn = entry.split(":")
        return rel.endswith(path) and name == fn
    return rel.startswith(entry)


@dataclass(frozen=True)
class Spec:
    notebook: str
    name: str
    test: Callable
    kind: str
    policy: Policy = field(default_factory=Policy)
    preamble: str = PREAMBLE


_REGISTRY: dict[tuple[str, str], Spec] = {}


def hidden(notebook: str, name: str, policy: Policy | None = None, preamble: str = PREAMBLE, kind: str = "randomized"):
    """Register a hidden test ``test(student, seed) -> CheckResult``."""

    def wrap(fn):
        _REGISTRY[(notebook, name)] = Spec(notebook, name, fn, kind, policy or Policy(), preamble)
        return fn

    return wrap


PREAMBLES = {
    "01": PREAMBLE + "from ultra_lite.world.lattice import HEADING_STEPS, Action, LatticePose\n",
    "09": PREAMBLE + "from ultra_lite.experiments.tables import METRICS\n",
    "08": PREAMBLE + "from ultra_lite.experiments.tables import METRICS\n",
}


def _fixed(notebook: str, name: str) -> Spec:
    checks = importlib.import_module(f"ultra_lite.exercises.nb{notebook}")
    check = getattr(checks, f"check_{name}")
    kind = "manual" if name == "interpretation" else "fixed"

    def test(student, seed):
        return check(student)

    return Spec(notebook, name, test, kind, Policy(), PREAMBLES.get(notebook, PREAMBLE))


def notebook_preamble(notebook: str) -> str:
    """The names an answer may assume, from the instructor's source of the notebook: the imports
    and the function and class definitions of its first code cell and of its Exercises section
    (never its exercise cells). What runs is the source's, not the submission's."""
    import ast

    import jupytext

    root = Path(__file__).resolve().parents[2]
    src = next((root / "notebooks").glob(f"{notebook}_*.py"))
    cells = jupytext.read(src, fmt="py:percent").cells
    first = next(i for i, c in enumerate(cells) if c.cell_type == "code")
    start = next((i for i, c in enumerate(cells) if c.cell_type == "markdown"
                  and any(line.startswith("## Exercises") for line in c.source.splitlines())), len(cells))
    chosen = [cells[first]] + [c for c in cells[start:] if c.cell_type == "code"
                               and "exercise" not in c.metadata.get("tags", [])]
    parts = []
    for cell in chosen:
        code = "\n".join(line for line in cell.source.splitlines() if not line.lstrip().startswith(("%", "!")))
        try:
            tree = ast.parse(code)
        except SyntaxError:
            continue
        for node in tree.body:
            if isinstance(node, (ast.Import, ast.ImportFrom, ast.FunctionDef, ast.ClassDef)):
                parts.append(ast.get_source_segment(code, node))
    return "\n".join(parts) + "\n"


def spec(notebook: str, name: str) -> Spec:
    importlib.import_module(f"instructor.hidden.nb{notebook}") if _has_module(notebook) else None
    found = _REGISTRY.get((notebook, name))
    found = found if found is not None else _fixed(notebook, name)
    return dataclasses.replace(found, preamble=found.preamble + notebook_preamble(notebook))


def _has_module(notebook: str) -> bool:
    return (Path(__file__).parent / f"nb{notebook}.py").exists()


def solution(notebook: str):
    """The instructor's reference solutions of one notebook (imported after the student's call)."""
    return importlib.import_module(f"instructor.solutions.nb{notebook}")
