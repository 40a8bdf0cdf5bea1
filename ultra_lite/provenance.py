"""Provenance that travels with every result file: git commit, versions, machine, time."""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def git_commit(root: Path = ROOT) -> str:
    """The checkout's commit, with ``-dirty`` when the tree has uncommitted changes ("unknown" outside git).
    Read-only: ``git --no-optional-locks status`` neither takes ``.git/index.lock`` nor rewrites the
    index, so a sweep's jobs never collide with a ``git commit`` in the same checkout, and a job
    killed mid-call leaves no stale lock."""
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "--no-optional-locks", "status", "--porcelain", "--untracked-files=no"],
                               cwd=root, capture_output=True, text=True).stdout.strip()
        return sha + ("-dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


FINGERPRINTED = ("ultra_lite", "data/episodes", "data/scenes", "data/embeddings", "data/splits.json")
"""What a job's result depends on, besides its seed and settings: the package's Python source and
the data it reads (fixed episodes, scenes, word vectors, splits)."""


_loaded: str | None = None
"""This process's fingerprint of the package tree (:func:`code_fingerprint` with no ``root``)."""


def code_fingerprint(root: Path | None = None) -> str:
    """A short hash (16 hex digits) of every file in :data:`FINGERPRINTED` (``.py`` files only
    under ``ultra_lite``, and not the notebooks' exercises, which students edit and no result
    reads): it changes whenever the code or the data a result depends on changes, committed or
    not. The sweep runner reuses a finished job, and a run directory resumes, only under the same
    fingerprint.

    With no ``root`` it fingerprints this package's tree **once per process** and keeps the value:
    it names the code this process loaded, so a file edited while a run is going changes neither
    what the run records nor whether its next stage may resume (before commit 203fc66 an edit during a
    sweep made the jobs' later stages refuse their own directories). The next process sees the
    edit. A sweep's workers take the sweep's value (:func:`fingerprint_as`). With ``root``, the
    tree under ``root`` is hashed afresh."""
    global _loaded
    if root is not None:
        return _hash_tree(Path(root))
    if _loaded is None:
        _loaded = _hash_tree(ROOT)
    return _loaded


@contextlib.contextmanager
def fingerprint_as(fingerprint: str):
    """Within the block, :func:`code_fingerprint` returns ``fingerprint`` (a sweep's jobs record
    the fingerprint the sweep started with, in every stage's run directory)."""
    global _loaded
    old, _loaded = _loaded, fingerprint
    try:
        yield
    finally:
        _loaded = old


def _hash_tree(root: Path) -> str:
    h = hashlib.sha256()
    for rel in FINGERPRINTED:
        base = root / rel
        files = sorted(base.rglob("*.py" if rel == "ultra_lite" else "*")) if base.is_dir() else [base]
        for f in files:
            if f.is_file() and "__pycache__" not in f.parts and "exercises" not in f.parts:
                h.update(f.relative_to(root).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def versions() -> dict[str, str]:
    """Versions of Python and of the packages that shape results."""
    out = {"python": sys.version.split()[0], "platform": platform.platform()}
    for name in ("ultra_lite", "torch", "numpy", "pymunk", "gymnasium"):
        try:
            mod = __import__(name)
            out[name] = getattr(mod, "__version__", getattr(mod, "version", "?"))
        except ImportError:
            out[name] = "missing"
    return out


def provenance() -> dict:
    """Everything a result file needs to say where it came from."""
    return {
        "git_commit": git_commit(),
        "versions": versions(),
        "cpu_count": os.cpu_count(),
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write a file so that a reader never sees it half-written (write to a temp file, then rename)."""
    atomic_write_bytes(path, text.encode())


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """:func:`atomic_write_text` for bytes (a checkpoint a sweep's worker sent back)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o644)  # mkstemp makes 0600 files
        os.replace(tmp, path)
    except BaseException as e:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(e, OSError) and not e.filename:  # a full disk: name the file it could not write
            raise OSError(e.errno, e.strerror or str(e), str(path)) from None
        raise


def atomic_write_json(path: str | Path, obj) -> None:
    atomic_write_text(path, json.dumps(obj, indent=1, sort_keys=False) + "\n")


def write_output_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to a file the user named (``--json FILE``) without replacing what is not a
    regular file: a symlink is written through (its target is replaced atomically, the link
    stays), a character device or a FIFO (``/dev/null``, ``/dev/stdout``, a named pipe) is written
    into as it is, and anything else that is not a regular file (a directory, a socket, a block
    device) is refused with a ``ValueError`` naming it. A regular or new file is written
    atomically (:func:`atomic_write_text`). Returns the path written."""
    import stat

    path = Path(path)
    try:
        st = os.stat(path)  # follows links: what a write through the name would reach
    except FileNotFoundError:
        st = None
    except OSError as e:
        raise ValueError(f"{path}: cannot be written ({e.strerror})") from None
    if st is not None and (stat.S_ISCHR(st.st_mode) or stat.S_ISFIFO(st.st_mode)):
        with open(path, "w") as f:  # no O_TRUNC on a device: open "w" only truncates a regular file
            f.write(text)
        return path
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise ValueError(f"{path}: exists and is not a regular file (nor a character device or a FIFO); "
                         "name a file")
    target = Path(os.path.realpath(path)) if path.is_symlink() else path
    atomic_write_text(target, text)
    return target


def write_output_json(path: str | Path, obj) -> Path:
    """:func:`write_output_text` of ``obj`` as JSON."""
    return write_output_text(path, json.dumps(obj, indent=1, sort_keys=False) + "\n")


def setup_torch(threads: int = 1) -> None:
    """One torch thread per process and flushed denormals (an update was once 3x slower without)."""
    import torch

    torch.set_num_threads(threads)
    torch.set_flush_denormal(True)


def _nearest_existing(path: Path) -> Path:
    p = path
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def check_output_path(text: str | os.PathLike, kind: str = "dir", what: str = "--out") -> Path:
    """``text`` as a path a command may write its output into, refused (``ValueError`` naming
    ``what`` and the value) before anything is written: empty (it would mean the current
    directory), the filesystem root or the home directory, an existing path of the other kind
    (``kind`` "dir": a directory the output goes into; "file": one file), or a place this user
    cannot write (the nearest existing parent is not a writable directory)."""
    if kind not in ("dir", "file"):
        raise ValueError(f"kind={kind!r}: expected 'dir' or 'file'")
    raw = os.fspath(text)
    if not raw.strip():
        raise ValueError(f"{what} {raw!r}: an empty path (it would write into the current directory); name a "
                         f"{'directory' if kind == 'dir' else 'file'}")
    if "\0" in raw:
        raise ValueError(f"{what} {raw!r}: a path cannot hold a NUL character")
    path = Path(raw).expanduser()
    full = path.resolve()
    if full == Path(full.anchor) or full == Path.home().resolve():
        raise ValueError(f"{what} {raw!r}: refusing to write into {full} (the filesystem root or the home "
                         "directory); name a directory of its own")
    if kind == "dir" and path.exists() and not path.is_dir():
        raise ValueError(f"{what} {raw!r}: exists and is not a directory")
    if kind == "file" and path.is_dir():
        raise ValueError(f"{what} {raw!r}: is a directory; name a file")
    if kind == "file" and path.exists() and not path.is_file():
        import stat

        mode = os.stat(path).st_mode
        if not (stat.S_ISCHR(mode) or stat.S_ISFIFO(mode)):
            raise ValueError(f"{what} {raw!r}: exists and is not a regular file (nor a character device or a "
                             "FIFO); name a file")
        if not os.access(path, os.W_OK):
            raise ValueError(f"{what} {raw!r}: cannot be written (permission denied)")
        return path  # written into as it is (write_output_text)
    base = _nearest_existing(full if kind == "dir" else full.parent)
    if not base.is_dir():
        raise ValueError(f"{what} {raw!r}: cannot be created ({base} is not a directory)")
    if not os.access(base, os.W_OK | os.X_OK):
        raise ValueError(f"{what} {raw!r}: cannot be written ({base}: permission denied)")
    return path
