"""Every exercise's check fails on the notebook's own stub and passes on the reference solution.

The stubs are taken from the student notebooks themselves (the cells tagged ``exercise`` in
``notebooks/NN_*.py``), so what is proven is what a student gets. The solutions are the functions
of ``ultra_lite.exercises.solutions.nbNN`` that ``scripts/notebooks.py`` writes into the solution
copies.
"""

from __future__ import annotations

import importlib
import importlib.util
from pathlib import Path

import pytest

import ultra_lite.exercises as ex
from ultra_lite.exercises import grading

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("nbtools", ROOT / "scripts" / "notebooks.py")
nbtools = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(nbtools)


def _exercises():
    out = []
    for src in nbtools.student_sources():
        nb = nbtools.read_source(src)
        for _, name, source in nbtools.exercise_cells(nb):
            out.append(pytest.param(src.stem, name, source, id=f"{src.stem[:2]}-{name}"))
    return out


EXERCISES = _exercises()


def _check(name):
    check = getattr(ex, f"check_{name}", None)
    assert check is not None, f"ultra_lite.exercises has no check_{name} for the exercise {name!r}"
    return check


def _stub(name, source):
    namespace: dict = {}
    exec(compile(source, f"<exercise {name}>", "exec"), namespace)  # the cell only defines the function
    return namespace[name]


def test_every_notebook_has_at_least_two_exercises():
    per_notebook: dict[str, int] = {}
    for p in EXERCISES:
        per_notebook[p.values[0]] = per_notebook.get(p.values[0], 0) + 1
    sources = [s.stem for s in nbtools.student_sources()]
    assert sources, "no notebooks found"
    assert {s: per_notebook.get(s, 0) for s in sources if per_notebook.get(s, 0) < 2} == {}


@pytest.mark.parametrize("stem,name,source", EXERCISES)
def test_check_fails_on_the_stub(stem, name, source, monkeypatch):
    monkeypatch.delenv(grading.STRICT_ENV, raising=False)
    assert "# YOUR CODE HERE" in source
    result = _check(name)(_stub(name, source))
    assert isinstance(result, grading.CheckResult)
    assert not result, f"{stem}: check_{name} passed on the unanswered stub: {result}"
    assert result.status == grading.UNSOLVED, str(result)
    assert "not yet solved" in str(result)


@pytest.mark.parametrize("stem,name,source", EXERCISES)
def test_check_passes_on_the_solution(stem, name, source, monkeypatch):
    monkeypatch.delenv(grading.STRICT_ENV, raising=False)
    solution = getattr(importlib.import_module(nbtools.solutions_module(stem)), name, None)
    assert solution is not None, f"{nbtools.solutions_module(stem)} has no solution {name!r}"
    result = _check(name)(solution)
    assert result, f"{stem}: the reference solution fails check_{name}: {result}"
    assert result.cases > 0


def _wrong_zero(*args, **kwargs):
    return 0


def _wrong_raises(*args, **kwargs):
    raise ValueError("a bug in the answer")


def _wrong_string(*args, **kwargs):
    return "not an answer"


@pytest.mark.parametrize("stem,name,source", EXERCISES)
@pytest.mark.parametrize("wrong", [_wrong_zero, _wrong_raises, _wrong_string], ids=["returns-0", "raises", "returns-str"])
def test_check_rejects_a_wrong_answer_without_crashing(stem, name, source, wrong, monkeypatch):
    monkeypatch.delenv(grading.STRICT_ENV, raising=False)
    result = _check(name)(wrong)
    assert isinstance(result, grading.CheckResult)
    assert not result, f"check_{name} accepted a function that {wrong.__name__[7:]}"
    if wrong is _wrong_raises:
        assert result.status == grading.FAILED and "ValueError" in result.message, str(result)


def test_strict_mode_raises_on_an_unsolved_check(monkeypatch):
    monkeypatch.setenv(grading.STRICT_ENV, "1")
    _, name, source = EXERCISES[0].values
    with pytest.raises(AssertionError, match="not yet solved"):
        _check(name)(_stub(name, source))


def test_a_wrong_answer_names_expected_and_got():
    result = ex.check_spl_percent(lambda records: 12.5)
    assert result.status == grading.FAILED
    assert "expected" in result.message and "got 12.5" in result.message


def test_budget_switch(monkeypatch):
    monkeypatch.delenv(ex.BUDGET_ENV, raising=False)
    assert ex.budget().name == "default" and ex.budget().pick(default=10, ci=1) == 10
    monkeypatch.setenv(ex.BUDGET_ENV, "ci")
    assert ex.budget().ci and ex.budget().pick(default=10, ci=1) == 1
    monkeypatch.setenv(ex.BUDGET_ENV, "huge")
    with pytest.raises(ValueError, match="ULTRA_LITE_BUDGET='huge'"):
        ex.budget()
