"""A projection's run-time form on the reference, and how it delivers a step's presynaptic spikes.

Static ``one_to_one`` projections and explicit ones of density at most :data:`SPARSE_DENSITY` keep CSR rows
(by presynaptic neuron, columns ascending); every other projection keeps its signed (pre, post) weights and
mask. Delivery sums the weight rows of the neurons that spiked, in row order (docs/semantics.md). A plastic
projection's STDP state and update are in plasticity.py.
"""

from __future__ import annotations

import numpy as np

SPARSE_DENSITY = 0.25  # an explicit static projection at or below this density delivers through CSR rows


class Projection:
    """A projection's run-time form: signed weights (or CSR rows), its delivery, and its STDP state."""

    def __init__(self, p, dt: float):
        self.spec = p
        self.plasticity = p.plasticity
        self.clean = True  # plastic weights are within [w_min, w_max] on the mask and 0 off it
        if self.plasticity is not None:
            self.dx, self.dy = self.plasticity.trace_decay(dt)
        # static one_to_one and sparse explicit: CSR rows from the synapse list, no dense matrix
        self.sparse = self.plasticity is None and (p.connector == "one_to_one" or (
            p.connector == "explicit" and p.n_synapses <= SPARSE_DENSITY * p.shape[0] * p.shape[1]))
        self.diag = p.connector == "one_to_one" and not self.sparse
        if self.sparse:  # CSR by presynaptic neuron, columns ascending within a row
            rows, self.indices, w = p.synapses(signed=True)
            self.data = np.ascontiguousarray(w, dtype=float)
            self.indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=p.shape[0]))])
            self.w = self.mask = self.mask_u8 = None
            self.full = False
            return
        self.mask = p.mask
        self.full = bool(p.mask.all())  # every synapse exists: the mask cannot change a weight
        self.w = np.array(p.signed_weights, dtype=float)  # (pre, post); current weights
        self.mask_u8 = np.ascontiguousarray(p.mask, dtype=np.uint8)

    def deliver(self, s_pre: np.ndarray) -> np.ndarray:
        """(trials, pre) spikes -> (trials, post) input: the sum over spiking rows, in row order."""
        trials = s_pre.shape[0]
        n_post = self.spec.shape[1]
        if self.diag:
            return s_pre * np.diagonal(self.w)
        if self.sparse:
            b, i = np.nonzero(s_pre)
            lengths = self.indptr[i + 1] - self.indptr[i]
            total = int(lengths.sum())
            if total == 0:
                return np.zeros((trials, n_post))
            ends = np.cumsum(lengths)
            pos = np.arange(total) + np.repeat(self.indptr[i] - (ends - lengths), lengths)
            target = np.repeat(b * n_post, lengths) + self.indices[pos]
            return np.bincount(target, self.data[pos], minlength=trials * n_post).reshape(trials, n_post)
        if trials == 1:
            rows = s_pre[0].nonzero()[0]
            if rows.size == 1:
                return self.w[rows[0]]
            return self.w[rows].sum(axis=0)
        rows = np.flatnonzero(s_pre.any(axis=0))
        return s_pre[:, rows].astype(float) @ self.w[rows]
