"""The course notebooks: twins in sync, outputs stripped, the expected shape, and each one runs
top to bottom under the CI budget (``ULTRA_LITE_BUDGET=ci``), executed with nbclient into a
temporary directory — never back into the repository.

The solution copies are executed too — their first cell and their Exercises section, with strict
checks (``ULTRA_LITE_STRICT_CHECKS=1``: a check that does not pass raises) — which proves that each
reference solution passes its check inside its notebook, using only the names the notebook's
first cell and Exercises section define (so a student can jump straight to the exercises).
"""

from __future__ import annotations

import ast
import importlib.util
import os
import sys
import time
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("nbtools", ROOT / "scripts" / "notebooks.py")
nbtools = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(nbtools)

COURSE = (
    "01_environment",
    "02_shortest_paths_and_spl",
    "03_task_generator",
    "04_options",
    "04b_actor_critic",
    "05_reptile",
    "06_algorithm1",
    "07_transfer",
    "08_table1",
    "09_table2",
    "10_subpolicies",
    "11_viewer",
    "12_what_it_takes_to_learn",
)
SOURCES = nbtools.student_sources()
CI_SECONDS_PER_NOTEBOOK = 90
"""A notebook slower than this under the CI budget breaks the suite's time budget."""
MAX_CELL_LINES = 25
"""A code cell longer than this is split (a reader follows a cell at a glance)."""


def _ids(paths):
    return [nbtools.notebook_number(p.stem) for p in paths]


def test_the_course_has_its_thirteen_notebooks():
    assert [p.stem for p in SOURCES] == list(COURSE)


def test_twins_in_sync_and_outputs_stripped():
    problems = nbtools.check()
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("path", sorted(nbtools.NOTEBOOKS_DIR.glob("*.ipynb")) +
                         sorted(nbtools.SOLUTIONS_DIR.glob("*.ipynb")), ids=lambda p: p.parent.name + "/" + nbtools.notebook_number(p.stem))
def test_committed_ipynb_holds_no_outputs(path):
    assert nbtools.outputs_problems(path) == []
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    assert nb.metadata["kernelspec"]["name"] == "python3"


@pytest.mark.parametrize("src", SOURCES, ids=_ids(SOURCES))
def test_notebook_shape(src):
    nb = nbtools.read_source(src)
    code = [c for c in nb.cells if c.cell_type == "code"]
    first = code[0].source
    assert "import ultra_lite" in first or "from ultra_lite" in first, "the first code cell imports ultra_lite"
    assert "budget()" in first, "the first code cell reads the budget switch (ultra_lite.exercises.budget)"
    headings = [line for c in nb.cells if c.cell_type == "markdown" for line in c.source.splitlines()
                if line.startswith("## ")]
    assert "## Summary" in headings and "## Exercises" in headings, headings
    assert headings[-2:] == ["## Summary", "## Exercises"], f"must end with Summary, then Exercises: {headings}"
    exercises = nbtools.exercise_cells(nb)
    assert len(exercises) >= 2
    for i, name, source in exercises:
        assert "# YOUR CODE HERE" in source
        body = ast.parse(source).body[0].body
        assert isinstance(body[-1], ast.Raise) or (isinstance(body[-1], ast.Return) and body[-1].value is None), \
            f"the stub {name} must end by raising NotImplementedError or returning None"
        later = [c for c in nb.cells[i + 1:] if c.cell_type == "code"]
        assert later and f"check_{name}({name})" in later[0].source, \
            f"the cell after the exercise {name} must call check_{name}({name})"


@pytest.mark.parametrize("src", SOURCES, ids=_ids(SOURCES))
def test_every_exercise_has_a_collapsible_hint_and_short_cells(src):
    nb = nbtools.read_source(src)
    previous = 0
    for i, name, _ in nbtools.exercise_cells(nb):
        between = [c for c in nb.cells[previous:i] if c.cell_type == "markdown"]
        assert any("<details><summary>Hint</summary>" in c.source and "</details>" in c.source for c in between), \
            f"exercise {name} has no <details><summary>Hint</summary> block in a markdown cell before it"
        if name not in FREE_TEXT:  # a nudge, the method, the code, each opening after the one before
            text = "\n".join(c.source for c in between)
            one, two, three = (text.rfind("<details><summary>Hint</summary>"), text.rfind("<summary>Hint 2: the method"),
                               text.rfind("<summary>Hint 3: the code"))
            assert -1 < one < two < three, f"exercise {name}: hints in three steps (Hint, Hint 2: the method, Hint 3: the code)"
        previous = i + 1
    long = [(i, len(c.source.splitlines())) for i, c in enumerate(nb.cells)
            if c.cell_type == "code" and len(c.source.splitlines()) > MAX_CELL_LINES]
    assert not long, f"code cells longer than {MAX_CELL_LINES} lines (cell, lines): {long}; split them"


FREE_TEXT = ("interpretation",)
"""Exercises answered in words (graded by a person): one hint of questions to ask, not three steps."""

UNDERSTANDING = ("Derive", "Predict, then run", "Design an experiment")
"""The kinds of exercise that need more than transcription (the bold title names one)."""


@pytest.mark.parametrize("src", SOURCES, ids=_ids(SOURCES))
def test_every_notebook_has_an_exercise_that_needs_understanding_with_hints_in_three_steps(src):
    nb = nbtools.read_source(src)
    found = []
    previous = 0
    for i, name, _ in nbtools.exercise_cells(nb):
        text = "\n".join(c.source for c in nb.cells[previous:i] if c.cell_type == "markdown")
        previous = i + 1
        titles = [t for t in text.split("**")[1::2] if t[:1].isdigit()]
        if not any(kind in t for t in titles for kind in UNDERSTANDING):
            continue
        # the three hints nest, so each opens only after the one before it
        one, two, three = (text.find("<details><summary>Hint</summary>"), text.find("<summary>Hint 2: the method"),
                           text.find("<summary>Hint 3: the code"))
        assert -1 < one < two < three, f"{name}: hints in three steps (Hint, Hint 2: the method, Hint 3: the code)"
        assert text.count("</details>") >= 3, f"{name}: each of the three hints closes"
        found.append(name)
    assert found, f"{src.stem}: no exercise titled {UNDERSTANDING}"


def _execute(path: Path, tmp_path: Path, only_exercises: bool = False) -> float:
    from nbclient import NotebookClient

    nb = nbformat.read(path, as_version=4)
    if only_exercises:
        nb = nbtools.exercises_only(nb)
    client = NotebookClient(nb, timeout=240, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}})
    t0 = time.perf_counter()
    client.execute()
    seconds = time.perf_counter() - t0
    nbformat.write(nb, tmp_path / path.name)  # the executed copy stays in tmp
    return seconds


@pytest.fixture
def ci_env(monkeypatch):
    monkeypatch.setenv("ULTRA_LITE_BUDGET", "ci")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    monkeypatch.delenv("ULTRA_LITE_STRICT_CHECKS", raising=False)
    return monkeypatch


@pytest.mark.parametrize("src", SOURCES, ids=_ids(SOURCES))
def test_student_notebook_runs_under_ci_budget(src, tmp_path, ci_env):
    before = {p: p.stat().st_mtime for p in nbtools.NOTEBOOKS_DIR.rglob("*") if p.is_file()}
    seconds = _execute(src.with_suffix(".ipynb"), tmp_path)
    after = {p: p.stat().st_mtime for p in nbtools.NOTEBOOKS_DIR.rglob("*") if p.is_file()}
    assert after == before, "executing a notebook must not write into notebooks/"
    assert seconds < CI_SECONDS_PER_NOTEBOOK, f"{src.stem} took {seconds:.0f} s under the CI budget"


@pytest.mark.parametrize("src", SOURCES, ids=_ids(SOURCES))
def test_solution_copy_passes_its_checks(src, tmp_path, ci_env):
    ci_env.setenv("ULTRA_LITE_STRICT_CHECKS", "1")
    path = nbtools.SOLUTIONS_DIR / f"{src.stem}.ipynb"
    _execute(path, tmp_path, only_exercises=True)
    nb = nbformat.read(tmp_path / path.name, as_version=4)
    verdicts = [o.get("data", {}).get("text/plain", "") for c in nb.cells if c.cell_type == "code"
                for o in c.outputs if o.output_type == "execute_result"]
    passed = [v for v in verdicts if v.startswith("✓ check_")]
    assert len(passed) == len(nbtools.exercise_cells(nbtools.read_source(src))), verdicts


def _fake_reference_results(root: Path) -> Path:
    """A data directory whose ``results/ref2m/jobs/`` holds made-up results of every registered method
    at two seeds (the paper's numbers plus noise; rising curves), the rest linked to the real data."""
    import json

    import numpy as np

    from ultra_lite.experiments.registry import METHODS
    from ultra_lite.experiments.tables import METRICS, paper_rows
    from ultra_lite.world.scene import DATA_DIR

    root.mkdir(parents=True)
    for entry in DATA_DIR.iterdir():
        if entry.name != "results":
            (root / entry.name).symlink_to(entry)
    jobs = root / "results" / "ref2m" / "jobs"
    jobs.mkdir(parents=True)
    paper = {**paper_rows("table1"), **paper_rows("table2")}
    rng = np.random.default_rng(0)
    for key, spec in METHODS.items():
        base = paper.get(spec.name) or [v - abs(spec.K - 7) for v in paper["ULTRA"]]
        for seed in (0, 1):
            metrics = {k: float(max(0.0, v + rng.normal(0, 1))) for k, v in zip(METRICS, base)}
            metrics.update(n_all=1000, n_l5=850)
            curve = {"iterations": [0, 50, 100, 150], "reward": [-1.0, -0.5 + base[1] / 20, base[1] / 10, base[1] / 10]}
            body = {"method_key": key, "method": spec.name, "seed": seed, "K": spec.K, "metrics": metrics, "curve": curve}
            (jobs / f"{key}__seed{seed}.json").write_text(json.dumps(body))
    return root


@pytest.mark.parametrize("stem", ["08_table1", "09_table2", "10_subpolicies"])
def test_notebook_reads_committed_results(stem, tmp_path, ci_env):
    """The branches that read the committed reference results, run on made-up ones (every method)."""
    data = _fake_reference_results(tmp_path / "data")
    nb = nbformat.read(nbtools.NOTEBOOKS_DIR / f"{stem}.ipynb", as_version=4)
    nb.cells.insert(0, nbformat.v4.new_code_cell(
        f"import pathlib\nimport ultra_lite.world.scene as _scene\n_scene.DATA_DIR = pathlib.Path({str(data)!r})"))
    from nbclient import NotebookClient

    NotebookClient(nb, timeout=240, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    text = "\n".join(o.get("text", "") + str(o.get("data", {}).get("text/markdown", "")) for c in nb.cells
                     if c.cell_type == "code" for o in c.outputs)
    assert "not committed yet" not in text and "not there yet" not in text, "the committed branch did not run"


def test_kernel_is_the_venvs_own():
    from jupyter_client.kernelspec import KernelSpecManager

    spec = KernelSpecManager().get_kernel_spec("python3")
    assert spec.argv[0] in ("python", "python3") or os.path.realpath(spec.argv[0]).startswith(os.path.realpath(
        sys.prefix)), spec.argv
