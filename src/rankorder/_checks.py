"""Field checks for the model's dataclasses: each error names the object and the field."""

from __future__ import annotations

import math

import numpy as np

from rankorder.errors import RankorderError


def name(value: object, what: str) -> str:
    if not isinstance(value, str) or not value or not value.replace("_", "").replace("-", "").isalnum():
        raise RankorderError(f"{what}.name must be a non-empty identifier (letters, digits, _ or -), got {value!r}")
    return value


def integer(value: object, field: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise RankorderError(f"{field} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def real(value: object, field: str, lo: float = -math.inf, hi: float = math.inf, *, lo_open: bool = False) -> float:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise RankorderError(f"{field} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v > hi or v < lo or (lo_open and v == lo):
        rng = f"{'(' if lo_open else '['}{lo}, {hi}]"
        raise RankorderError(f"{field} must be a finite number in {rng}, got {value!r}")
    return v


def positive(value: object, field: str) -> float:
    return real(value, field, 0.0, lo_open=True)


def decay(value: object, field: str) -> float:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise RankorderError(f"{field} must be a number, got {value!r}") from None
    if not 0.0 <= v <= 1.0:
        raise RankorderError(f"{field} is a decay per step and must be in [0, 1], got {value!r}")
    return v


def array(value: object, field: str, shape: tuple[int, ...], dtype=float) -> np.ndarray:
    """A read-only copy of ``value`` broadcast to ``shape`` (a scalar fills the shape)."""
    try:
        a = np.asarray(value, dtype=dtype)
    except (TypeError, ValueError):
        raise RankorderError(f"{field} must be numeric, got {value!r}") from None
    if a.ndim == 0:
        a = np.full(shape, a, dtype=dtype)
    if a.shape != shape:
        raise RankorderError(f"{field} must have shape {shape}, got {a.shape}")
    if dtype is float and not np.all(np.isfinite(a)):
        raise RankorderError(f"{field} must be finite")
    a = a.copy()
    a.setflags(write=False)
    return a
