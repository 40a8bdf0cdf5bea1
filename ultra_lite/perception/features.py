"""The per-pose feature cache: a scene's frozen features for every reachable lattice pose.

SAVN precomputes its frozen ResNet-18 features for every pose of AI2-THOR's offline grid; the kit
does the same with its own frozen encoder (docs/design.md, "The raster camera and perception").
On a scene's first use, all its poses (pose-graph order, :func:`ultra_lite.world.graph.pose_graph`)
are rendered and encoded in one batch, chunk by chunk; the result is kept in the process and on
disk, so an env step becomes a table look-up.

Where: ``$ULTRA_LITE_CACHE`` if set, else ``$XDG_CACHE_HOME/ultra_lite``, else
``~/.cache/ultra_lite``; files ``features/<scene id>-<key[:16]>.ulf``. One process fills a
scene at a time (:func:`fill_lock`): the others wait for its file rather than compute it again.

Key: the SHA-256 of the scene's content (its JSON), the poses, the encoder's fingerprint (the
SHA-256 of its weights file), the image size and field of view, and the source of the camera and
encoder code (an edit to the renderer makes every cached feature stale). The full key is stored
*inside* the file and checked on every read: a file made by another encoder, image size, scene or
renderer is recomputed, never reused, and so is a truncated or corrupt one (size and CRC-32 are
checked). Writes are atomic (a temp file in the same directory, then ``os.replace``); writing a
scene's file removes that scene's older files, so the cache holds one version per scene.

File layout (little-endian): ``MAGIC`` (8 bytes), the header's length (8 bytes), the JSON header
(``key``, ``scene``, ``shape``, ``dtype``, ``crc32``, ...), zero padding to a multiple of 64, then
the ``(P, D)`` array. Features are stored as float16 (half the size; the relative rounding error
is below 1e-3), clipped to :data:`FEATURE_MAX`, float16's largest value; in memory they are held
as float32 (a batch's gather is then one ``np.take``), 1 KB a pose.

Encoder: ``$ULTRA_LITE_ENCODER`` if set (a path to an encoder file), else the committed
``data/perception/encoder.pt`` (:func:`ultra_lite.perception.encoder.load_encoder`).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import tempfile
import threading
import time
import zlib
from collections import deque
from collections.abc import Callable
from pathlib import Path

import numpy as np

try:
    import fcntl  # POSIX only: elsewhere no cache lock is taken (fill_lock)
except ImportError:  # pragma: no cover - Windows
    fcntl = None

from ..world.lattice import FOV_DEG
from . import encoder as _encoder_module
from .encoder import FrozenEncoder, load_encoder

__all__ = [
    "OBSERVATION_MODES",
    "FEATURE_MAX",
    "CACHE_ENV",
    "ENCODER_ENV",
    "THREADS_ENV",
    "feature_threads",
    "check_observation",
    "cache_dir",
    "default_encoder",
    "resolve_encoder",
    "feature_key",
    "cache_path",
    "scene_features",
    "clear_memory_cache",
]

OBSERVATION_MODES = ("features", "rgb", "both")
"""What the envs observe: the frozen features (default), the RGB images, or both."""
CACHE_ENV = "ULTRA_LITE_CACHE"
ENCODER_ENV = "ULTRA_LITE_ENCODER"
THREADS_ENV = "ULTRA_LITE_FEATURE_THREADS"
FORMAT = "ultra_lite.features/1"
MAGIC = b"ULFEAT1\n"
CHUNK = 1024
"""Poses rendered and encoded together (bounds the transient image memory at 64x64 to 12 MB)."""

FEATURE_MAX = float(np.finfo(np.float16).max)
"""Largest feature value served (65504, float16's largest; the encoder's features are ReLU >= 0)."""

_MEMORY: dict[str, np.ndarray] = {}
_CODE_HASH: str | None = None


def check_observation(mode) -> str:
    """``mode`` if it is one of :data:`OBSERVATION_MODES`, else a ValueError naming it."""
    if not isinstance(mode, str) or mode not in OBSERVATION_MODES:
        raise ValueError(f"observation={mode!r}: expected one of {', '.join(map(repr, OBSERVATION_MODES))}")
    return mode


def cache_dir() -> Path:
    """The user cache directory of the kit (see the module docstring)."""
    env = os.environ.get(CACHE_ENV, "").strip()
    if env:
        return Path(env).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME", "").strip()
    base = Path(xdg).expanduser() if xdg else Path.home() / ".cache"
    return base / "ultra_lite"


def default_encoder() -> FrozenEncoder:
    """The encoder at ``$ULTRA_LITE_ENCODER``, else the committed one (loaded once per process)."""
    env = os.environ.get(ENCODER_ENV, "").strip()
    return load_encoder(Path(env).expanduser() if env else None)


def resolve_encoder(encoder=None) -> FrozenEncoder:
    """A :class:`FrozenEncoder` from ``None`` (the default), a path, or an encoder."""
    if encoder is None:
        return default_encoder()
    if isinstance(encoder, FrozenEncoder):
        return encoder
    if isinstance(encoder, (str, os.PathLike)):
        return load_encoder(Path(encoder))
    raise ValueError(f"encoder={encoder!r}: expected None, a path to an encoder file, or a FrozenEncoder")


def _code_hash() -> str:
    """SHA-256 of the camera's and the encoder's source: what turns a pose into a feature."""
    global _CODE_HASH
    if _CODE_HASH is None:
        from ..render import camera as _camera_module

        h = hashlib.sha256()
        for mod in (_camera_module, _encoder_module):
            h.update(Path(mod.__file__).read_bytes())
        _CODE_HASH = h.hexdigest()
    return _CODE_HASH


def feature_key(scene, poses: np.ndarray, encoder: FrozenEncoder, width: int, height: int, fov_deg: float) -> str:
    """The hex key of a scene's features (see the module docstring)."""
    material = {
        "format": FORMAT,
        "scene": hashlib.sha256(scene.to_json().encode()).hexdigest(),
        "poses": hashlib.sha256(np.ascontiguousarray(poses, dtype=np.int64).tobytes()).hexdigest(),
        "encoder": encoder.fingerprint,
        "image_size": [int(height), int(width)],
        "fov_deg": float(fov_deg),
        "code": _code_hash(),
    }
    return hashlib.sha256(json.dumps(material, sort_keys=True).encode()).hexdigest()


def _safe_id(scene_id: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]", "_", scene_id).lstrip(".") or "scene"


def cache_path(scene_id: str, key: str, root: Path | None = None) -> Path:
    return (cache_dir() if root is None else Path(root)) / "features" / f"{_safe_id(scene_id)}-{key[:16]}.ulf"


def _read(path: Path, key: str, shape: tuple[int, int]) -> tuple[np.ndarray | None, str]:
    """The array stored at ``path`` if it is intact and made under ``key``; else ``(None, why)``."""
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        return None, "not on disk"
    except OSError as e:
        return None, f"unreadable ({e.strerror})"
    if len(raw) < 16 or raw[:8] != MAGIC:
        return None, "not a feature file"
    n = int.from_bytes(raw[8:16], "little")
    try:
        head = json.loads(raw[16 : 16 + n].decode())
        dtype = np.dtype({"float16": "<f2"}[head["dtype"]])
        stored_key, stored_shape, crc = head["key"], tuple(head["shape"]), int(head["crc32"])
    except (ValueError, KeyError, TypeError, UnicodeDecodeError):
        return None, "corrupt header"
    if stored_key != key:
        return None, "stale (made by another scene, encoder, image size or renderer)"
    if stored_shape != tuple(shape):
        return None, f"stale (shape {stored_shape}, expected {tuple(shape)})"
    start = -(-(16 + n) // 64) * 64
    data = raw[start:]
    if len(data) != shape[0] * shape[1] * dtype.itemsize:
        return None, "truncated"
    if zlib.crc32(data) != crc:
        return None, "corrupt data (CRC mismatch)"
    arr = np.frombuffer(data, dtype=dtype).reshape(shape)
    if not np.isfinite(arr).all():
        return None, "corrupt data (NaN or infinite values)"
    return arr, "disk"


_WARNED: set = set()


def warn_cache_once(where, message: str) -> None:
    """``warnings.warn(message)`` the first time this process meets ``where`` (a damaged cache
    entry, an unwritable cache directory): one warning, not one a scene."""
    import warnings

    if where in _WARNED:
        return
    _WARNED.add(where)
    warnings.warn(message, stacklevel=3)


STALE_TMP_S = 3600.0
"""A ``*.tmp`` file in a shared cache directory older than this (seconds) was left by a killed
writer (a cache file takes well under a second to write) and is removed by the next write."""


def remove_stale_tmp(directory: Path, older_than_s: float = STALE_TMP_S) -> int:
    """Remove the ``*.tmp`` files of ``directory`` last modified over ``older_than_s`` seconds ago
    (what a writer killed between its temporary file and its rename leaves); returns how many."""
    n, now = 0, time.time()
    try:
        entries = list(Path(directory).glob("*.tmp"))
    except OSError:
        return 0
    for p in entries:
        try:
            if p.is_file() and not p.is_symlink() and now - p.stat().st_mtime > older_than_s:
                p.unlink()
                n += 1
        except OSError:
            continue
    return n


def _lock_file(kind: str, scene_id: str) -> Path:
    return cache_dir() / "locks" / f"{kind}-{_safe_id(scene_id)}.lock"


def _open_lock(kind: str, scene_id: str) -> int | None:
    """A descriptor of the scene's lock file, or None where no lock can be taken (no ``fcntl``:
    not POSIX; an unwritable cache directory)."""
    if fcntl is None:
        return None
    try:
        path = _lock_file(kind, scene_id)
        path.parent.mkdir(parents=True, exist_ok=True)
        return os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError:
        return None


@contextlib.contextmanager
def fill_lock(kind: str, scene_id: str):
    """Held while this process fills a scene's cache file (``kind``: ``"features"`` or
    ``"success"``, its table): another process that needs the same scene waits, then reads what
    this one wrote, instead of computing it too. Two sweep workers started together on an empty
    cache (``make reproduce`` on a fresh clone, the test suite's two workers) need the same scenes
    at the same moment. An advisory ``fcntl.flock`` on the empty file
    ``locks/<kind>-<scene id>.lock`` of the cache directory, released by the kernel when its
    holder dies (a killed worker leaves no stale lock); where none can be taken (no ``fcntl``, an
    unwritable directory, a file system without locks) the fill goes on unlocked: a missing lock
    costs time, never correctness."""
    fd = _open_lock(kind, scene_id)
    try:
        if fd is not None:
            with contextlib.suppress(OSError):  # a file system without locks: go on unlocked
                fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        if fd is not None:
            os.close(fd)  # closing the descriptor releases the lock


def being_filled(kind: str, scene_id: str) -> bool:
    """True while another process holds :func:`fill_lock` for this scene (False where no lock
    can be taken). Only an ordering hint: the answer may be stale the moment it is given."""
    fd = _open_lock(kind, scene_id)
    if fd is None:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return False
    except OSError:
        return True
    finally:
        os.close(fd)


def in_fill_order(kind: str, items, scene_id_of=lambda item: item):
    """``items`` (scenes to make ready, in their order), those another process is filling at the
    moment their turn comes moved to the end: two workers that need the same scenes then fill
    different ones side by side, and by the time a worker comes back to a deferred scene it is
    usually on disk. A lazy iterator: each scene is checked just before it is yielded."""
    deferred = []
    for item in items:
        if being_filled(kind, scene_id_of(item)):
            deferred.append(item)
        else:
            yield item
    yield from deferred


def _write(path: Path, key: str, arr: np.ndarray, meta: dict) -> None:
    data = np.ascontiguousarray(arr, dtype=arr.dtype.newbyteorder("<")).tobytes()
    head = {
        "format": FORMAT, "key": key, "shape": list(arr.shape), "crc32": zlib.crc32(data),
        "dtype": "float16", **meta,
    }
    hb = json.dumps(head, sort_keys=True).encode()
    pad = -(16 + len(hb)) % 64
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(MAGIC + len(hb).to_bytes(8, "little") + hb + b"\0" * pad)
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    remove_stale_tmp(path.parent)
    # One version per scene: drop this scene's files made under other keys.
    pattern = re.compile(re.escape(path.name.rsplit("-", 1)[0]) + r"-[0-9a-f]{16}\.ulf")
    for old in path.parent.iterdir():
        if old != path and pattern.fullmatch(old.name):
            old.unlink(missing_ok=True)


def feature_threads() -> int:
    """Threads a scene's first use runs on: ``$ULTRA_LITE_FEATURE_THREADS`` (1 or 2) if set, else 2
    on a machine of two cores or more. A sweep's worker processes set 1 when they have a core
    each (``experiments.runner``): two threads each would only contend."""
    value = os.environ.get(THREADS_ENV)
    if value is None:
        return 2 if (os.cpu_count() or 1) >= 2 else 1
    if value.strip() not in ("1", "2"):
        raise ValueError(f"${THREADS_ENV}={value!r}: expected 1 or 2 (threads for a scene's first use)")
    return int(value)


def _compute(poses: np.ndarray, encoder: FrozenEncoder, renders: list, info: dict) -> np.ndarray:
    """Render and encode ``poses`` chunk by chunk (:data:`CHUNK` poses). ``renders``: one
    ``render(a, b)`` per thread, each used by its thread alone (None: that thread only encodes).
    With two threads, this one renders and the other encodes, and each turns to the other task
    whenever its own has nothing ready: both cores stay busy whichever step is the slower (the
    render for an apartment, the encoder for a room). Two renders at once run slower each (the
    GIL, the shared caches), so the second thread renders only when no chunk waits for it; the
    first encodes when two rendered chunks already wait, so that few are held in memory. numpy
    and torch release the GIL in their kernels."""
    P = len(poses)
    out = np.empty((P, encoder.feature_dim), dtype=np.float32)
    spent = {"render": 0.0, "encode": 0.0}
    chunks = [(s, min(P, s + CHUNK)) for s in range(0, P, CHUNK)]
    if len(renders) == 1 or len(chunks) == 1:
        for s, e in chunks:
            t0 = time.perf_counter()
            rgb = renders[0](s, e)
            t1 = time.perf_counter()
            out[s:e] = encoder.features(rgb)
            spent["render"] += t1 - t0
            spent["encode"] += time.perf_counter() - t1
        info.update(render_s=spent["render"], encode_s=spent["encode"], threads=1)
        return out
    cond = threading.Condition()
    ready: deque = deque()  # (chunk, images) rendered, waiting for the encoder
    todo = {"render": 0, "encoded": 0}
    errors: list = []

    def take(render, renderer: bool):
        with cond:
            while True:
                if errors or todo["encoded"] == len(chunks):
                    return None
                can_render = render is not None and todo["render"] < len(chunks)
                if can_render and ((renderer and len(ready) < 2) or not ready):
                    todo["render"] += 1
                    return "render", todo["render"] - 1
                if ready:
                    return "encode", ready.popleft()
                cond.wait()

    def work(render, renderer: bool) -> None:
        try:
            while (task := take(render, renderer)) is not None:
                kind, item = task
                t0 = time.perf_counter()
                if kind == "render":
                    rgb = render(*chunks[item])
                else:
                    k, rgb = item
                    s, e = chunks[k]
                    out[s:e] = encoder.features(rgb)
                with cond:
                    spent[kind] += time.perf_counter() - t0
                    if kind == "render":
                        ready.append((item, rgb))
                    else:
                        todo["encoded"] += 1
                    cond.notify_all()
        except BaseException as exc:  # noqa: BLE001 - re-raised in the calling thread
            with cond:
                errors.append(exc)
                cond.notify_all()

    second = threading.Thread(target=work, args=(renders[1], False), name="ultra_lite-features", daemon=True)
    second.start()
    work(renders[0], True)
    second.join()
    if errors:
        raise errors[0]
    info.update(render_s=spent["render"], encode_s=spent["encode"], threads=2)
    return out


def _compute_and_store(scene, poses, enc, path, key, info, why, use_disk, render, camera, threads, size):
    """Render and encode ``scene``'s ``poses`` (:func:`_compute`) and write them to ``path``
    (``use_disk``): :func:`scene_features`'s miss, run under the scene's :func:`fill_lock`. Returns
    the float16 array as stored."""
    height, width = size
    if render is not None:
        renders = [render, None][:threads]
    else:
        from ..render.camera import Camera

        if camera is None:
            camera = Camera(scene, width=width, height=height)
        cameras = [camera] + [Camera(scene, width=camera.width, height=camera.height, fov_deg=camera.fov_deg)
                              for _ in range(threads - 1)]  # one camera per thread: render_batch is not reentrant
        renders = [lambda a, b, cam=cam: cam.render_batch(poses[a:b]) for cam in cameras]
    t0 = time.perf_counter()
    feats = _compute(poses, enc, renders, info)
    if not np.isfinite(feats).all():
        raise ValueError(f"{enc.path or 'the encoder (in memory)'}: its features of scene {scene.id} hold NaN or "
                         "infinite values; rebuild or restore the encoder")
    info["compute_s"] = time.perf_counter() - t0
    arr = np.minimum(feats, FEATURE_MAX).astype(np.float16)
    info.update(source="computed", why=why)
    if use_disk:
        try:
            _write(path, key, arr, {"scene": scene.id, "encoder": enc.fingerprint,
                                    "image_size": [height, width]})
        except OSError as e:  # an unwritable cache costs time, never correctness
            info["write_error"] = f"{path}: {e.strerror or e}"
            warn_cache_once(path.parent, f"{path.parent}: the feature cache cannot be written "
                            f"({e.strerror or e}); every process recomputes its scenes' features. "
                            f"Point ${CACHE_ENV} at a writable directory")
    return arr


def scene_features(
    scene,
    poses: np.ndarray | None = None,
    encoder=None,
    camera=None,
    render: Callable[[int, int], np.ndarray] | None = None,
    image_size: tuple[int, int] | None = None,
    info: dict | None = None,
    use_disk: bool = True,
    threads: int | None = None,
) -> np.ndarray:
    """Features of every pose of ``scene``: a read-only ``(P, D)`` float32 array (the values of
    the float16 copy on disk: a fresh computation and a disk read give the same numbers).

    ``poses`` default to the scene's reachable poses in pose-graph order; ``encoder`` is ``None``
    (:func:`default_encoder`), a path or a :class:`FrozenEncoder`. ``camera``: the ``Camera`` to
    render with; without one, a camera of ``image_size`` ``(H, W)`` (default: the encoder's) at
    the lattice's field of view is built only if the features must be computed. ``render(a, b)``
    may supply the images of ``poses[a:b]`` instead (e.g. from an image cache). Looked up in the process,
    then on disk, else computed in one batch and written to disk. ``info`` (a dict) receives
    ``source`` ("memory", "disk" or "computed"), ``key``, ``path``, and for a computation ``why``
    (why the disk copy was not used), ``render_s`` and ``encode_s`` (seconds spent in each;
    on two threads they add up to more than the wall time) and ``threads``. ``threads``: 1, or 2
    (:func:`feature_threads` by default: 2 on a machine of two cores): two threads render and
    encode chunks side by side, each with its own camera; with a ``render`` function, which may
    not be safe to call from two threads, the second thread only encodes. Idle cores: the largest
    apartment (17,040 poses) in about 2 s instead of 3.5 s, a 10k-pose room in 1.0 s instead of
    1.9 s (``docs/tuning.md``, "A scene's first use on two threads").
    """
    enc = resolve_encoder(encoder)
    threads = feature_threads() if threads is None else threads
    if threads not in (1, 2):
        raise ValueError(f"threads={threads!r}: expected 1 or 2")
    if camera is not None:
        height, width, fov = camera.height, camera.width, camera.fov_deg
    else:
        height, width = tuple(image_size) if image_size is not None else tuple(enc.image_size)
        fov = FOV_DEG
    if (height, width) != tuple(enc.image_size):
        raise ValueError(
            f"image size {width}x{height}: the encoder {enc.path or '(in memory)'} was trained on "
            f"{enc.image_size[1]}x{enc.image_size[0]} images; use that size, or observation='rgb'"
        )
    if poses is None:
        from ..world.graph import pose_graph

        poses = pose_graph(scene).poses
    poses = np.asarray(poses)
    info = {} if info is None else info
    key = feature_key(scene, poses, enc, width, height, fov)
    path = cache_path(scene.id, key)
    info.update(key=key, path=str(path))
    hit = _MEMORY.get(key)
    if hit is not None:
        info["source"] = "memory"
        return hit
    shape = (len(poses), enc.feature_dim)
    arr, why = _read(path, key, shape) if use_disk else (None, "disk cache not used")
    if arr is not None:
        info["source"] = "disk"
    else:
        with fill_lock("features", scene.id) if use_disk else contextlib.nullcontext():
            if use_disk:  # another process may have written it while this one waited for the lock
                arr, why = _read(path, key, shape)
            if arr is not None:
                info["source"] = "disk"
            else:
                arr = _compute_and_store(scene, poses, enc, path, key, info, why, use_disk, render, camera,
                                         threads, (height, width))
    arr = arr.astype(np.float32)  # served as float32: numpy's float16 gathers are 7x slower
    arr.setflags(write=False)
    _MEMORY[key] = arr
    return arr


def clear_memory_cache() -> None:
    """Forget the in-process copies (the disk cache stays)."""
    _MEMORY.clear()


def build_caches(scene_ids, encoder=None, progress=None) -> dict:
    """Compute (or check) the cached features of ``scene_ids``; returns per-scene figures and the
    disk cache's total size. ``progress(line)`` is called once a scene."""
    from ..world.graph import pose_graph
    from ..world.scene import load_scene

    enc = resolve_encoder(encoder)
    rows = []
    for sid in scene_ids:
        scene = load_scene(sid)
        poses = pose_graph(scene).poses
        info: dict = {}
        t0, c0 = time.perf_counter(), time.process_time()
        scene_features(scene, poses, enc, info=info)
        row = {"scene": sid, "poses": len(poses), "source": info["source"], "wall_s": time.perf_counter() - t0,
               "cpu_s": time.process_time() - c0, "render_s": info.get("render_s", 0.0),
               "encode_s": info.get("encode_s", 0.0)}
        rows.append(row)
        _MEMORY.pop(info["key"], None)  # one scene at a time: memory stays flat
        if progress is not None:
            progress(f"{sid:18s} {row['poses']:6d} poses  {row['source']:8s} {row['wall_s']:6.2f} s "
                     f"(cpu {row['cpu_s']:.2f} s, render {row['render_s']:.2f} s, encode {row['encode_s']:.2f} s)")
    files = list((cache_dir() / "features").glob("*.ulf"))
    return {"scenes": rows, "cache_dir": str(cache_dir()), "files": len(files),
            "disk_bytes": sum(f.stat().st_size for f in files), "encoder": enc.fingerprint}


def main(argv=None) -> int:
    """``python -m ultra_lite.perception.features [--split NAME ...]``: fill the disk cache."""
    import argparse

    from ..world.scene import scene_ids as all_scene_ids
    from ..world.splits import split_scenes

    p = argparse.ArgumentParser(prog="python -m ultra_lite.perception.features", description=main.__doc__)
    p.add_argument("--split", action="append", default=None, help="only this split's scenes (repeatable)")
    p.add_argument("--json", default=None, help="also write the figures to this JSON file")
    args = p.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    torch.set_flush_denormal(True)
    ids = [s for name in args.split for s in split_scenes(name)] if args.split else all_scene_ids()
    res = build_caches(ids, progress=print)
    worst = max(res["scenes"], key=lambda r: r["wall_s"])
    print(f"{len(ids)} scenes, {sum(r['poses'] for r in res['scenes'])} poses; cache {res['cache_dir']}: "
          f"{res['files']} files, {res['disk_bytes'] / 2**20:.1f} MB; slowest {worst['scene']} {worst['wall_s']:.2f} s")
    if args.json:
        from ..provenance import write_output_json

        write_output_json(args.json, res)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
