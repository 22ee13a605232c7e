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

A run of several trials (independent, and never learning: docs/semantics.md)
runs in blocks of trials, at the same time on ``threads`` threads (split.py):
the result is that of one block, bit for bit.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from rankorder.backends.base import Compiled, checked_weights
from rankorder.errors import RankorderError
from rankorder.backends.numpy import c_loop, kernel, split
from rankorder.backends.numpy.declared import DECLARATION
from rankorder.backends.numpy.workspace import Workspace
from rankorder.model import Network

SPARSE_DENSITY = 0.25  # an explicit static projection at or below this density delivers through CSR rows


class _Proj:
    """A projection's run-time form: signed weights, delivery, and STDP state."""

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

    def __init__(self, network: Network, engine: str = "auto", threads: int = 1):
        self.network = network
        self.settings = {}  # ``threads`` is not recorded: it cannot change a result
        self.threads = threads
        self._projs = [_Proj(p, network.dt) for p in network.projections]
        self._c_static = None  # the C loop's arguments that no run changes (c_loop.Static), built at the first run
        self._c_work = Workspace()  # the C loop's state, records and lent spike arrays, kept from run to run
        self._c_pool = None  # (threads, the pool of threads that runs a batch's blocks), made at the first batch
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
        if trials > 1 and not any(learn.values()) and (self.threads > 1 or self.engine == "c"):
            return split.run_blocks(self, steps, rasters, trials, learn, biases, record_weights)
        return self._simulate_block(steps, rasters, trials, learn, biases, record_weights)

    def _simulate_block(self, steps, rasters, trials, learn, biases, record_weights):
        """One block of trials, as one run."""
        net = self.network
        if self.engine == "c":
            return c_loop.run(self, steps, rasters, trials, learn, biases, record_weights)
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
        if s["threads"] is None or s["threads"] < 1:
            raise RankorderError(f"backend 'numpy': threads must be an integer >= 1, got {s['threads']!r}")
        if s["precision"] == "fixed":  # Loihi 2 fixed point: rankorder.backends.numpy.fixed_point
            from rankorder.backends.numpy.fixed_point import CompiledFixed

            if s["engine"] == "c":
                raise RankorderError("backend 'numpy': precision 'fixed' has the numpy engine only")
            return CompiledFixed(network, seed=s["seed"], quantised=s["quantised"])
        return CompiledNumpy(network, s["engine"], s["threads"])


BACKEND = NumpyBackend()
