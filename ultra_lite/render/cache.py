"""A lazily filled per-scene cache of the lattice poses' images: an env step becomes a look-up.

``PoseImageCache(camera, poses, max_bytes=256 MiB)`` holds the images of a fixed list of lattice
poses ``(P, 4)`` int ``(i, j, h, v)`` (typically the scene's reachable poses, in the world's pose
index order), addressed by *pose index* ``0..P-1``.

Memory bound (the design choice):

* **Dense** when all ``P`` images fit in ``max_bytes`` (``P * H * W * 3`` bytes; at 64x64 that is
  12 KiB per image, so 21,845 poses in 256 MiB - more than the largest scene's 800 positions x 24
  poses). One preallocated ``(P, H, W, 3)`` uint8 array and a ``filled`` mask; ``np.empty`` only
  commits memory pages as they are written. A look-up is one ``np.take``.
* **Bounded** otherwise (large images, huge scenes): ``capacity = max_bytes // (H * W * 3)``
  slots, least-recently-used eviction per pose (vectorized; a ``get`` is one "use"). A single
  request with more distinct poses than the capacity is rendered directly and not stored.
  :meth:`fill_all` then fills only the first ``capacity`` poses.

``max_bytes`` smaller than one image is a :class:`ValueError`.
"""

from __future__ import annotations

import numpy as np

from .camera import Camera

__all__ = ["PoseImageCache", "DEFAULT_MAX_BYTES"]

DEFAULT_MAX_BYTES = 256 * 2**20


class PoseImageCache:
    """Images of ``poses`` rendered by ``camera`` on demand and kept (see the module docstring)."""

    def __init__(self, camera: Camera, poses, max_bytes: int = DEFAULT_MAX_BYTES):
        self.camera = camera
        self.poses = camera._check_poses(poses).copy()
        self.poses.setflags(write=False)
        P = len(self.poses)
        H, W = camera.height, camera.width
        self.image_bytes = H * W * 3
        if (
            isinstance(max_bytes, bool)
            or not isinstance(max_bytes, (int, np.integer))
            or max_bytes < self.image_bytes
        ):
            raise ValueError(
                f"PoseImageCache: max_bytes={max_bytes!r} must be an integer of at least one image "
                f"({self.image_bytes} bytes at {W}x{H})"
            )
        self.max_bytes = int(max_bytes)
        self.bounded = P * self.image_bytes > self.max_bytes
        self.capacity = min(P, self.max_bytes // self.image_bytes)
        self._store = np.empty((self.capacity, H, W, 3), dtype=np.uint8)
        self.hits = 0
        self.misses = 0
        if self.bounded:
            self._slot = np.full(P, -1, dtype=np.int64)  # pose index -> slot
            self._owner = np.full(self.capacity, -1, dtype=np.int64)  # slot -> pose index
            self._last = np.zeros(self.capacity, dtype=np.int64)
            self._tick = 1
        else:
            self._filled = np.zeros(P, dtype=bool)
        self._keys = None

    # ------------------------------------------------------------------ info
    def __len__(self) -> int:
        return len(self.poses)

    @property
    def nbytes(self) -> int:
        """Bytes of the image store (allocated size: ``capacity * H * W * 3``) and its index arrays."""
        n = self._store.nbytes
        if self.bounded:
            n += self._slot.nbytes + self._owner.nbytes + self._last.nbytes
        else:
            n += self._filled.nbytes
        return int(n)

    @property
    def num_filled(self) -> int:
        return int((self._owner >= 0).sum() if self.bounded else self._filled.sum())

    def stats(self) -> dict:
        return {
            "poses": len(self.poses),
            "capacity": self.capacity,
            "bounded": self.bounded,
            "filled": self.num_filled,
            "hits": self.hits,
            "misses": self.misses,
            "nbytes": self.nbytes,
        }

    def index_of(self, poses) -> np.ndarray:
        """Pose indices of lattice poses ``(N, 4)``; a pose not in the cache's list is a KeyError."""
        q = self.camera._check_poses(poses)
        if self._keys is None:
            k = _encode(self.poses)
            order = np.argsort(k, kind="stable")
            self._keys = (k[order], order)
        keys, order = self._keys
        kq = _encode(q)
        pos = np.clip(np.searchsorted(keys, kq), 0, max(len(keys) - 1, 0))
        found = keys[pos] == kq if len(keys) else np.zeros(len(kq), dtype=bool)
        if not found.all():
            bad = q[~found][0]
            raise KeyError(
                f"PoseImageCache.index_of: pose {tuple(int(c) for c in bad)} is not one of the cache's poses"
            )
        return order[pos]

    # ------------------------------------------------------------------ look-ups
    def _check_indices(self, indices) -> np.ndarray:
        idx = np.asarray(indices)
        if idx.ndim != 1 or (idx.size and not np.issubdtype(idx.dtype, np.integer)):
            raise ValueError(
                f"PoseImageCache.get: indices must be a 1-D integer array, got {idx.dtype} {idx.shape}"
            )
        if idx.size and (idx.min() < 0 or idx.max() >= len(self.poses)):
            bad = idx[(idx < 0) | (idx >= len(self.poses))][0]
            raise IndexError(f"PoseImageCache.get: pose index {int(bad)} is outside 0..{len(self.poses) - 1}")
        return idx

    def get(self, indices, out: np.ndarray | None = None) -> np.ndarray:
        """Images of pose indices ``(N,)`` -> uint8 ``(N, H, W, 3)``; missing ones are rendered in one batch.

        ``out``: optional preallocated uint8 ``(N, H, W, 3)`` array to write into (saves an allocation).
        """
        idx = self._check_indices(indices)
        if self.bounded:
            return self._get_bounded(idx, out)
        filled = self._filled[idx]
        if not filled.all():
            miss = np.unique(idx[~filled])
            a, b = int(miss[0]), int(miss[-1]) + 1
            if b - a == len(miss):  # a contiguous run (fill_all): render straight into the store
                self.camera.render_batch(self.poses[a:b], out=self._store[a:b])
            else:
                self._store[miss] = self.camera.render_batch(self.poses[miss])
            self._filled[miss] = True
            self.misses += len(miss)
            self.hits += int(filled.sum())
        else:
            self.hits += len(idx)
        return np.take(self._store, idx, axis=0, out=out, mode="clip")

    def get_one(self, index: int) -> np.ndarray:
        """One pose's image ``(H, W, 3)`` (a new array): the single-env hot path, without the
        batch checks of :meth:`get` when the image is already cached."""
        i = int(index)
        if not self.bounded and 0 <= i < len(self.poses) and self._filled[i]:
            self.hits += 1
            return self._store[i].copy()
        return self.get([i])[0]

    def _get_bounded(self, idx: np.ndarray, out):
        tick = self._tick
        self._tick += 1
        slots = self._slot[idx]
        missing = slots < 0
        if missing.any():
            miss = np.unique(idx[missing])
            cached = slots[~missing]
            if len(miss) + len(np.unique(cached)) > self.capacity:
                # more distinct poses than the cache holds: render this request directly
                self.misses += len(miss)
                self.hits += int((~missing).sum())
                res = self.camera.render_batch(self.poses[idx])
                if out is not None:
                    out[...] = res
                    return out
                return res
            self._last[cached] = tick  # protect this request's cached slots from eviction
            new = np.flatnonzero(self._owner < 0)[: len(miss)]
            self._last[new] = tick
            need = len(miss) - len(new)
            if need > 0:
                evict = (
                    np.argpartition(self._last, need - 1)[:need] if need < self.capacity else np.arange(need)
                )
                self._slot[self._owner[evict]] = -1
                new = np.concatenate([new, evict])
            self._owner[new] = miss
            self._slot[miss] = new
            self._store[new] = self.camera.render_batch(self.poses[miss])
            self.misses += len(miss)
            self.hits += int((~missing).sum())
            slots = self._slot[idx]
        else:
            self.hits += len(idx)
        self._last[slots] = tick
        return np.take(self._store, slots, axis=0, out=out, mode="clip")

    def fill_all(self, chunk: int = 1024) -> int:
        """Render every pose not yet cached (a bounded cache: the first ``capacity`` poses). Returns
        how many images were rendered."""
        if self.bounded:
            todo = np.flatnonzero(self._slot[: self.capacity] < 0)
        else:
            todo = np.flatnonzero(~self._filled)
        chunk = max(1, min(chunk, self.capacity))
        for s in range(0, len(todo), chunk):
            self.get(todo[s : s + chunk])
        return int(len(todo))


def _encode(p: np.ndarray) -> np.ndarray:
    """Injective int64 key of lattice poses (|i|, |j| < 2**20)."""
    return ((p[:, 0] + 2**20) << 26) | ((p[:, 1] + 2**20) << 5) | (p[:, 2] << 2) | p[:, 3]
