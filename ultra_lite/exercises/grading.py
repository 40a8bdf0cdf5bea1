"""Grading: run a student's function on fixed inputs, compare with the reference solution, and
say plainly what was expected and what came back.

Every ``check_...()`` in :mod:`ultra_lite.exercises` returns a :class:`CheckResult`. It is
truthy only when the exercise is solved, and it shows as one line in a notebook::

    ✓ check_spl: passed (4 cases)
    … check_spl: not yet solved — spl() raised NotImplementedError (replace the `# YOUR CODE HERE` line)
    ✗ check_spl: spl(records=[3 records]) — expected 41.67, got 58.33
    ✗ check_spl: spl() calls summarize (ultra_lite.envs.metrics.summarize), the function it is
      checked against — write the computation yourself

A check can name the functions an answer must not call (``forbid=``: the library function it is
compared with, and always the reference solution itself): while the student's function runs, a
profile hook (``sys.setprofile``) watches every Python call it makes, however it reached the
function (an import, an alias, a closure, ``getattr``), and an answer that calls one fails with the
message above. A name in ``forbid_globals`` forbids what that name holds in the student's own
globals (a helper the notebook defined earlier, such as notebook 5's ``adapt``).

An unanswered stub never raises out of a check, so a student notebook runs top to bottom. With
``ULTRA_LITE_STRICT_CHECKS=1`` in the environment a check that does not pass raises
``AssertionError`` instead (the solution notebooks are executed that way in CI).
"""

from __future__ import annotations

import copy
import inspect
import os
import sys
import traceback
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ultra_lite.exercises.reference import begin_check

STRICT_ENV = "ULTRA_LITE_STRICT_CHECKS"
CALL_GUARD = None
"""Set by the instructor's hidden-test sandbox: a context manager put around every call of the
student's function (its guard), with ``CALL_VIOLATION()`` saying what the guard caught."""
CALL_VIOLATION = None

PASSED, UNSOLVED, FAILED = "passed", "unsolved", "failed"
_MARK = {PASSED: "✓", UNSOLVED: "…", FAILED: "✗"}


@dataclass(frozen=True)
class CheckResult:
    """The outcome of one check: ``status`` is "passed", "unsolved" (the stub is still there) or
    "failed" (an answer that is wrong, or that raised)."""

    name: str
    status: str
    message: str
    cases: int = 0

    @property
    def passed(self) -> bool:
        return self.status == PASSED

    def __bool__(self) -> bool:
        return self.passed

    def __str__(self) -> str:
        return f"{_MARK[self.status]} {self.name}: {self.message}"

    __repr__ = __str__


class _Stop(Exception):
    """Raised inside a :class:`Grader` block to end the check with a verdict."""


def describe(value, limit: int = 160) -> str:
    """A short, readable description of a value for a grading message."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, np.ndarray):
        if value.size <= 12:
            body = np.array2string(value, precision=4, separator=", ", threshold=12)
            return f"array({body}, dtype={value.dtype})"
        flat = value.ravel()
        head = ", ".join(f"{x:.4g}" if np.issubdtype(flat.dtype, np.floating) else str(x) for x in flat[:6])
        return f"array of shape {value.shape}, dtype {value.dtype}: [{head}, ...]"
    try:
        import torch

        if isinstance(value, torch.Tensor):
            return describe(value.detach().cpu().numpy(), limit).replace("array", "tensor", 1)
    except ImportError:  # pragma: no cover - torch is a dependency
        pass
    if isinstance(value, float):
        return f"{value:.6g}"
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 5] + " ...)"


def _is_array(x) -> bool:
    if isinstance(x, np.ndarray):
        return True
    try:
        import torch

        return isinstance(x, torch.Tensor)
    except ImportError:  # pragma: no cover
        return False


def _as_array(x) -> np.ndarray:
    try:
        import torch

        if isinstance(x, torch.Tensor):
            return x.detach().cpu().numpy()
    except ImportError:  # pragma: no cover
        pass
    if isinstance(x, (list, tuple)) and x and all(hasattr(v, "shape") for v in x):
        return np.stack([_as_array(v) for v in x])
    return np.asarray(x)


def _plain(value, depth: int = 0):
    """The answer's value as the library's own types (the hidden tests' sandbox converts it while
    its guard is on): an int, float or str subclass, a tensor or array subclass, a list, tuple or
    dict subclass loses its methods, so an always-equal object compares as what it holds; a model
    must be built of torch's own modules; anything else is refused."""
    import torch

    if depth > 32:
        raise TypeError("the answer is nested too deeply")
    kind = type(value)
    if value is None or kind in (bool, int, float, str):
        return value
    if isinstance(value, bool):
        return bool(int.__repr__(value) == "1")
    if isinstance(value, int):
        return int(int.__repr__(value))
    if isinstance(value, float):
        return float(float.__repr__(value))
    if isinstance(value, str):
        return str.__str__(value)
    if isinstance(value, np.generic) and kind.__module__ == "numpy":
        return value.item()
    if isinstance(value, np.ndarray):
        arr = np.array(value.view(np.ndarray), copy=True)
        return [_plain(v, depth + 1) for v in arr.tolist()] if arr.dtype == object else arr
    if isinstance(value, torch.Tensor):
        return value if kind in (torch.Tensor, torch.nn.Parameter) else value.detach().as_subclass(torch.Tensor).clone()
    if isinstance(value, torch.nn.Module):
        foreign = [type(m).__name__ for m in value.modules() if not type(m).__module__.startswith("torch.nn")]
        if foreign:
            raise TypeError(f"the answer's model holds modules not of torch.nn ({foreign[:3]}); return a copy of the model")
        return value
    if isinstance(value, tuple):
        return tuple(_plain(v, depth + 1) for v in tuple.__iter__(value))
    if isinstance(value, list):
        return [_plain(v, depth + 1) for v in list.__iter__(value)]
    if isinstance(value, dict):
        return {_plain(k, depth + 1): _plain(v, depth + 1) for k, v in dict.items(value)}
    raise TypeError(f"the answer returned a {kind.__name__}: return numbers, strings, lists, tuples, dicts, arrays, "
                    "tensors or a torch model")


def _qualname(fn) -> str:
    name = getattr(fn, "__qualname__", getattr(fn, "__name__", repr(fn)))
    module = getattr(fn, "__module__", None)
    short = getattr(fn, "__name__", name)
    return f"{short} ({module}.{name})" if module and module != "__main__" else short


def _forbidden_codes(student, forbid, forbid_globals) -> dict:
    """``{code object: description}`` of the functions an answer must not call. The reference
    solution handed in as the answer itself (as the tests do) is not watched; the library function
    handed in under the exercise's name (``route = route_to_subpolicies``) is."""
    fns = list(forbid)
    user_globals = getattr(student, "__globals__", {}) or {}
    for name in forbid_globals:
        held = user_globals.get(name)
        if callable(held) and held is not student:
            fns.append(held)
    out = {}
    for fn in fns:
        if fn is student and getattr(fn, "__module__", "").startswith("instructor.solutions"):
            continue
        fn = inspect.unwrap(getattr(fn, "__func__", fn))  # methods, and torch.no_grad()-style wrappers
        code = getattr(fn, "__code__", None)
        if code is not None:
            out[code] = _qualname(fn)
    return out


class _CallWatch:
    """A profile hook (``sys.setprofile``) that records the first call of one of the forbidden
    code objects while the student's function runs; the previous hook is restored on exit."""

    def __init__(self, codes: dict):
        self.codes = codes
        self.called: str | None = None

    def _hook(self, frame, event, arg):
        if event == "call" and self.called is None and frame.f_code in self.codes:
            self.called = self.codes[frame.f_code]
        if self._previous is not None:
            self._previous(frame, event, arg)

    def __enter__(self):
        self._previous = sys.getprofile()
        sys.setprofile(self._hook)
        return self

    def __exit__(self, *exc):
        sys.setprofile(self._previous)
        return False


class Grader:
    """Collects one check's verdict. Use as a context manager around the checking code::

        g = Grader("check_spl", spl)
        with g:
            got = g.call(records)
            g.close(got, reference(records), "spl(records)")
        return g.result()
    """

    def __init__(self, name: str, student: Callable | None, what: str | None = None, forbid=(),
                 forbid_globals: tuple[str, ...] = ()):
        self.name = name
        self.student = student
        self.what = what or getattr(student, "__name__", "your function")
        self.cases = 0
        self._verdict: CheckResult | None = None
        begin_check(name)
        self._forbidden = _forbidden_codes(student, forbid, forbid_globals)

    # ------------------------------------------------------------------ verdicts
    def _end(self, status: str, message: str):
        self._verdict = CheckResult(self.name, status, message, self.cases)
        raise _Stop

    def unsolved(self, message: str):
        self._end(UNSOLVED, f"not yet solved — {message}")

    def fail(self, message: str):
        self._end(FAILED, message)

    # ------------------------------------------------------------------ calling the student
    def call(self, *args, copy_inputs: bool = True, **kwargs):
        """Call the student's function on deep copies of the inputs (so that it cannot change
        what the reference sees; ``copy_inputs=False`` passes them as they are). A stub that
        raises NotImplementedError or returns None ends the check as "not yet solved"; any other
        exception as "failed", with its last line."""
        if self.student is None:
            self.unsolved(f"{self.what} is None (define it in the exercise cell, then run the cell)")
        if not callable(self.student):
            self.fail(f"expected a function, got {describe(self.student)}")
        if copy_inputs:
            args, kwargs = copy.deepcopy(args), copy.deepcopy(kwargs)
        watch = _CallWatch(self._forbidden) if (self._forbidden and CALL_GUARD is None) else None
        try:
            if CALL_GUARD is not None:
                with CALL_GUARD():
                    out = _plain(self.student(*args, **kwargs))
            elif watch is None:
                out = self.student(*args, **kwargs)
            else:
                with watch:
                    out = self.student(*args, **kwargs)
        except NotImplementedError:
            self._refuse_guarded()
            self.unsolved(f"{self.what}() raised NotImplementedError (replace the `# YOUR CODE HERE` line)")
        except _Stop:
            raise
        except Exception as e:  # noqa: BLE001 - any error in student code is a verdict, not a crash
            self._refuse_guarded()
            self._refuse_delegation(watch)
            where = traceback.extract_tb(e.__traceback__)[-1]
            self.fail(f"{self.what}() raised {type(e).__name__}: {e} (line {where.lineno}: {where.line})")
        self._refuse_guarded()
        self._refuse_delegation(watch)
        if out is None:
            self.unsolved(f"{self.what}() returned None (fill in the `# YOUR CODE HERE` part and return the answer)")
        return out

    def _refuse_guarded(self) -> None:
        caught = CALL_VIOLATION() if CALL_VIOLATION is not None else None
        if caught:
            self.fail(f"{self.what}() refused by the grader's guard: {caught}")

    def _refuse_delegation(self, watch) -> None:
        if watch is not None and watch.called:
            self.fail(f"{self.what}() calls {watch.called}, the function it is checked against — write the "
                      "computation yourself (a check refuses an answer that delegates to the reference)")

    # ------------------------------------------------------------------ comparisons
    def equal(self, got, expected, case: str) -> None:
        """Exact equality (numbers, tuples, strings; arrays and tensors element-wise, same shape)."""
        self.cases += 1
        if _is_array(expected) or _is_array(got):
            try:
                g = _as_array(got)
            except (TypeError, ValueError, RuntimeError):
                self.fail(f"{case} — expected {describe(expected)}, got {describe(got)}")
            e = _as_array(expected)
            if g.shape != e.shape:
                self.fail(f"{case} — expected shape {e.shape}, got shape {g.shape} ({describe(got)})")
            if not np.array_equal(g, e):
                diff = np.argwhere(g != e)
                at = tuple(int(c) for c in diff[0])
                self.fail(f"{case} — {len(diff)} of {e.size} entries differ; the first at index {at}: "
                          f"expected {describe(e[at])}, got {describe(g[at])}")
            return
        if isinstance(expected, (int, np.integer)) and not isinstance(expected, bool) and isinstance(got, np.integer):
            got = int(got)
        if type(got) is not type(expected) and not (isinstance(got, (int, float)) and isinstance(expected, (int, float))):
            self.fail(f"{case} — expected {describe(expected)} ({type(expected).__name__}), "
                      f"got {describe(got)} ({type(got).__name__})")
        if got != expected:
            self.fail(f"{case} — expected {describe(expected)}, got {describe(got)}")

    def close(self, got, expected, case: str, rtol: float = 1e-5, atol: float = 1e-6) -> None:
        """``np.allclose`` with the shapes required to match."""
        self.cases += 1
        try:
            g = _as_array(got).astype(float)
        except (TypeError, ValueError, RuntimeError):
            self.fail(f"{case} — expected a number or an array, got {describe(got)}")
        e = _as_array(expected).astype(float)
        if g.shape != e.shape:
            self.fail(f"{case} — expected shape {e.shape}, got shape {g.shape} ({describe(got)})")
        if not np.allclose(g, e, rtol=rtol, atol=atol, equal_nan=True):
            if e.ndim == 0 or e.size == 1:
                self.fail(f"{case} — expected {describe(expected)}, got {describe(got)}")
            diff = np.argwhere(~np.isclose(g, e, rtol=rtol, atol=atol, equal_nan=True))
            at = tuple(int(c) for c in diff[0])
            self.fail(f"{case} — {len(diff)} of {e.size} entries differ; the first at index {at}: "
                      f"expected {float(e[at]):.6g}, got {float(g[at]):.6g}")

    def true(self, condition: bool, case: str, message: str) -> None:
        """A property of the answer that must hold; ``message`` says what was wrong."""
        self.cases += 1
        if not condition:
            self.fail(f"{case} — {message}")

    # ------------------------------------------------------------------ context manager
    def __enter__(self) -> Grader:
        import torch

        # One torch thread while checking, as everywhere in the kit (two threads on two busy cores
        # crawl); the caller's setting is restored on exit.
        self._threads = torch.get_num_threads()
        torch.set_num_threads(1)
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        import torch

        torch.set_num_threads(self._threads)
        if exc_type is not None and exc_type is not _Stop and issubclass(exc_type, Exception):
            # The answer came back in a form the check could not use (a string for a number, ...).
            self._verdict = CheckResult(self.name, FAILED, f"could not use the answer of {self.what}() "
                                        f"({exc_type.__name__}: {exc}); check its type and shape", self.cases)
            return True
        return exc_type is _Stop

    def result(self) -> CheckResult:
        verdict = self._verdict
        if verdict is None:
            verdict = CheckResult(self.name, PASSED, f"passed ({self.cases} cases)", self.cases)
        if not verdict.passed and os.environ.get(STRICT_ENV, "") not in ("", "0"):
            raise AssertionError(str(verdict))
        return verdict
