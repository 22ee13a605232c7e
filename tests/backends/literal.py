"""The reference loop as first written: docs/semantics.md, one literal NumPy statement per line.

Kept as the oracle of tests/backends/test_numpy_reference.py: the fast reference in
rankorder.backends.numpy must give exactly (bit for bit) what this loop gives.

Every step k, in this order (docs/semantics.md):

1. inputs emit their spikes of step k;
2. every LIF population takes the input that arrives at k, updates u, v,
   spikes and resets (Lava 0.10's floating-point LIF, LIFReset, LIFRefractory);
3. every projection sends step k's presynaptic spikes, weighted by its current
   weights, to arrive at k + delay;
4. every plastic projection with learning on updates its traces and weights
   (Lava's Loihi2FLearningRule, floating point, t_epoch = 1), then clips.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from rankorder.backends.base import Result, learning_switches, run_biases, spikes_from_raster
from rankorder.errors import RankorderError
from rankorder.model import Network, check_stimulus


class _Proj:
    """A projection's run-time form: signed weights, delivery, and STDP state."""

    def __init__(self, p, dt: float):
        self.spec = p
        self.diag = p.connector == "one_to_one"
        self.mask = p.mask
        self.w = np.array(p.signed_weights, dtype=float)  # (pre, post); current weights
        self.plasticity = p.plasticity
        if self.plasticity is not None:
            self.dx, self.dy = self.plasticity.trace_decay(dt)

    def deliver(self, s_pre: np.ndarray) -> np.ndarray:
        """(trials, pre) spikes -> (trials, post) input."""
        if self.diag:
            return s_pre * np.diagonal(self.w)
        return s_pre.astype(float) @ self.w


class CompiledNumpy:
    def __init__(self, network: Network):
        self.network = network
        self._projs = [_Proj(p, network.dt) for p in network.projections]

    @property
    def weights(self) -> dict[str, np.ndarray]:
        return {p.spec.name: p.w.copy() for p in self._projs if p.plasticity is not None}

    def set_weights(self, weights: Mapping[str, np.ndarray]) -> None:
        plastic = {p.spec.name: p for p in self._projs if p.plasticity is not None}
        for name, w in weights.items():
            if name not in plastic:
                raise RankorderError(f"set_weights: {name!r} is not a plastic projection")
            w = np.asarray(w, dtype=float)
            if w.shape != plastic[name].w.shape:
                raise RankorderError(f"set_weights: {name!r} needs shape {plastic[name].w.shape}, got {w.shape}")
            plastic[name].w = w * plastic[name].mask

    def run(self, steps: int, stimulus: Mapping[str, np.ndarray] | None = None,
            learning: bool | Mapping[str, bool] = False, bias: Mapping[str, np.ndarray] | None = None,
            record_weights: bool = False) -> Result:
        net = self.network
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
            raise RankorderError(f"steps must be a positive integer, got {steps!r}")
        rasters, trials = check_stimulus(net, stimulus, steps)
        learn = learning_switches(net, learning)
        if any(learn.values()) and trials != 1:
            raise RankorderError(f"learning runs take one trial (weights are shared), got {trials}")
        biases = run_biases(net, bias, trials)
        pops = net.populations
        idx = {p.name: i for i, p in enumerate(pops)}
        u = [np.zeros((trials, p.size)) for p in pops]
        v = [np.zeros((trials, p.size)) for p in pops]
        ref_end = [np.full((trials, p.size), -1, dtype=np.int64) for p in pops]
        out = {p.name: np.zeros((trials, steps, p.size), dtype=bool) for p in pops}
        out.update(rasters)
        max_delay = max((p.spec.delay for p in self._projs), default=1)
        ring = [np.zeros((max_delay + 1, trials, p.size)) for p in pops]
        plastic = [p for p in self._projs if p.plasticity is not None and learn[p.spec.name]]
        for p in plastic:
            p.x = np.zeros((trials, p.w.shape[0]))
            p.y = np.zeros((trials, p.w.shape[1]))
        history = {p.spec.name: np.empty((steps,) + p.w.shape) for p in self._projs
                   if p.plasticity is not None} if record_weights else None
        spikes_now: dict[str, np.ndarray] = {}
        for k in range(steps):
            slot = k % (max_delay + 1)
            for name, r in rasters.items():
                spikes_now[name] = r[:, k, :]
            for i, p in enumerate(pops):
                a_in = ring[i][slot].copy()
                ring[i][slot] = 0.0
                if p.reset_interval and k % p.reset_interval == p.reset_offset:
                    u[i][:] = 0.0
                    v[i][:] = 0.0
                u[i] = u[i] * (1.0 - p.du) + a_in
                if p.refractory:
                    free = ref_end[i] < k
                    v[i] = np.where(free, v[i] * (1.0 - p.dv) + u[i] + biases[p.name], v[i])
                else:
                    v[i] = v[i] * (1.0 - p.dv) + u[i] + biases[p.name]
                s = v[i] > p.vth
                v[i][s] = 0.0
                if p.refractory:
                    ref_end[i][s] = k + p.refractory
                out[p.name][:, k, :] = s
                spikes_now[p.name] = s
            for p in self._projs:
                s_pre = spikes_now[p.spec.pre]
                if s_pre.any():
                    ring[idx[p.spec.post]][(k + p.spec.delay) % (max_delay + 1)] += p.deliver(s_pre)
            for p in plastic:
                s_pre = spikes_now[p.spec.pre][0].astype(float)
                s_post = spikes_now[p.spec.post][0].astype(float)
                p.x = p.x * p.dx + s_pre
                p.y = p.y * p.dy + s_post
                if s_pre.any() or s_post.any():
                    p.w += p.plasticity.A_plus * np.outer(p.x[0], s_post) - p.plasticity.A_minus * np.outer(s_pre, p.y[0])
                    np.clip(p.w, p.plasticity.w_min, p.plasticity.w_max, out=p.w)
                    p.w *= p.mask
            if history is not None:
                for p in self._projs:
                    if p.plasticity is not None:
                        history[p.spec.name][k] = p.w
        return Result(net, steps, trials, {name: spikes_from_raster(r) for name, r in out.items()},
                      self.weights, history, backend="numpy", settings={})


