"""The reference simulator. Every step k, in this order (docs/semantics.md):

1. inputs emit their spikes of step k;
2. every LIF population takes the input that arrives at k, updates u, v,
   spikes and resets (Lava 0.10's floating-point LIF, LIFReset, LIFRefractory);
3. every projection sends step k's presynaptic spikes, weighted by its current
   weights, to arrive at k + delay;
4. every plastic projection with learning on updates its traces and weights
   (Lava's Loihi2FLearningRule, floating point, t_epoch = 1), then clips.

Two engines compute it, chosen by the setting ``engine``: ``c`` (kernel.py,
``_kernel.c``: the same operations in the same order, no fused multiply-add),
``numpy``, or ``auto`` (the default: ``c`` when the kernel builds, else
``numpy``). Both are held bit for bit to the loop as first written
(tests/backends) and to each other (the conformance matrix's ``numpy-engines`` row). It
computes exactly those floating-point operations, element by element, but
skips work whose result is known (docs/performance.md):

- a population with nothing arriving, no reset due, and a state the last
  step left unchanged without spiking is at a fixed point: it is not updated;
- a projection delivers only the rows of presynaptic neurons that spiked
  (dense rows summed in index order; sparse explicit projections as CSR rows);
- STDP touches only the rows of pre spikes and the columns of post spikes
  (every other synapse gets ``W + 0.0``, then a clip that cannot act on a
  weight already within bounds); a trace that is still all zeros is not decayed;
- spikes are recorded as indices, never as a (trials, steps, size) raster.
"""

from __future__ import annotations

import ctypes
from typing import Mapping

import numpy as np

from rankorder.backends.base import Compiled, checked_weights
from rankorder.errors import RankorderError
from rankorder.backends.numpy import kernel
from rankorder.backends.numpy.declared import DECLARATION
from rankorder.model import Network

SPARSE_DENSITY = 0.25  # an explicit static projection at or below this density delivers through CSR rows


class _Proj:
    """A projection's run-time form: signed weights, delivery, and STDP state."""

    def __init__(self, p, dt: float):
        self.spec = p
        self.diag = p.connector == "one_to_one"
        self.mask = p.mask
        self.full = bool(p.mask.all())  # every synapse exists: the mask cannot change a weight
        self.w = np.array(p.signed_weights, dtype=float)  # (pre, post); current weights
        self.plasticity = p.plasticity
        self.clean = True  # plastic weights are within [w_min, w_max] on the mask and 0 off it
        if self.plasticity is not None:
            self.dx, self.dy = self.plasticity.trace_decay(dt)
        self.mask_u8 = np.ascontiguousarray(p.mask, dtype=np.uint8)
        self.sparse = (not self.diag and self.plasticity is None and p.connector == "explicit"
                       and p.mask.sum() <= SPARSE_DENSITY * p.mask.size)
        if self.sparse:  # CSR by presynaptic neuron, columns ascending within a row
            rows, cols = np.nonzero(p.mask)
            self.indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=p.mask.shape[0]))])
            self.indices = cols.astype(np.int64)
            self.data = self.w[rows, cols]

    def deliver(self, s_pre: np.ndarray) -> np.ndarray:
        """(trials, pre) spikes -> (trials, post) input: the sum over spiking rows, in row order."""
        trials = s_pre.shape[0]
        n_post = self.w.shape[1]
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

    def learn(self, s_pre: np.ndarray, s_post: np.ndarray, pre_any: bool, post_any: bool) -> None:
        """One step of STDP; ``s_pre``/``s_post`` are one trial's bool spikes of this step.

        In place and restricted to the rows of pre spikes and columns of post
        spikes, the same operations as ``x = x dx + s_pre``, ``y = y dy + s_post``,
        ``W = clip(W + (A+ x (x) s_post - A- s_pre (x) y))``: with spikes in {0, 1},
        ``x * 1 = x`` and ``A * 0 - ... = 0`` exactly.
        """
        st = self.plasticity
        if self.x_live or pre_any:
            np.multiply(self.x, self.dx, out=self.x)
            self.x_live = True
        if self.y_live or post_any:
            np.multiply(self.y, self.dy, out=self.y)
            self.y_live = True
        if not (pre_any or post_any):
            return
        rows = s_pre.nonzero()[0]
        cols = s_post.nonzero()[0]
        self.x[rows] += 1.0
        self.y[cols] += 1.0
        w = self.w
        if not self.clean:  # weights set from outside: the first update clips and masks them all, as written
            w += st.A_plus * np.outer(self.x, s_post.astype(float)) - st.A_minus * np.outer(s_pre.astype(float), self.y)
            np.clip(w, st.w_min, st.w_max, out=w)
            w *= self.mask
            self.clean = True
            return
        old_rows = w[rows] if rows.size else None  # before any change of this step
        if cols.size:  # post spikes: W[i, j] += A+ x_i (rows of pre spikes are redone below)
            new_cols = w[:, cols]
            new_cols += (st.A_plus * self.x)[:, None]
            np.maximum(new_cols, st.w_min, out=new_cols)
            np.minimum(new_cols, st.w_max, out=new_cols)
            if not self.full:
                new_cols *= self.mask[:, cols]
            w[:, cols] = new_cols
        if old_rows is not None:  # pre spikes: W[i, j] += A+ x_i s_post_j - A- y_j
            new_rows = old_rows
            dw = (st.A_plus * self.x[rows])[:, None] * s_post
            dw -= st.A_minus * self.y
            new_rows += dw
            np.maximum(new_rows, st.w_min, out=new_rows)
            np.minimum(new_rows, st.w_max, out=new_rows)
            if not self.full:
                new_rows *= self.mask[rows]
            w[rows] = new_rows


class CompiledNumpy(Compiled):
    """``engine``: "c" runs the compiled step loop (kernel.py), "numpy" the NumPy loop, "auto" the first that
    is available; both give the same bits.

    The compiled loop implements exactly the NumPy loop: a compile setting that
    changes what a step computes must either be added to ``_kernel.c`` too or
    set ``engine = "numpy"``.
    """

    backend = "numpy"

    def __init__(self, network: Network, engine: str = "auto"):
        self.network = network
        self.settings = {}
        self._projs = [_Proj(p, network.dt) for p in network.projections]
        if engine == "c" and kernel.load() is None:
            raise RankorderError(f"backend 'numpy': engine 'c' is not available here: {kernel.error()}")
        self.engine = engine if engine != "auto" else ("c" if kernel.load() is not None else "numpy")

    @property
    def weights(self) -> dict[str, np.ndarray]:
        return {p.spec.name: p.w.copy() for p in self._projs if p.plasticity is not None}

    def set_weights(self, weights: Mapping[str, np.ndarray]) -> None:
        plastic = {p.spec.name: p for p in self._projs if p.plasticity is not None}
        for name, w in checked_weights(self.network, weights).items():
            p = plastic[name]
            p.w = w
            p.clean = bool(np.all((p.w >= p.plasticity.w_min) & (p.w <= p.plasticity.w_max) | ~p.mask))

    def _simulate(self, steps, rasters, trials, learn, biases, record_weights):
        net = self.network
        if self.engine == "c":
            return self._run_c(steps, rasters, trials, learn, biases, record_weights)
        pops = net.populations
        idx = {p.name: i for i, p in enumerate(pops)}
        # per population: the ring of inputs in flight, one slot per delay into it (+1)
        depth = [1 + max((q.spec.delay for q in self._projs if q.spec.post == p.name), default=0) for p in pops]
        ring = [np.zeros((d, trials, p.size)) for d, p in zip(depth, pops)]
        pending = [np.zeros(d, dtype=bool) for d in depth]  # slot holds something
        u = [np.zeros((trials, p.size)) for p in pops]
        v = [np.zeros((trials, p.size)) for p in pops]
        ref_end = [np.full((trials, p.size), -1, dtype=np.int64) for p in pops]
        keep_u = [1.0 - p.du for p in pops]
        keep_v = [1.0 - p.dv for p in pops]
        bias_of = [biases[p.name] for p in pops]
        stable = [False] * len(pops)
        silent = {p.name: np.zeros((trials, p.size), dtype=bool) for p in pops}
        recorded: list[list[tuple[int, np.ndarray, np.ndarray]]] = [[] for _ in pops]
        input_any = {name: r.any(axis=(0, 2)) for name, r in rasters.items()}
        plastic = [p for p in self._projs if p.plasticity is not None and learn[p.spec.name]]
        for p in plastic:
            p.x = np.zeros(p.w.shape[0])
            p.y = np.zeros(p.w.shape[1])
            p.x_live = p.y_live = False
        history = {p.spec.name: np.empty((steps,) + p.w.shape) for p in self._projs
                   if p.plasticity is not None} if record_weights else None
        routes = [(p, p.spec.pre, idx[p.spec.post], p.spec.delay) for p in self._projs]
        spikes_now: dict[str, np.ndarray] = {}
        fired: dict[str, bool] = {}
        for k in range(steps):
            for name, r in rasters.items():
                fired[name] = bool(input_any[name][k])
                spikes_now[name] = r[:, k, :]
            for i, p in enumerate(pops):
                slot = k % depth[i]
                has_in = pending[i][slot]
                reset = p.reset_interval and k % p.reset_interval == p.reset_offset
                if stable[i] and not has_in and not reset:
                    fired[p.name] = False
                    spikes_now[p.name] = silent[p.name]
                    continue
                if reset:
                    u[i].fill(0.0)
                    v[i].fill(0.0)
                if has_in or reset:  # the state changes: update in place
                    un, vn = u[i], v[i]
                    un *= keep_u[i]
                    if has_in:
                        a_in = ring[i][slot]
                        un += a_in
                        a_in.fill(0.0)
                        pending[i][slot] = False
                else:  # keep the old state to see whether it moved
                    un = u[i] * keep_u[i]
                    vn = v[i].copy()
                if p.refractory:
                    free = ref_end[i] < k
                    vn = np.where(free, vn * keep_v[i] + un + bias_of[i], vn)
                else:
                    vn *= keep_v[i]
                    vn += un
                    vn += bias_of[i]
                s = vn > p.vth
                any_s = bool(s.any())
                if any_s:
                    vn[s] = 0.0
                    if p.refractory:
                        ref_end[i][s] = k + p.refractory
                    b, n = np.nonzero(s)
                    recorded[i].append((k, b, n))
                    stable[i] = False
                elif has_in or reset or (p.refractory and ref_end[i].max() >= k):
                    stable[i] = False
                else:  # nothing arrived: if nothing moved either, nothing will until something arrives
                    stable[i] = np.array_equal(un, u[i]) and np.array_equal(vn, v[i])
                u[i], v[i] = un, vn
                fired[p.name] = any_s
                spikes_now[p.name] = s
            for p, pre, post, delay in routes:
                if fired[pre]:
                    d = depth[post]
                    slot = (k + delay) % d
                    ring[post][slot] += p.deliver(spikes_now[pre])
                    pending[post][slot] = True
            for p in plastic:
                pre, post = p.spec.pre, p.spec.post
                if p.x_live or p.y_live or fired[pre] or fired[post]:
                    p.learn(spikes_now[pre][0], spikes_now[post][0], fired[pre], fired[post])
            if history is not None:
                for p in self._projs:
                    if p.plasticity is not None:
                        history[p.spec.name][k] = p.w
        return {p.name: _spike_array(recorded[i], trials) for i, p in enumerate(pops)}, history

    def _run_c(self, steps, rasters, trials, learn, biases, record_weights):
        net, lib = self.network, kernel.load()
        I64, P = ctypes.c_int64, ctypes.c_void_p
        pops, inputs = net.populations, net.inputs
        n_in = len(inputs)
        src = {inp.name: s for s, inp in enumerate(inputs)} | {p.name: n_in + i for i, p in enumerate(pops)}
        pidx = {p.name: i for i, p in enumerate(pops)}
        depth = [1 + max((q.spec.delay for q in self._projs if q.spec.post == p.name), default=0) for p in pops]
        size = kernel.i64([p.size for p in pops])
        keep = [kernel.f64([1.0 - getattr(p, f) for p in pops]) for f in ("du", "dv")]
        # a bias shared by every trial is passed once (run_biases broadcasts it: stride 0 over trials)
        shared = kernel.u8([biases[p.name].strides[0] == 0 for p in pops] or [0])
        bias = [kernel.f64(biases[p.name][0] if sh else biases[p.name]) for p, sh in zip(pops, shared)]
        u = [np.zeros(trials * p.size) for p in pops]
        v = [np.zeros(trials * p.size) for p in pops]
        ref_end = [np.full(trials * p.size if p.refractory else 1, -1, dtype=np.int64) for p in pops]
        ring = [np.zeros(d * trials * p.size) for d, p in zip(depth, pops)]
        pending = [np.zeros(d, dtype=np.uint8) for d in depth]
        stable = np.zeros(len(pops), dtype=np.uint8)
        rest = np.zeros(len(pops), dtype=np.uint8)
        raster = [np.ascontiguousarray(rasters[i.name]).view(np.uint8) for i in inputs]
        spk = [np.zeros(trials * i.size, dtype=np.uint8) for i in inputs] + [np.zeros(trials * p.size, dtype=np.uint8)
                                                                             for p in pops]
        fired = np.zeros(n_in + len(pops), dtype=np.uint8)
        projs = self._projs
        on = [p.plasticity is not None and learn[p.spec.name] for p in projs]
        kind = kernel.i64([0 if p.diag else 2 if p.sparse else 1 for p in projs])
        tmp = np.zeros(max([p.w.shape[1] for p in projs], default=1))
        rules = [p.plasticity for p in projs]
        par = {f: kernel.f64([getattr(r, f) if r is not None else 0.0 for r in rules])
               for f in ("A_plus", "A_minus", "w_min", "w_max")}
        dx = kernel.f64([p.dx if p.plasticity is not None else 0.0 for p in projs])
        dy = kernel.f64([p.dy if p.plasticity is not None else 0.0 for p in projs])
        xs = [np.zeros(p.w.shape[0]) if o else None for p, o in zip(projs, on)]
        ys = [np.zeros(p.w.shape[1]) if o else None for p, o in zip(projs, on)]
        live = [np.zeros(len(projs), dtype=np.uint8) for _ in range(2)]
        clean = kernel.u8([p.clean for p in projs])
        n_out = np.zeros(1, dtype=np.int64)
        total = trials * (int(size.sum()) + sum(i.size for i in inputs))
        out = np.empty((2 * total + (1 << 16), 4), dtype=np.int64)  # grows (doubling) when a step might not fit
        keepalive = [kernel.ptrs(a) for a in (bias, u, v, ref_end, ring, pending, raster, spk, [p.w for p in projs],
                                               [p.indptr if p.sparse else None for p in projs],
                                               [p.indices if p.sparse else None for p in projs],
                                               [p.data if p.sparse else None for p in projs],
                                               [p.mask_u8 for p in projs], xs, ys)]
        (pb, pu, pv, pre_end, pring, ppend, prast, pspk, pw, pptr, pind, pdat, pmask, px, py) = [
            P(a.ctypes.data) for a in keepalive]
        depth_arr = kernel.i64(depth)
        fixed = [I64(trials), I64(steps), I64(len(pops)), P(size.ctypes.data), P(depth_arr.ctypes.data)]
        meta = [kernel.i64([getattr(p, f) for p in pops]) for f in ("refractory", "reset_interval", "reset_offset")]
        vth = kernel.f64([p.vth for p in pops])
        in_size = kernel.i64([i.size for i in inputs] or [0])
        pre = kernel.i64([src[p.spec.pre] for p in projs] or [0])
        post = kernel.i64([pidx[p.spec.post] for p in projs] or [0])
        delay = kernel.i64([p.spec.delay for p in projs] or [0])
        learn_u8 = kernel.u8(on or [0])
        full = kernel.u8([p.full for p in projs] or [0])
        history = {p.spec.name: np.empty((steps,) + p.w.shape) for p in projs
                   if p.plasticity is not None} if record_weights else None
        k = 0
        while k < steps:
            k_end = k + 1 if record_weights else steps
            args = [I64(k), I64(k_end)] + fixed + [P(a.ctypes.data) for a in meta] + [
                P(keep[0].ctypes.data), P(keep[1].ctypes.data), P(vth.ctypes.data), pb, P(shared.ctypes.data), pu, pv,
                pre_end, pring, ppend, P(stable.ctypes.data), P(rest.ctypes.data), I64(n_in), P(in_size.ctypes.data), prast, pspk, P(fired.ctypes.data),
                I64(len(projs)), P(pre.ctypes.data), P(post.ctypes.data), P(delay.ctypes.data), P(kind.ctypes.data),
                pw, pptr, pind, pdat, P(tmp.ctypes.data), P(learn_u8.ctypes.data)] + [
                P(par[f].ctypes.data) for f in ("A_plus", "A_minus")] + [
                P(dx.ctypes.data), P(dy.ctypes.data), P(par["w_min"].ctypes.data), P(par["w_max"].ctypes.data),
                P(full.ctypes.data), pmask, px, py, P(live[0].ctypes.data), P(live[1].ctypes.data),
                P(clean.ctypes.data), P(out.ctypes.data), P(n_out.ctypes.data), I64(len(out))]
            done = lib.ro_run(*args)
            if done < 0:
                raise MemoryError("the reference's compiled loop could not allocate its work buffer")
            if done < k_end:  # the spike buffer is full: grow it and go on from the step it stopped at
                out = np.concatenate([out, np.empty_like(out)])
            k = done
            if history is not None and done == k_end:
                for p in projs:
                    if p.plasticity is not None:
                        history[p.spec.name][k - 1] = p.w
        for p, c in zip(projs, clean):
            p.clean = bool(c)
        rec = out[: int(n_out[0])]
        order = np.argsort(rec[:, 0] * trials + rec[:, 1], kind="stable")
        rec = rec[order]
        bounds = np.searchsorted(rec[:, 0], np.arange(len(pops) + n_in + 1))
        spikes = {}
        for i, name in enumerate([p.name for p in pops] + [inp.name for inp in inputs]):
            spikes[name] = np.ascontiguousarray(rec[bounds[i]:bounds[i + 1], 1:])
        return spikes, history


def _spike_array(rec: list[tuple[int, np.ndarray, np.ndarray]], trials: int) -> np.ndarray:
    """Recorded (step, trials, neurons) -> (n, 3) (trial, step, neuron), sorted as ``np.argwhere`` of a raster."""
    if not rec:
        return np.zeros((0, 3), dtype=np.int64)
    out = np.empty((sum(len(b) for _, b, _ in rec), 3), dtype=np.int64)
    out[:, 0] = np.concatenate([b for _, b, _ in rec])
    out[:, 1] = np.concatenate([np.full(len(b), k) for k, b, _ in rec])
    out[:, 2] = np.concatenate([n for _, _, n in rec])
    if trials > 1:  # recorded step by step; within a trial that is already (step, neuron) order
        out = out[np.argsort(out[:, 0], kind="stable")]
    return out


class NumpyBackend:
    name = "numpy"
    declaration = DECLARATION

    def compile(self, network: Network, **settings) -> CompiledNumpy:
        s = DECLARATION.check(settings)
        if s["precision"] == "fixed":  # Loihi 2 fixed point: rankorder.backends.numpy.fixed_point
            from rankorder.backends.numpy.fixed_point import CompiledFixed

            if s["engine"] == "c":
                raise RankorderError("backend 'numpy': precision 'fixed' has the numpy engine only")
            return CompiledFixed(network, seed=s["seed"], quantised=s["quantised"])
        return CompiledNumpy(network, s["engine"])


BACKEND = NumpyBackend()
