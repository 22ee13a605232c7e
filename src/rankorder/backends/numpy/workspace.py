"""The C loop's memory, kept by a compiled network from run to run: state buffers, spike records, spike arrays.

Memory a process touches for the first time costs a page fault per page,
and on the machines measured here (docs/performance.md) that costs more
than the loop's own work on it, and does not divide between threads. So a
run takes its buffers from here and gives them back when done: the blocks
of a batch (parallel_trials.py) reuse each other's state buffers, and the next run
reuses this one's records. The spike arrays a run returns are slices of
one lent array (``lend``): its memory comes back here when the caller has
dropped every one of them and every view of them, for a later run to
reuse; an array the caller keeps is never touched again.

Kept between runs: at most the bytes the last run took, its most recently
returned buffers first (``end_run``); the rest is freed. Spike arrays
dropped after a run come back and are kept until the next run's end.
Deleting the compiled network and its results frees it all. Every array is
filled before it is read (state) or only read where the kernel wrote it
(records, spikes), so reuse changes no result.
"""

from __future__ import annotations

import bisect
import itertools
import math
import threading

import numpy as np


def _new(nbytes: int) -> np.ndarray:
    return np.empty(max(nbytes, 1), dtype=np.uint8)


def _root(a: np.ndarray) -> np.ndarray:
    while a.base is not None:
        a = a.base
    return a


class _Lent:
    """The owner of a lent array's memory (its ``base``): gives the buffer back when the last view is freed."""

    def __init__(self, work: "Workspace", buf: np.ndarray, a: np.ndarray):
        self._work, self._buf = work, buf
        self.__array_interface__ = {"data": (a.__array_interface__["data"][0], False), "shape": a.shape,
                                    "typestr": a.dtype.str, "version": 3}

    def __del__(self):
        try:
            self._work.give(self._buf)
        except Exception:  # noqa: BLE001 - at interpreter exit the workspace may already be gone
            pass


class Workspace:
    """Flat byte buffers of any size: ``take`` one at least as large as asked, ``give`` it back."""

    def __init__(self):
        self._lock = threading.RLock()  # a lent array may be freed, and come back, while the lock is held
        self._free: list[tuple[int, int, np.ndarray]] = []  # (bytes, when given back, buffer), sorted
        self._given = itertools.count()
        self._taken = 0  # bytes taken since the last end_run

    def take(self, shape, dtype) -> np.ndarray:
        """An array of ``shape`` and ``dtype`` (contents undefined) on a kept buffer, the smallest that fits, or
        on a new one."""
        dtype = np.dtype(dtype)
        n = math.prod(shape if isinstance(shape, tuple) else (shape,)) * dtype.itemsize
        with self._lock:
            i = bisect.bisect_left(self._free, (n, -1))
            buf = self._free.pop(i)[2] if i < len(self._free) else None
            self._taken += n if buf is None else buf.nbytes
        if buf is None:
            buf = _new(n)
        return buf[:n].view(dtype).reshape(shape)

    def lend(self, shape, dtype) -> np.ndarray:
        """An array for the caller to keep, on a buffer that comes back here when it is freed (its contents
        are undefined)."""
        a = self.take(shape, dtype)
        return np.asarray(_Lent(self, _root(a), a))

    def give(self, *arrays: np.ndarray) -> None:
        """Give back arrays from ``take`` (each as the whole buffer it was made on)."""
        with self._lock:
            for a in arrays:
                buf = _root(a)
                bisect.insort(self._free, (buf.nbytes, next(self._given), buf))

    def end_run(self) -> None:
        """Keep at most the bytes taken since the last call, the most recently given back first."""
        with self._lock:
            kept, total = [], 0
            for e in sorted(self._free, key=lambda e: -e[1]):
                if total + e[0] <= self._taken:
                    kept.append(e)
                    total += e[0]
            self._free = sorted(kept)
            self._taken = 0

    @property
    def kept_bytes(self) -> int:
        return sum(e[0] for e in self._free)
