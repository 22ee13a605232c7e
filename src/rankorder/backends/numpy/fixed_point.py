"""The reference's fixed-point mode: Lava 0.10's fixed-point arithmetic (Loihi 2 formats), in NumPy.

``NumpyBackend.compile(network, precision="fixed")`` quantises the network
(:func:`rankorder.fixed_point.quantise`) and simulates the integers Lava's
``fixed_pt`` models compute, in the order of docs/semantics.md:

- LIF (``AbstractPyLifModelFixed``): ``u`` decays by ``(du + 1) / 4096`` and
  ``v`` by ``dv / 4096`` with sign-magnitude right shifts, synaptic input is
  shifted left by 6, ``u`` wraps at 24 bits (as Lava writes it), ``v``
  saturates at 24 bits, ``bias = mant << exp``, spikes where ``v > vth << 6``;
- Dense / DelayDense (``PyDenseModelBitAcc``): the integer sum over spiking
  pre neurons, then shifted by ``weight_exp`` (left, or right for a negative one);
- STDP (``LearningConnectionModelBitApproximate``, t_epoch = 1): 7-bit traces
  decayed by ``exp(-1/tau)`` with stochastic rounding, impulses added, weights
  updated in 1/128 of a mantissa step and stochastically rounded, then clipped
  to ``[w_min, w_max]`` on existing synapses. The random numbers are Lava's own
  (:class:`rankorder.fixed_point.learning.LavaLearningRandom`, the rule's
  ``rng_seed`` = ``seed``), drawn as the stock graph of the ``lava`` backend draws
  them: one set per set of learning projections (Lava builds a learning graph
  for each), advanced on every step of every learning run with that set and on
  the silent steps Lava pads between runs to the populations' reset grid. With
  the same spikes, learning matches Lava bit for bit (docs/backends.md).

Static networks match Lava ``fixed_pt`` bit for bit. Weights are reported in
model units (mantissa / gain); spikes as everywhere else.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from rankorder.backends.base import Compiled, checked_weights, spikes_from_raster
from rankorder.fixed_point.learning import LavaLearningRandom
from rankorder.model import Network

UNITY = 4096
MAX_UV = 2 ** 23
TRACE_MAX = 127


def _decay(x: np.ndarray, keep: int) -> np.ndarray:
    """Lava's ``sign(x * keep) * (|x * keep| >> 12)``, as int64."""
    p = x.astype(np.int64) * keep
    return (np.sign(p) * (np.abs(p) >> 12)).astype(np.int64)


def _shift(a: np.ndarray, e: int) -> np.ndarray:
    return np.left_shift(a, e) if e > 0 else np.right_shift(a, -e)


class _FixedProj:
    def __init__(self, spec, q, dt):
        self.spec = spec
        self.q = q
        self.mask = spec.mask
        self.w = q.weights.astype(np.int64).copy()  # (pre, post) signed mantissas
        self.plasticity = spec.plasticity
        if self.plasticity is not None:
            r = q.rule
            self.decay_x = float(np.exp(-1.0 / r["x1_tau"]))
            self.decay_y = float(np.exp(-1.0 / r["y1_tau"]))
            # accumulator units (1/128 mantissa step) per unit of trace: Lava stores the exponent + 7
            self.c_plus = r["mant_plus"] * 2 ** (r["exp_plus"] + 7)
            self.c_minus = r["mant_minus"] * 2 ** (r["exp_minus"] + 7)
            self.imp_x, self.imp_y = r["x1_impulse"], r["y1_impulse"]

    def deliver(self, s_pre: np.ndarray) -> np.ndarray:
        return _shift(s_pre.astype(np.int64) @ self.w, self.q.weight_exp)


class CompiledFixed(Compiled):
    """A quantised network on the reference's integer loop (the ``precision="fixed"`` mode)."""

    backend = "numpy"
    settings = {"precision": "fixed"}

    def __init__(self, network: Network, seed: int = 0, quantised=None):
        from rankorder.fixed_point.quantise import quantise

        self.network = network
        self.quantised = quantised or quantise(network)
        self.seed = int(seed)
        self._projs = [_FixedProj(p, self.quantised.projs[p.name], network.dt) for p in network.projections]
        self._grid = 1  # Lava pads between runs to a multiple of every reset interval (backends/lava/graph.py)
        for p in network.populations:
            if p.reset_interval:
                self._grid = self._grid * p.reset_interval // math.gcd(self._grid, p.reset_interval)
        self._random: dict[frozenset, dict[str, LavaLearningRandom]] = {}  # learning set -> its numbers

    def _learning_random(self, plastic: list) -> dict[str, LavaLearningRandom]:
        """The random numbers of the learning graph of ``plastic`` (Lava: one graph per learning set, whose
        time runs on over its runs and the silent steps padded before each to the reset grid)."""
        key = frozenset(p.spec.name for p in plastic)
        if key not in self._random:
            self._random[key] = {name: LavaLearningRandom(self.seed) for name in key}
        out = self._random[key]
        for rand in out.values():
            if rand.steps:
                rand.skip(-rand.steps % self._grid)
        return out

    @property
    def weights(self) -> dict[str, np.ndarray]:
        return {p.spec.name: self.quantised.weights_to_model(p.spec.name, p.w) for p in self._projs
                if p.plasticity is not None}

    def set_weights(self, weights: Mapping[str, np.ndarray]) -> None:
        plastic = {p.spec.name: p for p in self._projs if p.plasticity is not None}
        for name, w in checked_weights(self.network, weights).items():
            plastic[name].w = self.quantised.weights_to_lava(name, w)

    def _simulate(self, steps, rasters, trials, learn, biases, record_weights):
        net, Q = self.network, self.quantised
        pops = net.populations
        idx = {p.name: i for i, p in enumerate(pops)}
        qp = [Q.pops[p.name] for p in pops]
        beff = []
        for p in pops:
            mant, exp = Q.bias_to_lava(p.name, np.asarray(biases[p.name]))
            beff.append(np.where(exp >= 0, mant << exp, mant >> -exp).astype(np.int64))
        u = [np.zeros((trials, p.size), np.int64) for p in pops]
        v = [np.zeros((trials, p.size), np.int64) for p in pops]
        ref_end = [np.full((trials, p.size), -1, dtype=np.int64) for p in pops]
        out = {p.name: np.zeros((trials, steps, p.size), dtype=bool) for p in pops}
        out.update(rasters)
        max_delay = max((p.spec.delay for p in self._projs), default=1)
        ring = [np.zeros((max_delay + 1, trials, p.size), np.int64) for p in pops]
        plastic = [p for p in self._projs if p.plasticity is not None and learn[p.spec.name]]
        rand = self._learning_random(plastic) if plastic else {}
        for p in plastic:
            p.x = np.zeros(p.w.shape[0], np.int64)
            p.y = np.zeros(p.w.shape[1], np.int64)
        history = {p.spec.name: np.empty((steps,) + p.w.shape) for p in self._projs
                   if p.plasticity is not None} if record_weights else None
        spikes_now: dict[str, np.ndarray] = {}
        for k in range(steps):
            slot = k % (max_delay + 1)
            for name, r in rasters.items():
                spikes_now[name] = r[:, k, :]
            for i, p in enumerate(pops):
                q = qp[i]
                a_in = ring[i][slot].copy()
                ring[i][slot] = 0
                if p.reset_interval and k % p.reset_interval == p.reset_offset:
                    u[i][:] = 0
                    v[i][:] = 0
                held = ref_end[i] >= k if p.refractory else None
                v_before = v[i].copy() if p.refractory else None
                dc = _decay(u[i], UNITY - (q.du + 1)) + (a_in << 6)
                wrapped = np.where(dc > MAX_UV, dc - 2 * MAX_UV, dc)
                wrapped = np.where(wrapped <= -MAX_UV, dc + 2 * MAX_UV, wrapped)  # as Lava 0.10 writes it
                u[i] = wrapped
                v[i] = np.clip(_decay(v[i], UNITY - q.dv) + u[i] + beff[i], -MAX_UV + 1, MAX_UV - 1)
                if p.refractory:
                    v[i] = np.where(held, v_before, v[i])
                s = v[i] > (q.vth << 6)
                v[i][s] = 0
                if p.refractory:
                    ref_end[i][s] = k + p.refractory
                out[p.name][:, k, :] = s
                spikes_now[p.name] = s
            for p in self._projs:
                s_pre = spikes_now[p.spec.pre]
                if s_pre.any():
                    ring[idx[p.spec.post]][(k + p.spec.delay) % (max_delay + 1)] += p.deliver(s_pre)
            for p in plastic:
                self._learn_step(p, spikes_now[p.spec.pre][0], spikes_now[p.spec.post][0], rand[p.spec.name])
            if history is not None:
                for p in self._projs:
                    if p.plasticity is not None:
                        history[p.spec.name][k] = Q.weights_to_model(p.spec.name, p.w)
        return {name: spikes_from_raster(r) for name, r in out.items()}, history

    @staticmethod
    def _learn_step(p: _FixedProj, s_pre: np.ndarray, s_post: np.ndarray, rand: LavaLearningRandom) -> None:
        """One step of Lava's bit-approximate learning engine (t_epoch = 1), with its random numbers."""
        r_x, r_y, r_w = rand.step()

        def decay(t, factor, r):
            d = factor * t
            return (np.floor(d) + (r < d % 1)).astype(np.int64)

        p.x = decay(p.x, p.decay_x, r_x)
        p.y = decay(p.y, p.decay_y, r_y)
        pre, post = s_pre.astype(bool), s_post.astype(bool)
        p.x[pre] = np.minimum(p.x[pre] + p.imp_x, TRACE_MAX)
        p.y[post] = np.minimum(p.y[post] + p.imp_y, TRACE_MAX)
        if not (pre.any() or post.any()):
            return
        # Lava's applier saturates each product and the sum after each one, in the dw string's order (x1 y0 first)
        lo, hi = -(2 ** 15) - 1, 2 ** 15 - 1
        acc = np.clip((p.w << 7) + np.clip(p.c_plus * np.outer(p.x, post), lo, hi), lo, hi)
        acc = np.clip(acc - np.clip(p.c_minus * np.outer(pre, p.y), lo, hi), lo, hi)
        scaled = acc / 128
        w = (np.floor(scaled) + (r_w < scaled % 1)).astype(np.int64)
        p.w = np.where(p.mask, np.clip(w, p.q.w_lo, p.q.w_hi), 0)
