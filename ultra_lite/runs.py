"""Run directories, checkpoints, locking and seeding. (Each algorithm's config lives beside the
algorithm: ``ultra_lite.configs`` says how.)

A run directory holds (``ultra_lite.records`` names every file a job writes)::

    DIR/config.json          every setting, per stage: {"fingerprint", STAGE: {...}, ...}
    DIR/provenance.json      git commit, versions, machine, time
    DIR/STREAM.jsonl         one line per record of a stream (``meta_train``, ``transfer``, ...)
    DIR/checkpoints/NAME.pt  state dicts (``torch.save``; loaded with ``weights_only=True``); of a
                             numbered series (NAME_000012) only the newest few (prune_checkpoints)
    DIR/checkpoints/NAME.json   sidecar: what the .pt holds, its sha256, the config it was made with
    DIR/.lock                while a process writes the run: its PID (:func:`locked`; removed when it ends)

The budgets of a run (profiles) are ``experiments/profiles.py``'s, the one profile table.

Determinism: every random draw of task ``i`` comes from generators seeded by ``(seed, stream, i)``
(:func:`seeded`), never from global state, so a resumed run only needs the networks, the
optimizers and Π from its last checkpoint to continue exactly where the uninterrupted run would.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import io
import json
import os
import re
import tempfile
import warnings
from dataclasses import asdict, is_dataclass
from pathlib import Path

import numpy as np
import torch

from ultra_lite.provenance import atomic_write_json, provenance

CHECKPOINT_SCHEMA = "ultra_lite.checkpoint/1"


try:
    import fcntl
except ImportError:  # not POSIX: run directories are not locked
    fcntl = None


class CheckpointError(RuntimeError):
    """A checkpoint that is missing, corrupt, or does not match the config it is loaded into."""


class RunDirLocked(RuntimeError):
    """Another live process is writing the run directory (:func:`locked`)."""


def config_hash(cfg) -> str:
    """sha256 of a config's canonical JSON (what a checkpoint must match to be resumed)."""
    d = asdict(cfg) if is_dataclass(cfg) else cfg
    return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]


# --------------------------------------------------------------------------- seeding


def seeded(seed: int, *key: int) -> tuple[np.random.Generator, torch.Generator]:
    """A numpy Generator and a torch.Generator for one stream ``key`` of the run ``seed``
    (``numpy.random.SeedSequence`` spawn keys: independent, reproducible, no global state)."""
    ss = np.random.SeedSequence(seed, spawn_key=tuple(int(k) for k in key))
    a, b = ss.generate_state(2, dtype=np.uint64)
    return np.random.default_rng(int(a)), torch.Generator().manual_seed(int(b) & ((1 << 63) - 1))


STREAM_INIT, STREAM_TASK, STREAM_TRANSFER, STREAM_EVAL = 0, 1, 2, 3


# --------------------------------------------------------------------------- the run directory's lock

LOCK_FILE = ".lock"
"""In a run directory while a process writes it: that process's PID."""

_held: dict[Path, int] = {}
"""Run directories this process holds the lock of -> the open lock file."""
_scopes: list[list[Path]] = []
"""The open :func:`locked` blocks, innermost last, each with the locks taken within it."""


def _holder(lock: Path, fd: int) -> str:
    """Who holds ``lock``: its PID and, where /proc says, its command line."""
    try:
        pid = os.pread(fd, 64, 0).decode(errors="replace").strip()
    except OSError:
        pid = ""
    if not pid.isdigit():
        return "PID unknown"
    try:
        cmd = " ".join(Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace").replace("\0", " ").split())
    except OSError:
        cmd = ""
    return f"PID {pid}" + (f": {cmd[:120]}" if cmd else "")


def _same_file(path: Path, fd: int) -> bool:
    try:
        st, fst = os.stat(path), os.fstat(fd)
    except FileNotFoundError:
        return False
    return (st.st_dev, st.st_ino) == (fst.st_dev, fst.st_ino)


def _open_lock(lock: Path) -> int:
    """Open (or create) ``lock`` without following a symlink and without truncating: a ``.lock``
    that is a symlink, or not a regular file, is refused (``ValueError`` naming it), so that a
    planted link cannot make the lock's PID overwrite the file it points to."""
    try:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0), 0o644)
    except OSError:
        if lock.is_symlink():
            raise ValueError(f"{lock}: is a symbolic link (to {os.readlink(lock)!r}), not a lock file; remove it "
                             "(a run directory's .lock is a plain file this code makes)") from None
        raise
    import stat

    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise ValueError(f"{lock}: is not a regular file; remove it (a run directory's .lock is a plain file this "
                         "code makes)")
    return fd


def acquire_lock(path: str | Path) -> bool:
    """Take the exclusive lock of run directory ``path`` (made if missing) for this process:
    ``fcntl.flock`` on ``path/.lock``, which then holds this process's PID. Re-entrant within a
    process (True only when newly taken). Raises :class:`RunDirLocked`, naming the holder's PID,
    when a live process holds it. The kernel drops the lock of a process that dies, however it
    dies, so a dead process's ``.lock`` is simply taken over. The lock is held until
    :func:`release_lock`, the end of the enclosing :func:`locked` block, or the process's exit."""
    d = Path(path).resolve()
    if d in _held:
        if _same_file(d / LOCK_FILE, _held[d]):
            return False
        os.close(_held.pop(d))  # the directory was removed (or moved) under this process: lock the new one
    if fcntl is None:
        return False
    d.mkdir(parents=True, exist_ok=True)
    lock = d / LOCK_FILE
    while True:
        fd = _open_lock(lock)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            who = _holder(lock, fd)
            os.close(fd)
            raise RunDirLocked(f"{d}: another process is writing this run directory ({who}; it holds {lock}). "
                               "Wait for it to end or stop it, or use another --out: two writers would "
                               "interleave their logs and checkpoints") from None
        except OSError as e:  # a filesystem without flock (some network mounts): go on unlocked
            os.close(fd)
            warnings.warn(f"{lock}: cannot lock ({e.strerror}); two writers of {d} would not be detected",
                          stacklevel=2)
            return False
        if _same_file(lock, fd):  # the file we locked must still be the one at the path (its last holder removes it)
            break
        os.close(fd)
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
    _held[d] = fd
    if _scopes:
        _scopes[-1].append(d)
    return True


def release_lock(path: str | Path) -> None:
    """Give up this process's lock of run directory ``path`` (and remove its ``.lock``); no-op if not held."""
    d = Path(path).resolve()
    fd = _held.pop(d, None)
    if fd is None:
        return
    with contextlib.suppress(FileNotFoundError):
        os.unlink(d / LOCK_FILE)  # while still locked: a waiter that opened it sees the inode change
    os.close(fd)


def clear_dead_lock(path: str | Path) -> None:
    """Remove the ``.lock`` of run directory ``path`` that a dead process left (its lock died with
    it, the file stays): take the lock and give it back. A lock still held is left alone, and so
    is one this process holds."""
    if not (Path(path) / LOCK_FILE).is_file():
        return
    with contextlib.suppress(RunDirLocked):
        if acquire_lock(path):
            release_lock(path)


@contextlib.contextmanager
def locked(*paths: str | Path):
    """Hold the locks of the run directories ``paths`` (:func:`acquire_lock`) for the block, and
    also every lock a :meth:`RunDir.init` takes within it; all are released when the block ends.
    (Outside such a block, the lock :meth:`RunDir.init` takes lasts until the process exits.)"""
    scope: list[Path] = []
    _scopes.append(scope)
    try:
        for p in paths:
            acquire_lock(p)
        yield
    finally:
        _scopes.remove(scope)
        for d in reversed(scope):
            release_lock(d)


def check_run_dir(path: str | Path, marker: str = "config.json", what: str = "--out") -> Path:
    """Refuse (``ValueError``) a directory that exists, holds files and is not a run directory (it
    has no ``marker``): writing a run into it would mix the run with unrelated files. A new or
    empty directory, or a run directory to resume, passes."""
    p = Path(path)
    if p.is_dir() and not (p / marker).exists():
        other = sorted(x.name for x in p.iterdir() if x.name != LOCK_FILE)
        if other:
            shown = ", ".join(other[:4]) + (", ..." if len(other) > 4 else "")
            raise ValueError(f"{what} {str(path)!r}: holds other files ({shown}) and is not a run directory (no "
                             f"{marker}); name a new or empty directory, or a run directory to resume")
    return p


def append_no_follow(path: Path, text: str) -> None:
    """Append ``text`` to ``path`` (made if missing), refusing (``ValueError``) a ``path`` that is a
    symlink or not a regular file: a planted link must not make a run append to the file it names."""
    try:
        fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0)
                     | getattr(os, "O_NONBLOCK", 0), 0o644)
    except OSError:
        if Path(path).is_symlink():
            raise ValueError(f"{path}: is a symbolic link, not a log this code wrote; remove it") from None
        raise
    import stat

    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise ValueError(f"{path}: is not a regular file, not a log this code wrote; remove it")
        data = text.encode()
        try:
            while data:
                data = data[os.write(fd, data):]
        except OSError as e:  # a full disk: name the log
            raise OSError(e.errno, e.strerror or str(e), str(path)) from None
    finally:
        os.close(fd)


# --------------------------------------------------------------------------- run directory


class RunDir:
    """A run's directory (module docstring: its layout). One process at a time writes it:
    :meth:`init` takes the directory's lock (:func:`acquire_lock`)."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.checkpoints = self.path / "checkpoints"

    def read_config(self) -> dict:
        """``config.json``'s body ({} when there is none; a clear error when it is not JSON)."""
        cfile = self.path / "config.json"
        if not cfile.exists():
            return {}
        try:
            body = json.loads(cfile.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as e:
            raise ValueError(f"{cfile}: not valid JSON ({e}); it is not a run directory this code can resume. "
                             "Use a new --out, or move this directory away to start again") from None
        if not isinstance(body, dict):
            raise ValueError(f"{cfile}: a JSON {type(body).__name__}, not a run's settings (an object); it is not a "
                             "run directory this code can resume. Use a new --out, or move this directory away")
        return body

    def check(self, stage: str, config, extra: dict | None = None) -> dict:
        """Raise ``ValueError`` where :meth:`init` would refuse (another ``stage`` config, another
        value of a key of ``extra``, or other code); write nothing. Returns ``config.json``'s body.
        A command that runs several stages checks them all before its first :meth:`init`, so that
        a refused resume changes nothing."""
        from ultra_lite.provenance import code_fingerprint

        cfile = self.path / "config.json"
        cfg = asdict(config) if is_dataclass(config) else dict(config)
        body = self.read_config()
        fingerprint = code_fingerprint()
        if body and body.get("fingerprint") != fingerprint:
            raise ValueError(f"{cfile}: the run directory was made by other code or data (fingerprint "
                             f"{body.get('fingerprint')!r}, now {fingerprint!r}); resuming it would mix the two. "
                             "Use a new --out, or move this directory away to start again")
        old = body.get(stage)
        if old is not None and old != cfg:
            diff = sorted(k for k in set(old) | set(cfg) if old.get(k) != cfg.get(k))
            raise ValueError(f"{cfile}: the run directory holds another {stage} config (differs in {diff}); "
                             "use a new --out, or the same settings to resume")
        clash = sorted(k for k, v in (extra or {}).items() if k in body and body[k] != v)
        if clash:
            raise ValueError(f"{cfile}: the run directory was made with other settings ("
                             + ", ".join(f"{k} {body[k]!r}, now {extra[k]!r}" for k in clash)
                             + "); use a new --out, or the same settings to resume")
        return body

    def init(self, stage: str, config, extra: dict | None = None) -> None:
        """Take the directory's lock, create it, record ``config`` under ``config.json[stage]``
        (``extra`` at the top level, e.g. profile and seed) and refresh provenance. A stage that is
        already recorded must have the same config (that is what lets it be resumed); otherwise
        this is an error. So is a directory made by other code or data (its recorded
        ``fingerprint``, see :func:`~ultra_lite.provenance.code_fingerprint`, differs): resuming it
        would mix two versions. Nothing is written unless :meth:`check` passes."""
        from ultra_lite.provenance import code_fingerprint

        acquire_lock(self.path)
        body = self.check(stage, config, extra)
        body["fingerprint"] = code_fingerprint()
        body.update(extra or {})
        body[stage] = asdict(config) if is_dataclass(config) else dict(config)
        atomic_write_json(self.path / "config.json", body)
        self.checkpoints.mkdir(exist_ok=True)
        self.remove_tmp()
        atomic_write_json(self.path / "provenance.json", provenance())

    def remove_tmp(self) -> list[Path]:
        """Remove the temporary files (``.NAME.*.tmp``) that a writer killed between writing and
        renaming left in the directory and its checkpoints (:meth:`init` calls it with the lock
        held: no other writer can be mid-write). Returns what was removed."""
        removed = []
        for d in (self.path, self.checkpoints):
            for p in sorted(d.glob(".*.tmp")) if d.is_dir() else ():
                if p.is_file() or p.is_symlink():
                    p.unlink(missing_ok=True)
                    removed.append(p)
        return removed

    def log_path(self, stream: str) -> Path:
        return self.path / f"{stream}.jsonl"

    def log(self, stream: str, record: dict) -> None:
        """Append ``record`` to ``stream.jsonl``: the one way the kit logs a run's records."""
        append_no_follow(self.log_path(stream), json.dumps(record) + "\n")

    def logger(self, stream: str):
        """``log(record)`` appending to ``stream.jsonl`` (:meth:`log`), what a pre-training
        function is handed (``experiments.registry.Pretraining``)."""
        return functools.partial(self.log, stream)

    def read_log(self, stream: str) -> list[dict]:
        """The records of ``stream.jsonl`` (:func:`ultra_lite.records.read_jsonl`: a torn last line,
        the process killed while appending it, is dropped and its work redone on resume; a bad
        line before the last is corruption, an error naming the file and the line)."""
        from ultra_lite.records import read_jsonl

        return read_jsonl(self.log_path(stream))

    def truncate_log(self, stream: str, keep: int) -> None:
        """Keep the first ``keep`` records (after a resume: drop what the lost work had logged,
        and a torn last line)."""
        recs = self.read_log(stream)[:keep]
        from ultra_lite.provenance import atomic_write_text

        atomic_write_text(self.log_path(stream), "".join(json.dumps(r) + "\n" for r in recs))

    def checkpoint(self, name: str) -> Path:
        return self.checkpoints / f"{name}.pt"

    def latest(self, prefix: str) -> Path | None:
        """The highest-numbered ``prefix_NNNNNN.pt`` with its sidecar, or None."""
        found = sorted(self.checkpoints.glob(f"{prefix}_[0-9]*.pt")) if self.checkpoints.exists() else []
        found = [p for p in found if p.with_suffix(".json").exists()]
        return found[-1] if found else None


# --------------------------------------------------------------------------- checkpoints


def perception_record(perception: str) -> dict:
    """What a checkpoint's sidecar records of its networks' input: ``{"perception",
    "encoder_fingerprint"}``, the fingerprint of the frozen encoder whose features they read
    (``$ULTRA_LITE_ENCODER`` or the committed ``data/perception/encoder.pt``), None for pixels.
    :func:`load_checkpoint` refuses a checkpoint whose record differs from the run's."""
    from ultra_lite.perception.modes import check_perception

    if check_perception(perception) == "pixels":
        return {"perception": "pixels", "encoder_fingerprint": None}
    from ultra_lite.perception.features import resolve_encoder

    return {"perception": "features", "encoder_fingerprint": resolve_encoder().fingerprint}


def _check_perception(path: Path, meta: dict, expect: dict) -> None:
    if "perception" in expect and meta.get("perception") != expect["perception"]:
        raise CheckpointError(
            f"{path}: its networks were trained with perception={meta.get('perception')!r}, this run uses "
            f"perception={expect['perception']!r} (frozen features and a conv encoder on pixels are different "
            "networks); use a run directory made with the same perception, or a new --out")
    if "encoder_fingerprint" in expect and meta.get("encoder_fingerprint") != expect["encoder_fingerprint"]:
        raise CheckpointError(
            f"{path}: its networks read the features of another frozen encoder (fingerprint "
            f"{meta.get('encoder_fingerprint')!r}, the encoder now is {expect['encoder_fingerprint']!r}: "
            "data/perception/encoder.pt or $ULTRA_LITE_ENCODER changed since); they cannot read these features. "
            "Restore that encoder, or start again in a new --out")


def save_checkpoint(path: str | Path, state: dict, meta: dict) -> Path:
    """Write ``state`` (tensors, state dicts, numbers, strings) to ``path`` (.pt) and ``meta`` plus
    the file's sha256 to the JSON sidecar; both atomically, the sidecar last."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    torch.save(state, buf)
    data = buf.getvalue()
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except OSError as e:  # a full disk: remove the partial file and name the checkpoint
        Path(tmp).unlink(missing_ok=True)
        raise OSError(e.errno, e.strerror or str(e), str(path)) from None
    sidecar = {"schema": CHECKPOINT_SCHEMA, "file": path.name, "sha256": hashlib.sha256(data).hexdigest(),
               "keys": sorted(state), **meta}
    atomic_write_json(path.with_suffix(".json"), sidecar)
    prune_checkpoints(path)
    return path


KEEP_CHECKPOINTS = 3
"""Numbered checkpoints (``PREFIX_NNNNNN.pt``) of one prefix kept in a directory: the newest few
(a resume needs the last; one before it survives a save cut short). Named ones (``transfer_best``,
``pretrain_final``: the selected and final states) are never pruned."""

_NUMBERED = re.compile(r"^(?P<prefix>.+)_(?P<n>[0-9]{6,})$")


def prune_checkpoints(path: Path, keep: int = KEEP_CHECKPOINTS) -> list[Path]:
    """After saving the numbered checkpoint ``path``, remove the older ones of its prefix beyond
    the newest ``keep`` (sidecar first, so a half-removed one is never taken for a checkpoint).
    Returns the removed ``.pt`` paths."""
    import glob

    m = _NUMBERED.match(path.stem)
    if m is None:
        return []
    prefix = m.group("prefix")
    found = sorted(p for p in path.parent.glob(f"{glob.escape(prefix)}_[0-9]*.pt")
                   if (q := _NUMBERED.match(p.stem)) and q.group("prefix") == prefix)
    removed = found[:-keep] if keep > 0 else found
    for old in removed:
        old.with_suffix(".json").unlink(missing_ok=True)
        old.unlink(missing_ok=True)
    return removed


def load_checkpoint(path: str | Path, expect: dict | None = None) -> tuple[dict, dict]:
    """Load a checkpoint written by :func:`save_checkpoint` -> ``(state, meta)``.

    Raises :class:`CheckpointError` when the file or its sidecar is missing, the bytes do not
    match the sidecar's sha256 (corrupt or truncated), torch cannot read it, or a key of
    ``expect`` (e.g. ``{"kind": "meta_train", "config_hash": ...}``) differs from the sidecar."""
    path = Path(path)
    side = path.with_suffix(".json")
    if not path.is_file():
        raise CheckpointError(f"{path}: no such checkpoint")
    if not side.is_file():
        raise CheckpointError(f"{path}: its sidecar {side.name} is missing (an incomplete save?)")
    try:
        meta = json.loads(side.read_text())
    except json.JSONDecodeError as e:
        raise CheckpointError(f"{side}: not valid JSON ({e})") from None
    except UnicodeDecodeError:
        raise CheckpointError(f"{side}: not valid JSON (not UTF-8 text)") from None
    if not isinstance(meta, dict):
        raise CheckpointError(f"{side}: a sidecar is a JSON object, this one is {type(meta).__name__} "
                              "(a hand-edited or foreign file?)")
    if meta.get("schema") != CHECKPOINT_SCHEMA:
        raise CheckpointError(f"{side}: schema {meta.get('schema')!r}, expected {CHECKPOINT_SCHEMA!r}")
    data = path.read_bytes()
    if hashlib.sha256(data).hexdigest() != meta.get("sha256"):
        raise CheckpointError(f"{path}: contents do not match the sha256 in {side.name} (corrupt or truncated)")
    _check_perception(path, meta, expect or {})
    for k, v in (expect or {}).items():
        if meta.get(k) != v:
            raise CheckpointError(f"{path}: {k} is {meta.get(k)!r}, expected {v!r} (a checkpoint of another run?)")
    try:
        state = torch.load(io.BytesIO(data), weights_only=True)
    except Exception as e:  # noqa: BLE001 - any unpickling failure means an unreadable file
        raise CheckpointError(f"{path}: torch could not read it ({type(e).__name__}: {e})") from None
    return state, meta


def load_state(module: torch.nn.Module, state: dict, what: str, path) -> None:
    """``module.load_state_dict(state)`` with a :class:`CheckpointError` naming the mismatch."""
    try:
        module.load_state_dict(state)
    except RuntimeError as e:
        first = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise CheckpointError(f"{path}: {what} does not fit this model ({first}; "
                              "was it saved with other settings, e.g. K or the image size?)") from None
