"""The C loop's work arrays, kept by a compiled network from run to run (its state buffers and spike records).

Memory a process touches for the first time costs a page fault per page,
and on the machines measured here (docs/performance.md) that costs more
than the loop's own work on it, and does not divide between threads. So a
run takes its buffers from here and gives them back when done: the blocks
of a batch (split.py) reuse each other's state buffers, and the next run
reuses this one's records. Only the spikes returned to the caller are new
memory each run.

Kept between runs: at most the bytes the last run took, its most recently
returned arrays first (``end_run``); the rest is freed. Deleting the
compiled network frees it all. Every array is filled before it is read
(state) or only read where the kernel wrote it (records), so reuse changes
no result.
"""

from __future__ import annotations

import threading

import numpy as np


def _new(nbytes: int) -> np.ndarray:
    return np.empty(max(nbytes, 1), dtype=np.uint8)


class Workspace:
    """Flat byte buffers of any size: ``take`` one at least as large as asked, ``give`` it back."""

    def __init__(self):
        self._lock = threading.Lock()
        self._free: list[np.ndarray] = []  # in the order they were given back
        self._taken = 0  # bytes taken since the last end_run

    def take(self, shape, dtype, fill=None) -> np.ndarray:
        """An array of ``shape`` and ``dtype`` on a kept buffer (the smallest that fits) or a new one;
        ``fill``: its value everywhere (else its contents are undefined)."""
        dtype = np.dtype(dtype)
        n = int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
        with self._lock:
            fits = [i for i, b in enumerate(self._free) if b.nbytes >= n]
            buf = self._free.pop(min(fits, key=lambda i: self._free[i].nbytes)) if fits else None
            self._taken += n if buf is None else buf.nbytes
        if buf is None:
            buf = _new(n)
        a = buf[:n].view(dtype).reshape(shape)
        if fill is not None:
            a.fill(fill)
        return a

    def give(self, *arrays: np.ndarray) -> None:
        """Give back arrays from ``take`` (each as the whole buffer it was made on)."""
        with self._lock:
            for a in arrays:
                buf = a
                while buf.base is not None:
                    buf = buf.base
                self._free.append(buf)

    def end_run(self) -> None:
        """Keep at most the bytes taken since the last call, the most recently given back first."""
        with self._lock:
            kept, total = [], 0
            for b in reversed(self._free):
                if total + b.nbytes <= self._taken:
                    kept.append(b)
                    total += b.nbytes
            self._free = kept[::-1]
            self._taken = 0

    @property
    def kept_bytes(self) -> int:
        return sum(b.nbytes for b in self._free)
