"""Reading a decision from the accumulator population's spikes (the network's declared rule)."""

from __future__ import annotations

import numpy as np

from rankorder.model.network import Readout


def decide(raster: np.ndarray, readout: Readout) -> np.ndarray:
    """``raster``: the accumulator's spikes (trials, steps, classes). Returns one class per trial, -1 for none."""
    trials, steps, n = raster.shape
    if readout.rule == "most_spikes":
        score = raster.sum(axis=1).astype(float)
        fired = score.max(axis=1) > 0
    else:  # first_spike: earlier is better
        first = np.where(raster.any(axis=1), raster.argmax(axis=1), steps)
        score = -first.astype(float)
        fired = first.min(axis=1) < steps
    best = score.max(axis=1, keepdims=True)
    tied = (score == best).sum(axis=1) > 1
    out = np.argmax(score, axis=1)  # lowest index among the best
    if readout.tie == "none":
        out = np.where(tied, -1, out)
    return np.where(fired, out, -1)
