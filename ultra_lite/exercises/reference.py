"""What a visible check compares with, without the reference solutions in the package.

The reference solutions live in the instructor part of the repository (``instructor/solutions/``),
which the student release does not include and ``ultra_lite`` never imports. A visible check
still reads like ``want = solution.reptile_update(theta, tilde, beta)``: ``solution`` is a
:class:`Reference`, which answers from the outputs recorded for the check's *fixed* inputs
(``ultra_lite/exercises/expected/nbNN.pt``, written by ``python -m instructor record``). Values
for fixed inputs are feedback, not a grade: the grade comes from the hidden tests, which draw new
inputs each time and run outside the student's kernel (``instructor/hidden/``).

Three modes (:func:`set_mode`, or ``$ULTRA_LITE_REFERENCE``): ``replay`` (the default: the
recorded outputs), ``record`` (call the instructor's solution and keep its output) and ``live``
(call the instructor's solution, as the hidden tests do). A recorded output is keyed by the check, the function, a fingerprint of the
arguments and its rank among identical calls, so an answer that calls :class:`Reference` itself
gets nothing it can use: the call is refused like any delegation (the callables share one code
object, which every check forbids).
"""

from __future__ import annotations

import contextvars
import hashlib
import importlib
import os
from pathlib import Path

import numpy as np

EXPECTED_DIR = Path(__file__).resolve().parent / "expected"
MODES = ("replay", "record", "live")
MODE_ENV = "ULTRA_LITE_REFERENCE"
"""``live`` in the environment makes a kernel's checks call the instructor's solutions (the
instructor's own runs, and the tests, whose random encoder the recorded values were not made with)."""
_mode = {"name": (os.environ.get(MODE_ENV, "").strip() or "replay")}
if _mode["name"] not in MODES:
    raise ValueError(f"{MODE_ENV}={_mode['name']!r}: expected one of {MODES}")
_recorded: dict[str, dict] = {}
_fresh: dict[str, dict] = {}
_current = contextvars.ContextVar("ultra_lite_current_check", default=None)


def set_mode(name: str) -> None:
    if name not in MODES:
        raise ValueError(f"mode={name!r}: expected one of {MODES}")
    _mode["name"] = name


def mode() -> str:
    return _mode["name"]


class _CheckScope:
    """The check now running and how often each fingerprint was asked for in it."""

    def __init__(self, name: str):
        self.name = name
        self.seen: dict[str, int] = {}


def begin_check(name: str) -> None:
    """Called by :class:`~ultra_lite.exercises.grading.Grader` when a check starts."""
    _current.set(_CheckScope(name))


# --------------------------------------------------------------------------- encoding values


def _fingerprint(value, h) -> None:
    import torch
    from torch import nn

    if isinstance(value, torch.Tensor):
        v = value.detach().cpu()
        h.update(f"T{v.dtype}{tuple(v.shape)}".encode())
        h.update(v.contiguous().numpy().tobytes())
    elif isinstance(value, np.ndarray):
        h.update(f"A{value.dtype}{value.shape}".encode())
        h.update(np.ascontiguousarray(value).tobytes())
    elif isinstance(value, nn.Module):
        h.update(type(value).__name__.encode())
        for p in value.state_dict().values():
            _fingerprint(p, h)
    elif isinstance(value, dict):
        h.update(b"{")
        for k in sorted(value, key=repr):
            h.update(repr(k).encode())
            _fingerprint(value[k], h)
        h.update(b"}")
    elif isinstance(value, (list, tuple)):
        h.update(b"[" if isinstance(value, list) else b"(")
        for v in value:
            _fingerprint(v, h)
        h.update(b"]")
    elif isinstance(value, (str, int, float, bool, type(None), np.generic)):
        h.update(repr(value.item() if isinstance(value, np.generic) else value).encode())
    else:  # an env, a graph, a policy: the check's fixed inputs make its identity by type enough
        h.update(type(value).__qualname__.encode())


def fingerprint(args, kwargs) -> str:
    h = hashlib.sha1()
    _fingerprint(list(args), h)
    _fingerprint(dict(kwargs), h)
    return h.hexdigest()[:16]


def _encode(value):
    """A form ``torch.save`` / ``torch.load(weights_only=True)`` keep: tensors, numbers, strings,
    lists, tuples and dicts (arrays, modules and named tuples tagged so they come back alike)."""
    import dataclasses

    import torch
    from torch import nn

    if isinstance(value, torch.Tensor):
        return value.detach().cpu().clone()
    if isinstance(value, np.ndarray):
        return {"__ndarray__": torch.from_numpy(np.ascontiguousarray(value)).clone(), "dtype": str(value.dtype)}
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, nn.Module):
        return {"__module_parameters__": [p.detach().clone() for p in value.parameters()]}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {"__dataclass__": type(value).__name__,
                "fields": {f.name: _encode(getattr(value, f.name)) for f in dataclasses.fields(value)}}
    if isinstance(value, dict):
        return {"__dict__": [(_encode(k), _encode(v)) for k, v in value.items()]}
    if isinstance(value, tuple):
        return {"__tuple__": [_encode(v) for v in value]}
    if isinstance(value, list):
        return [_encode(v) for v in value]
    if isinstance(value, (str, int, float, bool, type(None))):
        return value
    raise TypeError(f"cannot record a {type(value).__name__} as a check's expected value")


class RecordedModule:
    """A recorded ``torch.nn.Module``: its parameters, in order."""

    def __init__(self, params):
        self._params = params

    def parameters(self):
        return iter(self._params)


class RecordedDataclass:
    """A recorded dataclass: its fields as attributes."""

    def __init__(self, name, fields):
        self.__dict__.update(fields)
        self._name = name


def _decode(value):
    if isinstance(value, list):
        return [_decode(v) for v in value]
    if isinstance(value, dict):
        if "__ndarray__" in value:
            return value["__ndarray__"].numpy().astype(value["dtype"])
        if "__module_parameters__" in value:
            return RecordedModule(value["__module_parameters__"])
        if "__dataclass__" in value:
            return RecordedDataclass(value["__dataclass__"], {k: _decode(v) for k, v in value["fields"].items()})
        if "__tuple__" in value:
            return tuple(_decode(v) for v in value["__tuple__"])
        if "__dict__" in value:
            return {_decode(k): _decode(v) for k, v in value["__dict__"]}
    return value


# --------------------------------------------------------------------------- the stand-in


def expected_path(module: str) -> Path:
    return EXPECTED_DIR / f"{module}.pt"


def _load(module: str) -> dict:
    if module not in _recorded:
        import torch

        path = expected_path(module)
        if not path.exists():
            raise FileNotFoundError(f"{path}: the expected values of notebook {module[2:]}'s checks are missing "
                                    "(the instructor writes them with `python -m instructor record`)")
        _recorded[module] = torch.load(path, weights_only=True)
    return _recorded[module]


def save_recorded(module: str) -> Path:
    """Write what :func:`set_mode` ``("record")`` collected for one notebook's checks."""
    import torch

    EXPECTED_DIR.mkdir(exist_ok=True)
    path = expected_path(module)
    torch.save(dict(sorted(_fresh.get(module, {}).items())), path)
    _recorded.pop(module, None)
    return path


def _answer(module: str, name: str, args, kwargs, post=None):
    scope = _current.get()
    check = scope.name if scope is not None else "-"
    fp = fingerprint(args, kwargs)
    rank = 0
    if scope is not None:
        rank = scope.seen.get(f"{name}:{fp}", 0)
        scope.seen[f"{name}:{fp}"] = rank + 1
    key = f"{check}/{name}{'+' + post.__name__ if post is not None else ''}/{fp}/{rank}"
    if _mode["name"] in ("record", "live"):
        real = getattr(importlib.import_module(f"instructor.solutions.{module}"), name)
        out = real(*args, **kwargs)
        if post is not None:
            out = post(out, *args, **kwargs)
        if _mode["name"] == "record":
            _fresh.setdefault(module, {})[key] = _encode(out)
        return out
    table = _load(module)
    if key not in table:
        raise LookupError(f"no expected value recorded for {key} (the instructor reruns `python -m instructor record`)")
    return _decode(table[key])


def _reference_call(self, *args, **kwargs):
    return _answer(self.module, self.name, args, kwargs)


class _Bound:
    def __init__(self, module: str, name: str):
        self.module, self.name = module, name
        self.__qualname__ = name
        self.__module__ = f"instructor.solutions.{module}"

    __call__ = _reference_call

    @property
    def __code__(self):  # what the checks' forbid= watches: every reference callable shares it
        return _answer.__code__

    @property
    def __name__(self):
        return self.name


class Reference:
    """``Reference("nb05").reptile_update(...)``: the recorded (or, for the instructor, live)
    output of the reference solution of that exercise."""

    def __init__(self, module: str):
        self._module = module

    def derive(self, name: str, post):
        """A callable giving ``post(output, *args)`` of the reference solution: for what a recorded
        value cannot carry (the gradients a loss sends to its inputs, say)."""
        module = self._module

        def derived(*args, **kwargs):
            return _answer(module, name, args, kwargs, post)

        return derived

    def __getattr__(self, name: str) -> _Bound:
        if name.startswith("_"):
            raise AttributeError(name)
        return _Bound(self._module, name)
