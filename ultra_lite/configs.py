"""What every config dataclass of the kit shares: defaults read off the class, rebuilding from
``config.json``, and overrides of any field from the command line (``--set SECTION.FIELD=VALUE``).

Each algorithm's config lives beside its algorithm (``algos.a2c.A2CConfig``,
``algos.ultra.MetaTrainConfig``, ``algos.transfer.TransferConfig``, ``algos.baselines``'
pre-training configs, ``algos.diayn.DIAYNConfig``, ``algos.icm.ICMConfig``), and each default is
written once, there: another config that shares a setting reads it with :func:`default_of`
instead of repeating the number (or making a throwaway instance). A profile
(``experiments.profiles``) is a set of budgets over these configs.

An override names a field by its path from a config, ``reptile_beta`` or ``a2c.gamma``; its
text is converted to the field's type (:func:`coerce`): an unknown field, a value of the wrong
type, a value outside a field's choices (a config's ``CHOICES``) or outside its range (a config's
``RANGES``: a :class:`Range` per numeric field, e.g. learning rates > 0, 0 < γ <= 1, counts >= 1,
K and N bounded so that the networks fit memory) is a ``ValueError`` naming the field and the
value. The configs check their own ranges when built (:func:`check_config`), and a ``--set`` key
given twice is refused (:func:`overrides_dict`). This module imports nothing of the package: every layer may use it.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
from dataclasses import MISSING, fields, is_dataclass


def default_of(cls, name: str):
    """The default of field ``name`` of dataclass ``cls`` (no instance is made)."""
    for f in fields(cls):
        if f.name == name:
            if f.default is not MISSING:
                return f.default
            if f.default_factory is not MISSING:
                return f.default_factory()
            raise ValueError(f"{cls.__name__}.{name} has no default")
    raise ValueError(f"{cls.__name__} has no field {name!r}")


def config_from_dict(cls, d: dict):
    """Rebuild a (nested) config dataclass from its ``asdict``; unknown keys are an error."""
    out = cls()
    unknown = sorted(set(d) - {f.name for f in fields(cls)})
    if unknown:
        raise ValueError(f"{cls.__name__}: unknown settings {unknown}")
    for k, v in d.items():
        cur = getattr(out, k)
        setattr(out, k, config_from_dict(type(cur), v) if is_dataclass(cur) and isinstance(v, dict) else v)
    return out


# --------------------------------------------------------------------------- ranges


@dataclasses.dataclass(frozen=True)
class Range:
    """The values a numeric field may take: ``low`` and ``high`` (None: unbounded), each bound
    included unless ``open_low`` / ``open_high``; ``what`` says why, for the error."""

    low: float | None = None
    high: float | None = None
    open_low: bool = False
    open_high: bool = False
    what: str = ""

    def __contains__(self, x) -> bool:
        if not isinstance(x, (int, float)) or isinstance(x, bool) or not math.isfinite(x):
            return False
        if self.low is not None and (x <= self.low if self.open_low else x < self.low):
            return False
        return not (self.high is not None and (x >= self.high if self.open_high else x > self.high))

    def text(self) -> str:
        def num(v):
            return str(int(v)) if float(v).is_integer() and abs(v) < 1e15 else f"{v:g}"

        lo = None if self.low is None else f"{num(self.low)} {'<' if self.open_low else '<='} "
        hi = None if self.high is None else f" {'<' if self.open_high else '<='} {num(self.high)}"
        if lo and hi:
            body = f"{lo}x{hi}"
        elif lo:
            body = f"{'>' if self.open_low else '>='} {num(self.low)}"
        elif hi:
            body = hi.strip()
        else:
            body = "a finite number"
        return body + (f" ({self.what})" if self.what else "")


def positive(what: str = "", high: float | None = None) -> Range:
    """``x > 0`` (a learning rate, a norm), at most ``high``."""
    return Range(0, high, open_low=True, what=what)


def at_least(low: float, high: float | None = None, what: str = "") -> Range:
    """``low <= x <= high`` (a count: ``at_least(1)``)."""
    return Range(low, high, what=what)


SEED_RANGE = Range(0, 2**32 - 1, what="a seed")
UNIT = Range(0, 1, what="a fraction")
LEARNING_RATE = positive("a learning rate", high=10.0)


OPTIONS_RANGE = at_least(1, 32, "K sub-policies: the diagnostics hold 256 x K x K x 5 numbers")
OPTION_LEN_RANGE = at_least(1, 100, "N primitive steps an option")
ENVS_RANGE = at_least(1, 256, "parallel envs: each holds a scene and its observation buffers")
IMAGE_RANGE = at_least(8, 256, "pixels a side")
STEPS_RANGE = at_least(1, 10_000, "steps")
COUNT = at_least(1, what="a count")
NONNEG = at_least(0)


def ranges_of(cls) -> dict:
    """Field -> :class:`Range` of config class ``cls``: its ``RANGES`` and its bases' (a subclass's
    own win)."""
    out: dict = {}
    for klass in reversed(getattr(cls, "__mro__", (cls,))):
        out.update(vars(klass).get("RANGES", {}) or {})
    return out


def check_value(cls, name: str, value, where: str | None = None) -> None:
    """``ValueError`` naming the field and the value when ``value`` is outside ``cls``'s range for
    ``name`` (no range: any value passes)."""
    rng = ranges_of(cls).get(name)
    if rng is not None and value not in rng:
        head = f"--set {where}={value}: " if where else ""
        raise ValueError(f"{head}{cls.__name__}.{name} must be {rng.text()}, not {value!r}")


def check_config(config, where: str = "") -> None:
    """Every field of ``config`` (and of its nested configs) within its range (:func:`check_value`)
    and its ``CHOICES``; a ``ValueError`` naming the first field outside and its value. The
    configs call it from ``__post_init__``, so a config built with a bad value is refused."""
    cls = type(config)
    choices = getattr(cls, "CHOICES", {}) or {}
    for f in fields(config):
        v = getattr(config, f.name)
        if is_dataclass(v):
            check_config(v, f"{where}{f.name}.")
            continue
        rng = ranges_of(cls).get(f.name)
        if rng is not None and v not in rng:
            raise ValueError(f"{cls.__name__}.{f.name} = {v!r}: must be {rng.text()}"
                             + (f" (field {where}{f.name})" if where else ""))
        if f.name in choices and v not in choices[f.name]:
            raise ValueError(f"{cls.__name__}.{f.name} = {v!r}: one of " + ", ".join(map(repr, choices[f.name])))


# --------------------------------------------------------------------------- overrides

_SET = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z_][A-Za-z0-9_]*)+)=(.*)$", re.S)
_INT = re.compile(r"^[+-]?\d+$")
_TRUE, _FALSE = ("true", "yes", "1", "on"), ("false", "no", "0", "off")


def overrides_dict(pairs) -> dict:
    """``[(path, value), ...]`` (the ``--set`` options, :func:`set_arg`) as a dict; a path given
    twice is a ``ValueError`` naming it and both values (which one was meant?)."""
    out: dict = {}
    for path, value in pairs or ():
        if path in out:
            raise ValueError(f"--set {path}: given twice ({out[path]!r} and {value!r}); give each field once")
        out[path] = value
    return out


def parse_set(text: str) -> tuple[str, str]:
    """``"SECTION.FIELD=VALUE"`` -> ``("SECTION.FIELD", "VALUE")`` (the text of one ``--set``);
    a ``ValueError`` naming the text otherwise."""
    m = _SET.match(text.strip())
    if not m:
        raise ValueError(f"--set {text!r}: expected SECTION.FIELD=VALUE (for example ultra.reptile_beta=1.0 "
                         "or a2c.gamma=0.95)")
    return m.group(1), m.group(2).strip()


def set_arg(text: str) -> tuple[str, str]:
    """argparse type of ``--set SECTION.FIELD=VALUE`` (:func:`parse_set`): a bad text is an
    argparse error before anything runs; the section, field and value are checked against the
    job's configs before its first write (``experiments.methods.resolve_overrides``)."""
    import argparse

    try:
        return parse_set(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


SET_HELP = ("set any field of the job's configs, SECTION.FIELD=VALUE, repeatable: the method's pre-training "
            "(ultra, no_meta, random_gen, handcrafted, diayn, icm), transfer (meta-testing) or a2c (every "
            "phase); e.g. --set ultra.reptile_beta=1.0 --set a2c.entropy_coef=0.02. Recorded in config.json "
            "and the result; a run made with other settings is not resumed")


def _field_of(cls, name: str, where: str, value: str):
    names = [f.name for f in fields(cls)]
    for f in fields(cls):
        if f.name == name:
            return f
    near = [n for n in names if n.endswith("_" + name) or n.startswith(name + "_")][:1] or \
        difflib.get_close_matches(name, names, n=1, cutoff=0.5)
    hint = f" (did you mean {near[0]!r}?)" if near else ""
    raise ValueError(f"--set {where}={value}: {cls.__name__} has no field {name!r}{hint}; its fields: "
                     + ", ".join(names))


def coerce(where: str, type_text: str, value: str):
    """``value`` (text) as a field of annotation ``type_text`` (``int``, ``float``, ``bool``,
    ``str``, ``str | list``); a ``ValueError`` naming ``where`` and the value otherwise."""
    t = type_text.replace(" ", "")
    if t == "bool":
        low = value.lower()
        if low in _TRUE or low in _FALSE:
            return low in _TRUE
        raise ValueError(f"--set {where}={value}: {value!r} is not a boolean (true or false)")
    if t == "int":
        if not _INT.match(value):
            raise ValueError(f"--set {where}={value}: {value!r} is not an integer")
        return int(value)
    if t == "float":
        try:
            x = float(value)
        except ValueError:
            raise ValueError(f"--set {where}={value}: {value!r} is not a number") from None
        if not math.isfinite(x):
            raise ValueError(f"--set {where}={value}: {value!r} is not a finite number")
        return x
    if t == "str":
        return value
    if t in ("str|list", "list|str"):  # a split name, or scene ids separated by commas
        return [s.strip() for s in value.split(",") if s.strip()] if "," in value else value
    raise ValueError(f"--set {where}={value}: a field of type {type_text} cannot be set from the command line")


def _check_typed(where: str, type_text: str, value):
    """A value already typed (an override read back from ``config.json``) checked against its field."""
    t = type_text.replace(" ", "")
    ok = {"bool": lambda v: isinstance(v, bool), "int": lambda v: isinstance(v, int) and not isinstance(v, bool),
          "float": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v),
          "str": lambda v: isinstance(v, str),
          "str|list": lambda v: isinstance(v, (str, list))}.get(t, lambda v: False)
    if not ok(value):
        raise ValueError(f"--set {where}={value!r}: not a value of type {type_text}")
    return float(value) if t == "float" else value


def override(config, path: str, value, where: str | None = None):
    """A copy of ``config`` with the field at ``path`` (``"reptile_beta"``, ``"a2c.gamma"``) set
    to ``value``: a text (``--set``; :func:`coerce` converts it) or a value already typed (read back
    from a ``config.json``); then the config's ``CHOICES`` are checked. Returns ``(new config, the
    typed value)``."""
    where = where or path
    head, _, rest = path.partition(".")
    f = _field_of(type(config), head, where, value)
    cur = getattr(config, head)
    if is_dataclass(cur):
        if not rest:
            raise ValueError(f"--set {where}={value}: {head!r} is a section of {type(config).__name__}, not a "
                             f"field; name one of its fields ({where}.FIELD=VALUE)")
        new, typed = override(cur, rest, value, where)
        return dataclasses.replace(config, **{head: new}), typed
    if rest:
        raise ValueError(f"--set {where}={value}: {type(config).__name__}.{head} is a field, not a section")
    type_text = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type))
    typed = coerce(where, type_text, value) if isinstance(value, str) else _check_typed(where, type_text, value)
    choices = getattr(type(config), "CHOICES", {}).get(head)
    if choices is not None and typed not in choices:
        raise ValueError(f"--set {where}={value}: {type(config).__name__}.{head} is one of "
                         + ", ".join(repr(c) for c in choices) + f", not {typed!r}")
    check_value(type(config), head, typed, where)
    return dataclasses.replace(config, **{head: typed}), typed
