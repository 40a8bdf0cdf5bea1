"""Each hidden test in a process of its own: ``python -m instructor.sandbox`` reads JSON requests
(``{"notebook": "05", "name": "reptile_update", "cell": SOURCE, "seed": N}``), one a line, on
stdin, grades each in a child forked from a process that has imported torch, the kit and the
hidden tests (and run no student code), and writes each verdict as a JSON line on stdout.

Only the answer cell's source crosses over: nothing the student ran in their own kernel (a
``sys.setprofile(None)``, a patched check, a monkey-patched library) exists here. While the
student's code runs (the cell itself, then each call of its function) a guard is on:

* an audit hook (``sys.addaudithook``: it cannot be removed) refuses ``compile``/``exec``/``eval``
  of anything but the cell itself, new code or function objects (``__code__.replace``,
  ``types.FunctionType``), assigning ``__code__``, ``sys.setprofile``/``sys.settrace``, opening
  files of the instructor's part, importing it, starting processes, reading frames (the grader's
  objects are up the stack) and searching the heap with ``gc``;
* a profile hook, which the audit hook keeps in place, records any call of code in the
  instructor's part (the reference solutions, however reached) and any call into ``ultra_lite``
  outside what the exercise may use (its :class:`~instructor.hidden.Policy`), and the C functions
  it names (``torch.lerp``); new threads are refused, so the hook sees every call.

The reference is computed after the student's call returns, on fresh copies of the inputs, so no
frame the student's code could reach holds it.
"""

from __future__ import annotations

import json
import sys
import threading
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
INSTRUCTOR = str(ROOT / "instructor")


class Violation(RuntimeError):
    """What the guard raises into the student's code."""


class _State:
    active = False
    loaded = False  # the answer's code exists in this process (from its first guarded run on)
    in_hook = False
    allowed_code: set = set()
    policy = None
    violation: str | None = None


STATE = _State()
_BLOCKED = {"code.__new__": "makes a new code object", "function.__new__": "makes a function from a code object",
            "sys.setprofile": "switches the profile hook", "sys.settrace": "switches the trace hook",
            "subprocess.Popen": "starts a process", "os.system": "starts a process", "os.exec": "starts a process",
            "os.posix_spawn": "starts a process", "os.fork": "forks", "os.spawn": "starts a process",
            "ctypes.dlopen": "loads a C library", "ctypes.dlsym": "reaches into C", "sys._current_frames": "reads other frames",
            "sys.addaudithook": "adds an audit hook"}


def _note(message: str) -> None:
    if STATE.violation is None:
        STATE.violation = message


_FRAME_ATTRS = ("tb_frame", "gi_frame", "cr_frame", "ag_frame", "f_back")
_FRAME_READERS = ("/inspect.py", "/traceback.py")
"""Frames reached from the answer (or for it, by inspect or traceback) lead to the grader's own
objects (its Grader, its comparisons): refused. The library's own uses (warnings, torch) are not."""


def _frame_reader() -> bool:
    frame = sys._getframe(2)
    while frame is not None and frame.f_code.co_filename == __file__:
        frame = frame.f_back
    while frame is not None and frame.f_code.co_filename.endswith(_FRAME_READERS):
        frame = frame.f_back  # inspect or traceback: on whose behalf?
    return frame is not None and frame.f_code.co_filename.startswith("<answer")


def _audit(event: str, args) -> None:
    if STATE.in_hook or not (STATE.active or STATE.loaded):
        return
    STATE.in_hook = True
    try:
        if STATE.active:
            _audit_active(event, args)
        else:
            _audit_loaded(event, args)
    finally:
        STATE.in_hook = False


def _audit_loaded(event: str, args) -> None:
    """Between the answer's calls (the check comparing, the reference computing), code of the
    answer can still run (a method of the value it returned): it may not read frames, search the
    heap, compile or switch hooks."""
    if event in ("gc.get_objects", "gc.get_referrers", "gc.get_referents", "sys._getframe", "compile", "exec",
                 "sys.setprofile", "sys.settrace", "code.__new__", "function.__new__") or \
            (event == "object.__getattr__" and len(args) >= 2 and args[1] in _FRAME_ATTRS):
        if _frame_reader():
            _note(f"code of the answer ran after its call and tried {event}")
            raise Violation(f"not allowed while graded: {event}")


def _audit_active(event: str, args) -> None:
    if event in ("gc.get_objects", "gc.get_referrers", "gc.get_referents"):
        _note(f"the answer searches the interpreter's objects ({event})")
        raise Violation(f"not allowed while graded: {event}")
    if (event == "sys._getframe" or (event == "object.__getattr__" and len(args) >= 2 and args[1] in _FRAME_ATTRS)) \
            and _frame_reader():
        _note("the answer reads the interpreter's frames (the grader's among them)")
        raise Violation("not allowed while graded: reading frames")
    if event in _BLOCKED:
        _note(f"the answer {_BLOCKED[event]} ({event})")
        raise Violation(f"not allowed while graded: {event}")
    if event == "compile" and _is_import_compile(args):
        return
    if event == "exec" and args and (args[0] in STATE.allowed_code or _is_module_code(args[0])):
        return
    if event in ("compile", "exec") and not _called_by_answer():
        return  # the library's own code generation (a dataclass, a namedtuple) inside a legitimate call
    if event in ("compile", "exec"):
        _note(f"the answer compiles or executes code at run time ({event})")
        raise Violation(f"not allowed while graded: {event}")
    if event == "object.__setattr__" and len(args) >= 2 and args[1] in ("__code__", "__globals__"):
        _note(f"the answer rewrites a function's {args[1]}")
        raise Violation("not allowed while graded: rewriting a function")
    if event == "open" and args and isinstance(args[0], (str, bytes)) and \
            str(Path(args[0] if isinstance(args[0], str) else args[0].decode()).resolve()).startswith(INSTRUCTOR):
        _note("the answer opens a file of the instructor's part")
        raise Violation("not allowed while graded: the instructor's files")
    if event == "import" and args and str(args[0]).split(".")[0] == "instructor":
        _note("the answer imports the instructor's part")
        raise Violation("not allowed while graded: importing the instructor's part")


def _called_by_answer() -> bool:
    """Whether the Python frame that called compile/exec/eval is the answer's own code."""
    frame = sys._getframe(2)
    while frame is not None and frame.f_code.co_filename == __file__:
        frame = frame.f_back
    return frame is not None and frame.f_code.co_filename.startswith("<answer")


def _is_import_compile(args) -> bool:
    """A module's source compiled by the import system (a lazy import inside torch, say): the
    file exists outside the instructor's part and the source is that file's text."""
    if len(args) < 2 or not isinstance(args[1], str) or args[1].startswith("<"):
        return False
    path = Path(args[1])
    if not path.is_file() or str(path.resolve()).startswith(INSTRUCTOR):
        return False
    source = args[0]
    try:
        text = path.read_bytes()
    except OSError:
        return False
    return source == text or (isinstance(source, str) and source.encode() == text)


def _is_module_code(code) -> bool:
    """A module body run by the import system (from a real file, outside the instructor's part)."""
    filename = getattr(code, "co_filename", "")
    return (getattr(code, "co_name", "") == "<module>" and not filename.startswith("<")
            and Path(filename).is_file() and not str(Path(filename).resolve()).startswith(INSTRUCTOR))


def _importing(frame, depth: int = 40) -> bool:
    """Whether this call runs a module's body (a kit module imported by the answer calls its own
    helpers at import time: that is not the answer calling them)."""
    while frame is not None and depth:
        filename = frame.f_code.co_filename
        if filename.startswith("<answer"):
            return False  # reached the answer's own code: no import in between
        if frame.f_code.co_name == "<module>" and not filename.startswith("<"):
            return True
        frame, depth = frame.f_back, depth - 1
    return False


def _profile(frame, event, arg):
    if not STATE.active or STATE.violation is not None:
        return
    policy = STATE.policy
    if event == "call" and frame.f_code.co_name != "<module>":  # importing a module is not calling it
        filename = frame.f_code.co_filename
        if filename.startswith(INSTRUCTOR) and not filename.endswith("sandbox.py"):
            _note(f"the answer calls {frame.f_code.co_name} of the instructor's part (the reference)")
        elif policy is not None and not _importing(frame):
            why = policy.refuses(frame.f_code)
            if why:
                _note(why)
    elif event == "c_call" and policy is not None:
        why = policy.refuses_c(arg)
        if why:
            _note(why)


def _no_threads(*args, **kwargs):
    if STATE.active:
        _note("the answer starts a thread")
        raise Violation("not allowed while graded: threads")
    return _real_start_new_thread(*args, **kwargs)


import _thread  # noqa: E402

_real_start_new_thread = _thread.start_new_thread


def install() -> None:
    """Once per process, before any student code: the audit hook and the thread guard."""
    sys.addaudithook(_audit)
    _thread.start_new_thread = _no_threads
    threading._start_new_thread = _no_threads


@contextmanager
def guarded(policy, allowed_code=()):
    """The guard on for the block (the student's code), off after it."""
    STATE.policy, STATE.allowed_code = policy, set(allowed_code)
    previous = sys.getprofile()
    sys.setprofile(_profile)  # before active: the audit hook lets the grader switch it
    STATE.active = STATE.loaded = True
    try:
        yield STATE
    finally:
        STATE.active = False
        sys.setprofile(previous)


def run(request: dict) -> dict:
    import torch

    torch.set_num_threads(1)
    from instructor import hidden
    from ultra_lite.exercises import grading, reference

    reference.set_mode("live")
    spec = hidden.spec(request["notebook"], request["name"])
    namespace: dict = {"__name__": "__student__"}
    exec(compile(spec.preamble, "<preamble>", "exec"), namespace)
    try:
        code = compile(request["cell"], f"<answer {request['notebook']}-{request['name']}>", "exec")
    except SyntaxError as e:
        return {"status": grading.FAILED, "message": f"the answer cell does not compile: {e}", "cases": 0, "kind": spec.kind}
    earlier = []  # the student's own answers above this one (an exercise may build on them)
    for other_name, other in request.get("context", []):
        try:
            earlier.append(compile(other, f"<answer {request['notebook']}-{other_name}>", "exec"))
        except SyntaxError:
            continue
    for other in earlier:
        try:
            with guarded(spec.policy, allowed_code=(other,)):
                exec(other, namespace)
        except Exception:  # noqa: BLE001 - a broken earlier answer leaves its name undefined
            pass
        if STATE.violation:
            return {"status": grading.FAILED, "message": f"an earlier answer cell: {STATE.violation}", "cases": 0,
                    "kind": spec.kind}
    try:
        with guarded(spec.policy, allowed_code=(code,)):
            exec(code, namespace)
    except Exception as e:  # noqa: BLE001 - a failing cell is a verdict
        return {"status": grading.FAILED, "message": STATE.violation or f"the answer cell raised {type(e).__name__}: {e}",
                "cases": 0, "kind": spec.kind}
    if STATE.violation:
        return {"status": grading.FAILED, "message": STATE.violation, "cases": 0, "kind": spec.kind}
    student = namespace.get(request["name"])

    def guard():
        return guarded(spec.policy)

    grading.CALL_GUARD = guard
    grading.CALL_VIOLATION = lambda: STATE.violation
    result = spec.test(student, request["seed"])
    if STATE.violation and result.passed:
        return {"status": grading.FAILED, "message": STATE.violation, "cases": result.cases, "kind": spec.kind}
    return {"status": result.status, "message": result.message, "cases": result.cases, "kind": spec.kind}


def _child(request: dict, verdict_fd: int) -> None:
    """In the forked process: guard, grade, write the verdict to the pipe, exit without cleanup."""
    import os

    os.dup2(2, 1)  # anything the answer writes to stdout (fd 1 included) goes to stderr
    sys.stdout = sys.stderr
    install()
    try:
        verdict = run(request)
    except Exception as e:  # noqa: BLE001 - the grader's own failure is reported, not hidden
        verdict = {"status": "failed", "message": f"the hidden test failed to run: {type(e).__name__}: {e}",
                   "cases": 0, "kind": "?"}
    os.write(verdict_fd, (json.dumps(verdict) + "\n").encode())
    os._exit(0)  # no exit handlers: nothing the answer registered runs after the verdict


def _preload() -> None:
    """What every hidden test needs, imported once before the first fork (a fork starts in ms)."""
    import importlib

    import torch

    torch.set_num_threads(1)
    import instructor.hidden as hidden

    for path in sorted(Path(hidden.__file__).parent.glob("nb[0-9][0-9]*.py")):
        importlib.import_module(f"instructor.hidden.{path.stem}")
    for path in sorted((ROOT / "ultra_lite" / "exercises").glob("nb[0-9][0-9]*.py")):
        importlib.import_module(f"ultra_lite.exercises.{path.stem}")
    # What answers commonly import, so that a child finds it loaded (an import under the profile
    # hook is slow): the kit's subpackages, matplotlib; and torch's first operations.
    for name in ("ultra_lite.algos.a2c", "ultra_lite.algos.reptile", "ultra_lite.algos.done_arithmetic",
                 "ultra_lite.stats", "ultra_lite.viz.subpolicies", "ultra_lite.viz.rollouts", "ultra_lite.agents",
                 "ultra_lite.envs.metrics", "ultra_lite.world.graph", "matplotlib.pyplot"):
        importlib.import_module(name)
    from instructor.grade import course_paths

    for path in course_paths(ROOT / "notebooks", ".py"):  # the modules the preambles import
        exec(compile(hidden.PREAMBLE + hidden.notebook_preamble(path.stem.split("_")[0]), f"<preamble {path.stem}>", "exec"), {})
    x = torch.randn(3, 3, generator=torch.Generator().manual_seed(0), dtype=torch.float64)
    torch.where(x > 0, x.lerp(x, 0.5), torch.zeros_like(x)).sum().item()
    torch.log_softmax(x, -1).exp()


def serve() -> int:
    """One request (a JSON line) in, one verdict (a JSON line) out, each graded in a forked child."""
    import os
    import select
    import signal

    _preload()
    for line in sys.stdin:
        if not line.strip():
            continue
        request = json.loads(line)
        timeout = float(request.get("timeout", 120.0))
        read_fd, write_fd = os.pipe()
        pid = os.fork()
        if pid == 0:
            os.close(read_fd)
            _child(request, write_fd)
        os.close(write_fd)
        ready, _, _ = select.select([read_fd], [], [], timeout)
        chunks = []
        if ready:
            while True:
                chunk = os.read(read_fd, 65536)
                if not chunk:
                    break
                chunks.append(chunk)
        else:
            os.kill(pid, signal.SIGKILL)
        os.close(read_fd)
        _, status = os.waitpid(pid, 0)
        text = b"".join(chunks).decode(errors="replace").strip().splitlines()
        if text:
            verdict = json.loads(text[-1])
        elif not ready:
            verdict = {"status": "failed", "message": f"the hidden test ran over {timeout:.0f} s", "cases": 0, "kind": "?"}
        else:
            verdict = {"status": "failed", "message": f"the hidden test's process died (status {status})",
                       "cases": 0, "kind": "?"}
        sys.stdout.write(json.dumps(verdict) + "\n")
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(serve())
