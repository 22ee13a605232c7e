"""A projection's connectivity in its stored form: one weight per synapse, and for ``explicit`` the synapse lists.

Each reader turns what a user gave (a scalar, a per-neuron or per-synapse
vector, a dense matrix with or without a mask, index lists) into read-only
arrays, checked as strictly as the dense form always was: indices are
integers inside the shape and listed once, weights finite and >= 0.
Nothing here allocates a (pre, post) matrix unless it was given one.
"""

from __future__ import annotations

import numpy as np

from rankorder.errors import RankorderError
from rankorder import _checks as check


def frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def shape_of(value: object, what: str) -> tuple[int, int]:
    if not (isinstance(value, (tuple, list)) and len(value) == 2):
        raise RankorderError(f"{what}: shape must be (pre size, post size), got {value!r}")
    return (check.integer(value[0], f"{what}: shape[0]", 1), check.integer(value[1], f"{what}: shape[1]", 1))


def floats(value: object, field: str) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise RankorderError(f"{field} must be numeric, got {value!r}") from None
    if not np.all(np.isfinite(a)):
        raise RankorderError(f"{field} must be finite")
    return a


def all_to_all(weights: object, shape: tuple[int, int] | None, what: str):
    """-> (shape or None, weights): a scalar, or the (pre, post) matrix flattened row by row."""
    w = floats(weights, f"{what}: weights")
    if w.ndim == 0:
        return shape, frozen(w.copy())
    if w.ndim != 2:
        raise RankorderError(f"{what}: weights must be a scalar or a (pre, post) matrix, got shape {w.shape}")
    if shape is not None and w.shape != shape:
        raise RankorderError(f"{what}: weights must have shape {shape}, got {w.shape}")
    return tuple(int(s) for s in w.shape), frozen(w.reshape(-1).copy())


def one_to_one(weights: object, shape: tuple[int, int] | None, what: str):
    """-> (shape or None, weights): a scalar, or one weight per neuron (given so, or as an (n, n) matrix's
    diagonal; its other entries are not synapses and are ignored, as a mask ignores them)."""
    w = floats(weights, f"{what}: weights")
    if w.ndim > 2:
        raise RankorderError(f"{what}: one_to_one weights must be a scalar, one per neuron, or a (pre, post) "
                             f"matrix, got shape {w.shape}")
    given = None if w.ndim == 0 else (w.shape[0], w.shape[0]) if w.ndim == 1 else tuple(int(s) for s in w.shape)
    shape = shape or given
    if shape is not None and shape[0] != shape[1]:
        raise RankorderError(f"{what}: one_to_one needs equal sizes, got pre {shape[0]} and post {shape[1]}")
    if w.ndim == 0:
        return shape, frozen(w.copy())
    if given != shape:
        raise RankorderError(f"{what}: weights must have shape {shape if w.ndim == 2 else (shape[0],)}, "
                             f"got {w.shape}")
    return shape, frozen((np.diagonal(w) if w.ndim == 2 else w).copy())


def from_mask(weights: object, mask: object, shape: tuple[int, int] | None, what: str):
    """-> (shape, pre, post, weights) of an explicit connector given as a boolean (pre, post) mask."""
    w = floats(weights, f"{what}: weights")
    if shape is None:
        shape = tuple(int(s) for s in (w.shape if w.ndim == 2 else np.shape(mask)))
        if len(shape) != 2:
            raise RankorderError(f"{what}: weights must be a scalar or a (pre, post) matrix, got shape {w.shape}")
    m = check.array(mask, f"{what}: mask", shape, dtype=bool)
    pre, post = np.nonzero(m)  # row-major: sorted by (pre, post)
    if w.ndim == 0:
        values = w.copy()
    elif w.shape == shape:
        values = w[pre, post]
    else:
        raise RankorderError(f"{what}: weights must have shape {shape}, got {w.shape}")
    return shape, frozen(pre.astype(np.int64)), frozen(post.astype(np.int64)), frozen(values)


def from_lists(weights: object, synapses: object, what: str):
    """-> (pre, post, weights) of an explicit connector given as ``(pre indices, post indices)``,
    sorted by (pre, post); per-synapse weights follow their synapse."""
    if not (isinstance(synapses, (tuple, list)) and len(synapses) == 2):
        raise RankorderError(f"{what}: synapses must be (pre indices, post indices), got {type(synapses).__name__}")
    ends = []
    for end, idx in zip(("pre", "post"), synapses):
        a = np.asarray(idx)
        if a.ndim != 1:
            raise RankorderError(f"{what}: synapses' {end} indices must be one list, got shape {a.shape}")
        if a.size and a.dtype.kind not in "iu":
            raise RankorderError(f"{what}: synapses' {end} indices must be integers, got {a.dtype} "
                                 f"(e.g. {a.flat[0]!r})")
        if a.size and a.min() < 0:
            raise RankorderError(f"{what}: synapses' {end} indices must be >= 0, got {int(a.min())}")
        ends.append(a.astype(np.int64, copy=False))
    pre, post = ends
    if pre.size != post.size:
        raise RankorderError(f"{what}: synapses list {pre.size} pre and {post.size} post indices")
    w = floats(weights, f"{what}: weights")
    if w.ndim not in (0, 1) or (w.ndim == 1 and w.size != pre.size):
        raise RankorderError(f"{what}: weights of listed synapses must be a scalar or one per synapse "
                             f"({pre.size}), got shape {w.shape}")
    step = np.diff(pre)
    if np.all((step > 0) | ((step == 0) & (np.diff(post) > 0))):  # already sorted, each listed once
        return frozen(pre.copy()), frozen(post.copy()), frozen(w.copy())
    order = np.lexsort((post, pre))
    pre, post = pre[order], post[order]
    same = (pre[1:] == pre[:-1]) & (post[1:] == post[:-1])
    if np.any(same):
        k = int(np.argmax(same))
        raise RankorderError(f"{what}: synapse (pre {pre[k]}, post {post[k]}) is listed twice")
    return frozen(pre), frozen(post), frozen(w[order] if w.ndim else w.copy())


def kept_synapses(weights: object, connector: str, shape: tuple[int, int] | None, listed, what: str):
    """Weights for synapses a projection keeps (a copy): a dense (pre, post) matrix is read at the ``listed``
    synapses, and an all_to_all's one weight per synapse (row by row) is its matrix."""
    w = floats(weights, f"{what}: weights")
    if shape is None or w.ndim == 0:
        return w
    if connector == "explicit" and listed is not None and w.ndim == 2:
        if w.shape != shape:
            raise RankorderError(f"{what}: weights must have shape {shape}, got {w.shape}")
        in_range(listed[0], listed[1], shape, what)
        return w[listed[0], listed[1]]
    if connector == "all_to_all" and w.ndim == 1 and w.size == shape[0] * shape[1]:
        return w.reshape(shape)
    return w


def in_range(pre: np.ndarray, post: np.ndarray, shape: tuple[int, int], what: str) -> None:
    for end, idx, n in (("pre", pre, shape[0]), ("post", post, shape[1])):
        if idx.size and idx.max() >= n:
            k = int(np.argmax(idx >= n))
            raise RankorderError(f"{what}: synapse (pre {pre[k]}, post {post[k]}) lies outside the shape "
                                 f"{shape} ({end} size {n})")


def values(w: np.ndarray, what: str, plasticity) -> None:
    """Weights are magnitudes; a plastic projection's start inside [w_min, w_max]."""
    if w.size and np.min(w) < 0:
        raise RankorderError(f"{what}: weights are magnitudes and must be >= 0 (use sign='inhibitory'), "
                             f"got {np.min(w)!r}")
    if plasticity is not None and w.size:
        bad = (w < plasticity.w_min) | (w > plasticity.w_max)
        if np.any(bad):
            raise RankorderError(f"{what}: initial weights must lie in [w_min, w_max] = [{plasticity.w_min}, "
                                 f"{plasticity.w_max}], got {np.broadcast_to(w, bad.shape)[bad].flat[0]!r}")
