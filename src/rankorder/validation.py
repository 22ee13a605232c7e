"""Checks of numeric arguments (feature arrays, ranges, counts), shared by the algorithm, the stimuli and the
experiments.

Each check raises :class:`~rankorder.errors.RankorderError` (a ``ValueError``)
whose message names the argument and the offending value.
"""

from __future__ import annotations

import numpy as np

from rankorder.errors import RankorderError


def _show(value: object) -> str:
    text = np.array2string(np.asarray(value), threshold=8, precision=4) if not np.isscalar(value) else repr(value)
    return text if len(text) < 120 else text[:117] + "..."


def features(x: object, name: str = "feature_vector", *, n: int | None = None, ndim: int | None = 1) -> np.ndarray:
    """A finite, non-negative float array; ``ndim=None`` allows a batch (last axis = neurons)."""
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise RankorderError(f"{name} must be numeric, got {_show(x)}") from None
    if ndim is not None and arr.ndim != ndim:
        raise RankorderError(f"{name} must have {ndim} dimension(s), got shape {arr.shape}")
    if arr.ndim == 0:
        raise RankorderError(f"{name} must be an array, got scalar {_show(x)}")
    if arr.shape[-1] == 0:
        raise RankorderError(f"{name} must not be empty, got shape {arr.shape}")
    if n is not None and arr.shape[-1] != n:
        raise RankorderError(f"{name} must have length {n}, got {arr.shape[-1]}")
    if not np.all(np.isfinite(arr)):
        raise RankorderError(f"{name} must be finite, got {_first(arr, ~np.isfinite(arr))}")
    if np.any(arr < 0):
        raise RankorderError(f"{name} must be non-negative, got {_first(arr, arr < 0)}")
    return arr


def _first(arr: np.ndarray, bad: np.ndarray) -> str:
    """The first offending entry and where it is (never the array: one line, whatever its size)."""
    at = tuple(int(i) for i in np.argwhere(bad)[0])
    return f"{float(arr[at])!r} at index {list(at)} of an array of shape {arr.shape}"


def in_range(value: object, name: str, lo: float, hi: float, *, lo_open: bool = False, hi_open: bool = False) -> float:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise RankorderError(f"{name} must be a number, got {_show(value)}") from None
    ok = np.isfinite(v) and (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    if not ok:
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        raise RankorderError(f"{name} must be in {lb}{lo}, {hi}{rb}, got {v!r}")
    return v


def positive(value: object, name: str) -> float:
    return in_range(value, name, 0.0, np.inf, lo_open=True, hi_open=True)


def count(value: object, name: str, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise RankorderError(f"{name} must be an integer, got {_show(value)}")
    if value < minimum:
        raise RankorderError(f"{name} must be >= {minimum}, got {value}")
    return int(value)
