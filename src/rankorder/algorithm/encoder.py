"""Component 1 (paper Section 5.2): dense feature vector -> rank-order spike packet."""

from __future__ import annotations

import numpy as np

from rankorder import validation as check
from rankorder.latency import rank_order_times


class SpikeEncoder:
    """Rank-order encoder: the strongest neuron fires first (the rule is :mod:`rankorder.latency`'s).

    Neuron ``i`` is active when ``x[i] > sparsity_threshold`` (strict). Active
    neurons are ranked by decreasing activation, ties broken by lower neuron
    index; the neuron of rank ``r`` among ``n`` active ones fires at
    ``tau_base * r / n`` seconds after the packet's onset. No active neuron
    gives the silent packet ``{}``.

    >>> SpikeEncoder().encode([0.2, 0.9, 0.1, 0.7])  # doctest: +ELLIPSIS
    {1: 0.0, 3: 0.00333..., 0: 0.00666...}
    """

    def __init__(self, tau_base: float = 0.010, sparsity_threshold: float = 0.1):
        self.tau_base = check.positive(tau_base, "tau_base")
        self.theta = check.in_range(sparsity_threshold, "sparsity_threshold", 0.0, np.inf, hi_open=True)

    def encode(self, feature_vector: object) -> dict[int, float]:
        """The paper's API: ``{neuron: spike time in seconds}`` in firing order."""
        times = self.encode_times(check.features(feature_vector))
        fired = np.flatnonzero(~np.isnan(times))
        order = fired[np.argsort(times[fired], kind="stable")]
        return {int(i): float(times[i]) for i in order}

    def encode_times(self, features: object) -> np.ndarray:
        """Vectorised form: spike time per neuron, ``NaN`` for silent neurons.

        ``features`` may carry any leading batch axes; the last axis is neurons.
        """
        return rank_order_times(features, self.tau_base, self.theta)


def arrival_time(packet: dict[int, float]) -> float | None:
    """The earliest spike time in the packet, ``None`` for the silent packet."""
    if not packet:
        return None
    return min(packet.values())
