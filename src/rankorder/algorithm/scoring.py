"""Causal-alignment scoring (paper Section 5.6 ``score``) and its log-likelihood."""

from __future__ import annotations

import numpy as np

EPS = 1e-8


def alignment(prev_times: np.ndarray, times: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Sum of ``W_c[i, j]`` over pairs where ``i`` (previous packet) fires before ``j`` (current packet).

    ``prev_times``/``times``: (..., n) pairing times (``NaN`` = silent);
    ``weights``: (C, n, n). Returns (..., C).
    """
    causal = (prev_times[..., :, None] < times[..., None, :]).astype(float)  # NaN compares False
    return np.einsum("...ij,cij->...c", causal, weights)


def normalised_weights(weights: np.ndarray) -> np.ndarray:
    """Each object's weight matrix divided by its Frobenius norm (an all-zero matrix stays zero).

    The paper sums learned ``W_c[i, j]`` without normalisation, so an object
    trained on more or longer sequences scores higher on every packet pair;
    on unit-norm matrices the alignment of a pair is the projection of its
    causal pattern on the object's transition pattern, comparable across
    objects (docs/algorithm.md, "Comparable evidence across objects").
    """
    w = np.asarray(weights, dtype=float)
    norm = np.sqrt((w * w).sum(axis=(-2, -1), keepdims=True))
    return np.divide(w, norm, out=np.zeros_like(w), where=norm > 0)


def log_likelihood(scores: np.ndarray) -> np.ndarray:
    """``log`` of the scores, floored at zero and normalised over classes.

    ``exp(log_lik)`` is a distribution over objects, so the paper's prediction
    error ``1 - exp(log_lik[best])`` lies in [0, 1]. Negative alignment
    (possible when STDP depresses) counts as zero evidence; ``EPS`` keeps
    ``log`` finite (the paper's ``+ 1e-8``).
    """
    s = np.maximum(np.asarray(scores, dtype=float), 0.0) + EPS
    return np.log(s) - np.log(s.sum(axis=-1, keepdims=True))


def score(previous_packet: dict[int, float], packet: dict[int, float], weights: np.ndarray,
          onset_gap: float = 0.0) -> np.ndarray:
    """The paper's ``score`` on dict packets: log-likelihood over object models.

    Each object model is its learned weight matrix ``weights[c]``; what the
    model "predicts at the current location" is the pairing of the previous
    packet with the current one through those weights. ``onset_gap`` is the
    time between the two packets' onsets (0 for the relative-timing reading).
    """
    weights = np.asarray(weights, dtype=float)
    n = weights.shape[-1]
    prev = np.full(n, np.nan)
    cur = np.full(n, np.nan)
    for i, t in previous_packet.items():
        prev[i] = t
    for j, t in packet.items():
        cur[j] = t + onset_gap
    return log_likelihood(alignment(prev, cur, weights))
