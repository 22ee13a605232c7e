"""The reference's step loop in NumPy: one block of trials as one run (the engine ``numpy``).

Every step k, in this order (docs/semantics.md):

1. inputs emit their spikes of step k;
2. every LIF population takes the input that arrives at k, updates u, v,
   spikes and resets (Lava 0.10's floating-point LIF, LIFReset, LIFRefractory);
3. every projection sends step k's presynaptic spikes, weighted by its current
   weights, to arrive at k + delay (delivery.py);
4. every plastic projection with learning on updates its traces and weights
   (Lava's Loihi2FLearningRule, floating point, t_epoch = 1), then clips (plasticity.py).

It computes exactly those floating-point operations, element by element, but skips work whose result is
known (docs/performance.md):

- a population with nothing arriving, no reset due, and a state the last step left unchanged without
  spiking is at a fixed point: it is not updated;
- a projection delivers only the rows of presynaptic neurons that spiked (delivery.py);
- STDP touches only the rows of pre spikes and the columns of post spikes (plasticity.py);
- spikes are recorded as indices, never as a (trials, steps, size) raster.
"""

from __future__ import annotations

import numpy as np

from rankorder.backends.numpy.plasticity import start_traces, stdp_step


def simulate_block(compiled, steps, rasters, trials, learn, biases, record_weights):
    """One block of trials of ``compiled`` (a CompiledNumpy), as one run: (spikes, weight history)."""
    net, projs = compiled.network, compiled._projs
    pops = net.populations
    idx = {p.name: i for i, p in enumerate(pops)}
    # per population: the ring of inputs in flight, one slot per delay into it (+1)
    depth = [1 + max((q.spec.delay for q in projs if q.spec.post == p.name), default=0) for p in pops]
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
    plastic = [p for p in projs if p.plasticity is not None and learn[p.spec.name]]
    for p in plastic:
        start_traces(p)
    history = {p.spec.name: np.empty((steps,) + p.w.shape) for p in projs
               if p.plasticity is not None} if record_weights else None
    routes = [(p, p.spec.pre, idx[p.spec.post], p.spec.delay) for p in projs]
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
                stdp_step(p, spikes_now[pre][0], spikes_now[post][0], fired[pre], fired[post])
        if history is not None:
            for p in projs:
                if p.plasticity is not None:
                    history[p.spec.name][k] = p.w
    return {p.name: spike_array(recorded[i], trials) for i, p in enumerate(pops)}, history


def spike_array(rec: list[tuple[int, np.ndarray, np.ndarray]], trials: int) -> np.ndarray:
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
