"""The network file's fields: which exist at each level, their types and ranges (docs/reliability.md).

Each reader names the place (``projections[2].weights``) and the value it
refuses. Nothing here allocates more than the file already holds: array
shapes are checked against the sizes they refer to first.
"""

from __future__ import annotations

import difflib
import math
from typing import Any

import numpy as np

from rankorder.errors import RankorderError

#: largest magnitude of a weight, a bias, a threshold or an STDP amplitude (fixed-point targets hold far less)
MAGNITUDE = 1e6
#: longest time constant, contact period or spike time, in seconds
LONGEST = 1e3
#: the step ``dt``, in seconds: 1 microsecond to 100 ms (the semantics use 1 ms and 0.1 ms)
DT_RANGE = (1e-6, 0.1)
#: most neurons in one population or input
MAX_SIZE = 10**8
#: longest delay, refractory period or reset interval, in steps
MAX_STEPS = 10**6

#: fields of each object: level -> (required, optional)
FIELDS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "network": (("format", "schema_version", "populations", "dt"),
                ("name", "metadata", "inputs", "projections", "readout")),
    "population": (("name", "size", "du", "dv", "vth", "bias"), ("refractory", "reset_interval", "reset_offset")),
    "latency input": (("kind", "name", "size", "contact_period", "tau_base", "threshold"), ()),
    "spike input": (("kind", "name", "size"), ("spike_times",)),
    "projection": (("name", "pre", "post", "connector", "shape", "weights"), ("delay", "sign", "synapses",
                                                                            "plasticity")),
    "plasticity": (("rule", "A_plus", "A_minus", "tau_plus", "tau_minus", "w_min", "w_max"), ()),
    "readout": (("population", "lam", "contact_period", "rule", "tie"), ()),
}


def fields(d: Any, level: str, where: str) -> dict:
    """``d`` as an object of ``level``: every required field present, no unknown one (nearest name suggested)."""
    if not isinstance(d, dict):
        raise RankorderError(f"{where} must be an object, got {_kind(d)}")
    required, optional = FIELDS[level]
    known = required + optional
    for key in d:
        if key not in known:
            near = difflib.get_close_matches(str(key), known, n=1, cutoff=0.6)
            hint = f"; did you mean {near[0]!r}?" if near else f"; known: {', '.join(known)}"
            raise RankorderError(f"{where}: unknown field {key!r}{hint}")
    for key in required:
        if key not in d:
            raise RankorderError(f"{where}: missing field {key!r}")
    return d


def _kind(v: Any) -> str:
    names = {dict: "an object", list: "a list", str: "a string", bool: "a boolean", type(None): "null",
             int: "an integer", float: "a number"}
    return names.get(type(v), type(v).__name__)


def _show(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


def _get(d: dict, key: str, where: str, default: Any) -> Any:
    """``d[key]``, else ``default``; a required field (no default) that is absent is named as missing."""
    if key not in d and default is ...:
        raise RankorderError(f"{where}: missing field {key!r}")
    return d.get(key, default)


def text(d: dict, key: str, where: str, default: Any = ...) -> str:
    v = _get(d, key, where, default)
    if not isinstance(v, str):
        raise RankorderError(f"{where}.{key} must be a string, got {_show(v)}")
    return v


def integer(d: dict, key: str, where: str, lo: int, hi: int, default: Any = ...) -> int:
    v = _get(d, key, where, default)
    if isinstance(v, bool) or not isinstance(v, int):
        raise RankorderError(f"{where}.{key} must be an integer, got {_show(v)}")
    if not lo <= v <= hi:
        raise RankorderError(f"{where}.{key} must be in [{lo}, {hi:g}], got {_show(v)}")
    return v


def number(d: dict, key: str, where: str, lo: float, hi: float, *, lo_open: bool = False,
           default: Any = ...) -> float:
    v = _get(d, key, where, default)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise RankorderError(f"{where}.{key} must be a number, got {_show(v)}")
    f = float(v) if abs(v) < 1e300 else math.inf  # an integer too large for a float is out of range
    if not math.isfinite(f) or f < lo or f > hi or (lo_open and f == lo):
        raise RankorderError(f"{where}.{key} must be a finite number in {'(' if lo_open else '['}{lo:g}, {hi:g}], "
                             f"got {_show(v)}")
    return f


def values(v: Any, where: str, shape: tuple[int, ...], lo: float, hi: float) -> np.ndarray:
    """A float array of exactly ``shape`` from nested lists (checked level by level before converting)."""
    def walk(x: Any, depth: int, at: str) -> None:
        if depth == len(shape):
            return
        if not isinstance(x, list) or len(x) != shape[depth]:
            got = f"{len(x)} items" if isinstance(x, list) else _kind(x)
            raise RankorderError(f"{at} must be a list of {shape[depth]} items, got {got}")
        if depth + 1 < len(shape):
            for k, row in enumerate(x):
                walk(row, depth + 1, f"{at}[{k}]")

    walk(v, 0, where)
    try:
        a = np.array(v) if np.prod(shape) else np.zeros(shape)
    except (ValueError, TypeError):  # a list where a number belongs
        raise RankorderError(f"{where} must hold numbers only, not lists, at depth {len(shape)}") from None
    if a.shape != shape or a.dtype.kind not in "iuf" or _has_bool(v):
        bad = next((x for x in np.asarray(a, dtype=object).ravel()
                    if isinstance(x, bool) or not isinstance(x, (int, float))), None)
        raise RankorderError(f"{where} must hold numbers only, got {_show(bad)}" if bad is not None
                             else f"{where} must hold numbers in [{lo:g}, {hi:g}]")
    with np.errstate(over="ignore", invalid="ignore"):
        a = a.astype(float)
    bad = ~np.isfinite(a) | (a < lo) | (a > hi)
    if np.any(bad):
        raise RankorderError(f"{where} must hold finite numbers in [{lo:g}, {hi:g}], got "
                             f"{_show(np.asarray(v, dtype=object)[bad][0] if a.ndim else v)}")
    return a


def _has_bool(v: Any) -> bool:
    return any(_has_bool(x) for x in v) if isinstance(v, list) else isinstance(v, bool)


def scalar_or_values(d: dict, key: str, where: str, shape: tuple[int, ...], lo: float, hi: float):
    """A number (fills ``shape``) or nested lists of exactly ``shape``."""
    v = d[key]
    if isinstance(v, list):
        return values(v, f"{where}.{key}", shape, lo, hi)
    return number(d, key, where, lo, hi)


def index_pairs(v: Any, where: str, shape: tuple[int, int]) -> np.ndarray:
    """``[[pre, post], ...]``: integers within ``shape`` (0.5, "1", NaN and 10^30 refused)."""
    if not isinstance(v, list):
        raise RankorderError(f"{where} must be a list of [pre, post] pairs, got {_kind(v)}")
    for k, pair in enumerate(v):
        if not (isinstance(pair, list) and len(pair) == 2):
            raise RankorderError(f"{where}[{k}] must be a [pre, post] pair, got {_show(pair)}")
        for i, n in zip(pair, shape):
            if isinstance(i, bool) or not isinstance(i, int):
                raise RankorderError(f"{where}[{k}] must hold integer indices, got {_show(pair)}")
            if not 0 <= i < n:
                raise RankorderError(f"{where}[{k}] = {_show(pair)} lies outside the shape {list(shape)}")
    return np.array(v, dtype=np.int64).reshape(-1, 2)
