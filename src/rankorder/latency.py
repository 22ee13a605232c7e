"""The rank-order latency code: each neuron's spike time from its intensity, shared by the network model's latency
inputs (``rankorder.model.stimulus``) and the paper's encoder (``rankorder.algorithm.SpikeEncoder``).

Neuron ``i`` is active when ``x[i] > threshold`` (strict). Active neurons are
ranked by decreasing intensity, ties broken by lower neuron index; the neuron
of rank ``r`` among ``n`` active ones fires ``tau_base * r / n`` seconds after
the packet's onset. An inactive neuron does not fire (``NaN``).
"""

from __future__ import annotations

import numpy as np

from rankorder import validation as check


def rank_order_times(features: object, tau_base: float, threshold: float) -> np.ndarray:
    """Spike time per neuron (seconds after the packet's onset), ``NaN`` for silent neurons.

    ``features`` may carry any leading batch axes; the last axis is neurons.
    ``tau_base`` > 0 and ``threshold`` >= 0 are the caller's to check.
    """
    x = check.features(features, "features", ndim=None)
    n = x.shape[-1]
    active = x > threshold
    key = np.where(active, -x, np.inf)
    order = np.argsort(key, axis=-1, kind="stable")
    ranks = np.empty(order.shape, dtype=float)
    np.put_along_axis(ranks, order, np.broadcast_to(np.arange(n, dtype=float), order.shape), axis=-1)
    n_active = active.sum(axis=-1, keepdims=True)
    return np.where(active, tau_base * ranks / np.maximum(n_active, 1), np.nan)
