"""Component 3 (paper Section 5.4): pair-based STDP between consecutive packets.

The window's parameters are the network's plasticity rule, :class:`rankorder.plasticity.STDP`
(``A_plus``, ``A_minus``, ``tau_plus``, ``tau_minus``). The paper's rule has no weight
bound, so the algorithm ignores the rule's ``w_min``/``w_max``: they bound a network's synapses.
"""

from __future__ import annotations

import numpy as np

from rankorder import validation as check
from rankorder.plasticity import STDP

TIMINGS = ("absolute", "relative")


def stdp_window(dt: object, params: STDP = STDP()) -> np.ndarray:
    """Weight change for ``dt = t_post - t_pre`` (seconds); ``NaN`` (a silent neuron) gives 0."""
    dt = np.asarray(dt, dtype=float)
    with np.errstate(invalid="ignore", over="ignore"):
        pot = params.A_plus * np.exp(-dt / params.tau_plus)
        dep = -params.A_minus * np.exp(dt / params.tau_minus)
        out = np.where(dt > 0, pot, np.where(dt < 0, dep, 0.0))
    return np.where(np.isnan(dt), 0.0, out)


def stdp_update(W: object, pre_time: object, post_time: object, A_plus: float = 0.01, A_minus: float = 0.01,
                tau_plus: float = 0.020, tau_minus: float = 0.020) -> np.ndarray:
    """The paper's function, vectorised: ``W + window(post_time - pre_time)`` (broadcasting)."""
    params = STDP(A_plus, A_minus, tau_plus, tau_minus)
    return np.asarray(W, dtype=float) + stdp_window(np.asarray(post_time, float) - np.asarray(pre_time, float), params)


def packet_times(rank_times: np.ndarray, onsets: np.ndarray, timing: str) -> np.ndarray:
    """Spike times used for pairing: ``absolute`` adds each contact's onset, ``relative`` keeps rank times.

    ``rank_times`` is (..., k, n) and ``onsets`` broadcasts against (..., k).
    """
    if timing not in TIMINGS:
        raise check.RankorderError(f"timing must be one of {TIMINGS}, got {timing!r}")
    if timing == "relative":
        return rank_times
    return rank_times + np.asarray(onsets, dtype=float)[..., None]


def transition_dw(times: np.ndarray, params: STDP = STDP()) -> np.ndarray:
    """Weight change of every synapse (i, j) from packet t-1 (pre) to packet t (post).

    ``times`` is (..., k, n) pairing times; returns (..., k-1, n, n) with
    ``[..., t-1, i, j] = window(times[t, j] - times[t-1, i])``.
    """
    pre = times[..., :-1, :, None]
    post = times[..., 1:, None, :]
    return stdp_window(post - pre, params)


def learn_weights(times: np.ndarray, params: STDP = STDP(), w0: np.ndarray | None = None) -> np.ndarray:
    """Additive STDP over every traversal and transition: (trials, k, n) -> W (n, n).

    The paper's rule has no weight bound, so the sum is order independent and
    equals applying ``stdp_update`` pair by pair.
    """
    times = np.asarray(times, dtype=float)
    n = times.shape[-1]
    dw = transition_dw(times, params).reshape(-1, n, n).sum(axis=0)
    return dw if w0 is None else np.asarray(w0, float) + dw
