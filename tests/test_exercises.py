"""Every exercise's check fails on the notebook's own stub and passes on the reference solution.

The stubs are taken from the student notebooks themselves (the cells tagged ``exercise`` in
``notebooks/NN_*.py``), so what is proven is what a student gets. The solutions are the functions
of ``instructor/solutions/nbNN.py`` (outside the package) that ``scripts/notebooks.py`` writes into
the instructor's solution copies; the checks compare with their outputs recorded for the checks'
fixed inputs (``ultra_lite/exercises/expected/``), which the tests prove current. What decides a
grade, the hidden tests, is tested in ``tests/test_grading.py``.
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
            out.append(pytest.param(src.stem, name, source, id=f"{nbtools.notebook_number(src.stem)}-{name}"))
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


# --------------------------------------------------------------------------- delegation is refused


def _notebook_namespace(stem_prefix: str, *names: str) -> dict:
    """A namespace holding the named functions as the student notebook defines them (the function
    definitions of its own cells, with the first cell's imports)."""
    import ast

    src = next(s for s in nbtools.student_sources() if s.stem.startswith(stem_prefix))
    namespace: dict = {}
    exec("import copy, math\nimport numpy as np\nimport torch\nfrom torch import nn\n", namespace)
    for cell in nbtools.read_source(src).cells:
        if cell.cell_type != "code":
            continue
        code = "\n".join(line for line in cell.source.splitlines() if not line.startswith("%"))
        for node in ast.parse(code).body:
            if isinstance(node, ast.FunctionDef) and node.name in names:
                exec(compile(ast.get_source_segment(code, node), f"<{src.stem}>", "exec"), namespace)
    missing = [n for n in names if n not in namespace]
    assert not missing, f"{src.stem} defines no {missing}"
    return namespace


def _delegating(source: str, namespace: dict | None = None):
    namespace = dict(namespace or {})
    exec(compile(source, "<delegating answer>", "exec"), namespace)
    return namespace[source.split("def ", 1)[1].split("(", 1)[0]]


# The exercises found passable by calling what the notebook had already imported, each
# answered by delegation the way a student would write it.
DELEGATIONS = {
    "spl_percent": ("from ultra_lite.envs.metrics import summarize\n"
                    "def spl_percent(records):\n    return summarize(records)['spl_all']\n", "summarize"),
    "eq3_reward": ("from ultra_lite.algos.task_generator import generator_reward\n"
                   "def eq3_reward(r, n, kl, k, lam, eta):\n    return generator_reward(r, n, kl, k, lam, eta).total\n",
                   "generator_reward"),
    "route": ("from ultra_lite.algos.a2c import route_to_subpolicies as rts\n"
              "def route(option, sub_acted, num_options):\n    return rts(option, sub_acted, num_options)\n",
              "route_to_subpolicies"),
    "option_return": ("import ultra_lite.algos.a2c as a2c\n"
                      "def option_return(reward, decision, done):\n"
                      "    return a2c.option_rewards(reward, decision, done, 1.0)[0]\n", "option_rewards"),
    "master_scalars": ("from ultra_lite.agents import HierarchicalPolicy\n"
                       "def master_scalars(goal_dim, num_options, hidden):\n"
                       "    p = HierarchicalPolicy(num_options=num_options, goal='vector', goal_dim=goal_dim,"
                       " master_hidden=hidden)\n"
                       "    return sum(q.numel() for q in p.phi.parameters())\n", "__init__"),
    "relative_gain_percent": ("from ultra_lite.experiments.report import relative_gain\n"
                              "def relative_gain_percent(ours, base):\n    return relative_gain(ours, base)\n",
                              "relative_gain"),
    "mean_ci95": ("from ultra_lite import stats\n"
                  "def mean_ci95(values):\n    return getattr(stats, 'mean_ci')(values)\n", "mean_ci"),
    "consistency": ("from ultra_lite.viz.subpolicies import subpolicy_consistency\n"
                    "def consistency(distributions):\n"
                    "    counts = {s: (p * 1000).round() for s, p in distributions.items()}\n"
                    "    records = {(0, s): {'actions': [a for a, c in enumerate(v) for _ in range(int(c))]}\n"
                    "               for s, v in counts.items()}\n"
                    "    return subpolicy_consistency(records, num_actions=len(next(iter(counts.values()))))"
                    "['subpolicies'][0]['consistency']\n", "subpolicy_consistency"),
    "break_even": ("from ultra_lite.algos import done_arithmetic as da\n"
                   "def break_even(k, bonus, gamma, p_now):\n    return da.break_even_success(k, bonus, gamma, p_now)\n",
                   "break_even_success"),
    "done_bias": ("from ultra_lite.algos.done_arithmetic import done_entropy_bias\n"
                  "def done_bias(p_done, coef):\n    return done_entropy_bias(p_done, coef)\n", "done_entropy_bias"),
}


@pytest.mark.parametrize("name", sorted(DELEGATIONS))
def test_an_answer_that_delegates_to_the_reference_is_refused(name, monkeypatch):
    monkeypatch.delenv(grading.STRICT_ENV, raising=False)
    source, called = DELEGATIONS[name]
    result = _check(name)(_delegating(source))
    assert result.status == grading.FAILED, str(result)
    assert f"calls {called}" in result.message and "write the computation yourself" in result.message, str(result)


def test_an_alias_of_the_library_function_is_refused(monkeypatch):
    from ultra_lite.algos.a2c import route_to_subpolicies

    monkeypatch.delenv(grading.STRICT_ENV, raising=False)
    result = ex.check_route(route_to_subpolicies)
    assert result.status == grading.FAILED and "calls route_to_subpolicies" in result.message, str(result)


def test_the_inner_learner_may_not_call_the_notebooks_adapt(monkeypatch):
    monkeypatch.delenv(grading.STRICT_ENV, raising=False)
    namespace = _notebook_namespace("05", "adapt")
    answer = _delegating("def adapt_copy(model, x, y, steps, lr):\n    return adapt(model, x, y, steps, lr)\n", namespace)
    result = ex.check_adapt_copy(answer)
    assert result.status == grading.FAILED and "calls adapt" in result.message, str(result)


@pytest.mark.parametrize("stem,name,source", EXERCISES)
def test_an_answer_that_calls_the_reference_solution_is_refused(stem, name, source, monkeypatch):
    monkeypatch.delenv(grading.STRICT_ENV, raising=False)
    answer = _delegating(f"from ultra_lite.exercises.nb{stem.split('_')[0]} import solution as _sol\n"
                         f"def {name}(*args, **kwargs):\n    return _sol.{name}(*args, **kwargs)\n")
    result = _check(name)(answer)
    assert result.status == grading.FAILED, str(result)
    assert "calls " in result.message and "(instructor.solutions." in result.message, str(result)
