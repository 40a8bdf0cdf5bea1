"""Grade a folder of submitted notebooks with the hidden tests and write a table.

``python -m instructor grade SUBMISSIONS --out grades.csv`` (or ``make grade
SUBMISSIONS=...``) finds every ``NN_name.ipynb`` under ``SUBMISSIONS`` (any depth: nbgrader's
``submitted/<student>/<assignment>/`` layout, or one folder per student, or loose files), reads
each answer cell — the cell whose nbgrader ``grade_id`` is ``NN-name`` in the release, else the
cell tagged ``exercise`` that defines ``name`` — and runs that exercise's hidden test on it in a
process of its own (:mod:`instructor.sandbox`). The student is the name of the folder right
under ``SUBMISSIONS`` (the file's stem for loose files).

The table has one row per student, notebook and exercise: ``student, notebook, exercise, kind,
status, points, message``; ``points`` is 1 for a pass, else 0 (``manual`` exercises are left
blank for a person to grade).
"""

from __future__ import annotations

import ast
import csv
import json
import os
import re
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import nbformat

ROOT = Path(__file__).resolve().parents[1]
FIELDS = ("student", "notebook", "exercise", "kind", "status", "points", "message")
_NUMBER = re.compile(r"[0-9][0-9][a-z]?")


def course_paths(folder: Path, suffix: str, recursive: bool = False) -> list[Path]:
    """The course's ``NN_name`` (and ``NNb_name``, notebook 4b's kind) files with ``suffix`` in
    ``folder`` (``recursive``: at any depth, checkpoints left out), sorted."""
    found = (folder.rglob if recursive else folder.glob)(f"[0-9][0-9]*_*{suffix}")
    return sorted(p for p in found if _NUMBER.fullmatch(p.stem.split("_")[0]) and ".ipynb_checkpoints" not in p.parts)


def course_exercises() -> dict[str, list[str]]:
    """``{"05": ["reptile_update", ...]}``: every notebook's exercises, from the sources."""
    import jupytext

    out: dict[str, list[str]] = {}
    for src in course_paths(ROOT / "notebooks", ".py"):
        nb = jupytext.read(src, fmt="py:percent")
        out[src.stem.split("_")[0]] = [_defined(c.source) for c in nb.cells
                             if c.cell_type == "code" and "exercise" in c.metadata.get("tags", [])]
    return out


def _defined(source: str) -> str | None:
    try:
        defs = [n.name for n in ast.parse(source).body if isinstance(n, ast.FunctionDef)]
    except SyntaxError:
        return None
    return defs[0] if defs else None


def answer_cells(path: Path, names: list[str]) -> dict[str, str | None]:
    """The source of each exercise's answer cell in a submitted notebook (None when absent)."""
    nb = nbformat.read(path, as_version=4)
    stem = path.stem.split("_")[0]
    found: dict[str, str | None] = dict.fromkeys(names)
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        gid = cell.metadata.get("nbgrader", {}).get("grade_id", "")
        for name in names:
            if gid == f"{stem}-{name}":
                found[name] = cell.source
    for cell in nb.cells:
        if cell.cell_type == "code" and "exercise" in cell.metadata.get("tags", []):
            name = _defined(cell.source)
            if name in found and found[name] is None:
                found[name] = cell.source
    return found


class Sandbox:
    """The hidden tests' process (:mod:`instructor.sandbox`): started once, one verdict a request."""

    def __init__(self):
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT)] + [p for p in [os.environ.get("PYTHONPATH")] if p]),
                   OMP_NUM_THREADS="1", MPLBACKEND="Agg")
        env.pop("ULTRA_LITE_STRICT_CHECKS", None)
        self.proc = subprocess.Popen([sys.executable, "-m", "instructor.sandbox"], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env, cwd=ROOT)

    def run(self, notebook: str, name: str, cell: str, seed: int, timeout: float = 120.0,
            context: list[tuple[str, str]] = ()) -> dict:
        """``context``: the student's answer cells above this one, ``(name, source)``, run first."""
        request = {"notebook": notebook, "name": name, "cell": cell, "seed": seed, "timeout": timeout,
                   "context": [list(c) for c in context]}
        self.proc.stdin.write(json.dumps(request) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"the hidden tests' process ended (exit status {self.proc.poll()})")
        return json.loads(line)

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.stdin.close()
            self.proc.wait(timeout=30)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def run_hidden(notebook: str, name: str, cell: str, seed: int, timeout: float = 120.0) -> dict:
    """One hidden test (a sandbox of its own: prefer :class:`Sandbox` for many)."""
    with Sandbox() as box:
        return box.run(notebook, name, cell, seed, timeout)


@dataclass
class Table:
    rows: list[dict] = field(default_factory=list)

    def summary(self) -> str:
        by_student: dict[str, list[int]] = {}
        for row in self.rows:
            got = by_student.setdefault(row["student"], [0, 0])
            if row["points"] != "":
                got[0] += int(row["points"])
                got[1] += 1
        return "\n".join(f"{s}: {p}/{n} auto-graded exercises passed" for s, (p, n) in sorted(by_student.items()))


def _student(path: Path, root: Path) -> str:
    rel = path.relative_to(root)
    return rel.parts[0] if len(rel.parts) > 1 else path.stem


def grade_folder(submissions: Path, out: Path, seed: int | None = None, timeout: float = 120.0) -> Table:
    submissions = Path(submissions)
    if not submissions.is_dir():
        raise SystemExit(f"submissions={str(submissions)!r}: not a folder")
    if seed is None:
        seed = int.from_bytes(os.urandom(4), "little")
    exercises = course_exercises()
    table = Table()
    paths = course_paths(submissions, ".ipynb", recursive=True)
    if not paths:
        raise SystemExit(f"submissions={str(submissions)!r}: no NN_name.ipynb notebook in it")
    with Sandbox() as box:
        for path in paths:
            _grade_notebook(box, path, submissions, exercises, table, seed, timeout)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(table.rows)
    return table


def _grade_notebook(box, path, submissions, exercises, table, seed, timeout) -> None:
    nb_id = path.stem.split("_")[0]
    names = [n for n in exercises.get(nb_id, []) if n]
    try:
        cells = answer_cells(path, names)
    except Exception as e:  # noqa: BLE001 - an unreadable notebook is a row, not a crash
        table.rows.append({"student": _student(path, submissions), "notebook": path.stem, "exercise": "*",
                           "kind": "", "status": "failed", "points": 0, "message": f"unreadable: {e}"})
        return
    for name in names:
        cell = cells[name]
        if cell is None:
            verdict = {"status": "unsolved", "message": "no answer cell", "cases": 0, "kind": "?"}
        else:
            earlier = [(n, cells[n]) for n in names[:names.index(name)] if cells[n] is not None]
            verdict = box.run(nb_id, name, cell, seed, timeout, context=earlier)
        manual = verdict.get("kind") == "manual"
        table.rows.append({"student": _student(path, submissions), "notebook": path.stem, "exercise": name,
                           "kind": verdict.get("kind", "?"), "status": "manual" if manual else verdict["status"],
                           "points": "" if manual else int(verdict["status"] == "passed"),
                           "message": verdict["message"]})
