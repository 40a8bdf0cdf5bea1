"""The ``ultra-lite`` command line.

One module of this package per command group adds its sub-commands through a
``register(subparsers)`` function: :mod:`.demo` (``demo``), :mod:`.bench` (``bench``),
:mod:`.experiments` (``train``, ``transfer``, ``evaluate``, ``reproduce``, ``report``), :mod:`.viz`
(``view``, ``figures``), :mod:`.perception` (``pretrain-encoder``), :mod:`.skills`
(``skills``) and :mod:`.targets` (``targets``). The CLI is the top layer: it may import every other, and nothing of the library
imports it (``docs/design.md``).

What every command shares is here:

* **Arguments.** ``--seed`` is a seed (an integer from 0 to 2**32 - 1), ``--out`` an output
  directory and ``--json`` an output file: :func:`seed_arg`, :func:`out_dir_arg` and
  :func:`out_file_arg` check them while the arguments are parsed, so a bad value is an argparse
  error before anything is written. :func:`build_parser` gives every command's options of those
  names these checks (a module may also name them itself).
* **Errors.** The package's own errors (bad input, a refused resume, a locked run directory, a
  missing or corrupt file) are printed as one line, ``ultra-lite: error: ...``, with exit status
  1; ``--debug`` (before or after the command) shows the traceback instead.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

COMMAND_MODULES = (
    "ultra_lite.cli.demo",  # demo
    "ultra_lite.cli.bench",  # bench
    "ultra_lite.cli.experiments",  # train, transfer, evaluate, reproduce, report
    "ultra_lite.cli.viz",  # view, figures
    "ultra_lite.cli.perception",  # pretrain-encoder
    "ultra_lite.cli.skills",  # skills
    "ultra_lite.cli.targets",  # targets
)

SEED_MAX = 2**32 - 1
RESUMABLE = ("train", "transfer", "reproduce")
"""The commands whose work resumes from its checkpoints when run again (what Ctrl-C may promise)."""


def seed_arg(text: str) -> int:
    """argparse type of a seed: an integer from 0 to :data:`SEED_MAX`."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer (a seed is 0 to {SEED_MAX})") from None
    if not 0 <= n <= SEED_MAX:
        raise argparse.ArgumentTypeError(f"{n}: a seed is an integer from 0 to {SEED_MAX}")
    return n


def out_dir_arg(text: str):
    """argparse type of an output directory (:func:`~ultra_lite.provenance.check_output_path`)."""
    from ultra_lite.provenance import check_output_path

    try:
        return check_output_path(text, "dir", what="")
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e).lstrip()) from None


def out_file_arg(text: str):
    """argparse type of an output file (:func:`~ultra_lite.provenance.check_output_path`)."""
    from ultra_lite.provenance import check_output_path

    try:
        return check_output_path(text, "file", what="")
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e).lstrip()) from None


SHARED_TYPES = {"seed": seed_arg, "out": out_dir_arg, "json": out_file_arg}
"""Option dest -> the check every command's option of that name gets (module docstring)."""


def _subparsers(parser: argparse.ArgumentParser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in dict.fromkeys(action.choices.values()):  # aliases map to the same parser
                yield sub
                yield from _subparsers(sub)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="ultra-lite", description="ULTRA (CVPR 2020) on a laptop CPU.")
    p.add_argument("--debug", action="store_true", help="show the traceback of an error")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    for sp in _subparsers(p):
        for action in sp._actions:
            plain = (int,) if action.dest == "seed" else (None, str, Path)
            if action.dest in SHARED_TYPES and action.option_strings and action.nargs is None and action.type in plain:
                action.type = SHARED_TYPES[action.dest]
        if not any(a.dest == "debug" for a in sp._actions):
            sp.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show the traceback of an error")
    return p


def package_errors() -> tuple[type[BaseException], ...]:
    """The errors the CLI reports in one line: bad input (``ValueError``, which ``SceneError``,
    ``PoseError``, ``SplitError`` and the perception ``EncoderError`` are), files (``OSError``:
    missing, unwritable, ...), checkpoints and locked run directories."""
    from ultra_lite.runs import CheckpointError, RunDirLocked

    errors: list[type[BaseException]] = [ValueError, OSError, CheckpointError, RunDirLocked]
    try:
        from ultra_lite.perception.encoder import EncoderError
    except ImportError:
        pass
    else:
        errors.append(EncoderError)
    return tuple(errors)


def error_line(e: BaseException) -> str:
    """One line for an error: its message (an OS error as ``FILE: reason``)."""
    if isinstance(e, OSError) and e.strerror and e.filename:
        msg = f"{e.filename}: {e.strerror}"
    else:
        msg = str(e) or type(e).__name__
    return f"ultra-lite: error: {msg}"


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        if args.debug:
            raise
        resumes = args.command in RESUMABLE
        print("ultra-lite: interrupted" + (" (a run resumes from its last checkpoint with the same command)"
                                           if resumes else ""), file=sys.stderr)
        return 130
    except Exception as e:
        if args.debug or not isinstance(e, package_errors()):
            raise
        print(error_line(e) + " (--debug shows the traceback)", file=sys.stderr)
        return 1
