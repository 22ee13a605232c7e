"""One run of the compiled step loop (``_kernel.c``, loaded by kernel.py): its arguments, and the spikes it records.

What the kernel reads of the network and that no run changes (sizes, constants, connectivity, CSR rows,
masks) is built once per compiled network (:class:`Static`). Per run only the state is set: one flat
buffer per kind (u, v, refractory ends, input rings, spikes), with each population's pointer an offset into
it, so that a run costs little besides the loop itself, also when a batch runs in many blocks (parallel_trials.py).
The state buffers and the spike records are taken from the compiled network's workspace (workspace.py)
and given back; the spike arrays returned are lent from it, and come back when the caller drops them.
"""

from __future__ import annotations

import math

import numpy as np

from rankorder.backends.numpy import kernel
from rankorder.errors import RankorderError

def _offsets(sizes) -> np.ndarray:
    return np.concatenate([[0], np.cumsum(sizes, dtype=np.int64)])


class Static:
    """The kernel's arguments that depend on the network only, as arrays kept alive here."""

    def __init__(self, network, projs):
        pops, inputs = network.populations, network.inputs
        self.n_pops, self.n_in, self.n_proj = len(pops), len(inputs), len(projs)
        src = {inp.name: s for s, inp in enumerate(inputs)} | {p.name: self.n_in + i for i, p in enumerate(pops)}
        pidx = {p.name: i for i, p in enumerate(pops)}
        depth = [1 + max((q.spec.delay for q in projs if q.spec.post == p.name), default=0) for p in pops]
        sizes = [p.size for p in pops]
        self.arrays = arrays = {
            "size": kernel.i64(sizes or [0]), "depth": kernel.i64(depth or [1]),
            "refractory": kernel.i64([p.refractory for p in pops] or [0]),
            "reset_interval": kernel.i64([p.reset_interval for p in pops] or [0]),
            "reset_offset": kernel.i64([p.reset_offset for p in pops] or [0]),
            "keep_u": kernel.f64([1.0 - p.du for p in pops] or [0.0]),
            "keep_v": kernel.f64([1.0 - p.dv for p in pops] or [0.0]),
            "vth": kernel.f64([p.vth for p in pops] or [0.0]),
            "in_size": kernel.i64([i.size for i in inputs] or [0]),
            "pre": kernel.i64([src[p.spec.pre] for p in projs] or [0]),
            "post": kernel.i64([pidx[p.spec.post] for p in projs] or [0]),
            "delay": kernel.i64([p.spec.delay for p in projs] or [0]),
            "kind": kernel.i64([0 if p.diag else 2 if p.sparse else 1 for p in projs] or [0]),
            "full": kernel.u8([p.full for p in projs] or [0]),
        }
        rules = [p.plasticity for p in projs]
        for f in ("A_plus", "A_minus", "w_min", "w_max"):
            arrays[f] = kernel.f64([getattr(r, f) if r is not None else 0.0 for r in rules] or [0.0])
        arrays["dx"] = kernel.f64([p.dx if p.plasticity is not None else 0.0 for p in projs] or [0.0])
        arrays["dy"] = kernel.f64([p.dy if p.plasticity is not None else 0.0 for p in projs] or [0.0])
        for f in ("indptr", "indices", "data"):
            arrays[f] = kernel.ptrs([getattr(p, f) if p.sparse else None for p in projs] or [None])
        arrays["mask"] = kernel.ptrs([p.mask_u8 for p in projs] or [None])
        #: the kernel's arguments that no run changes, by name (kernel_signature.DECLARED)
        self.args = {k: kernel.addr(a) for k, a in arrays.items()} | {
            "n_pops": self.n_pops, "n_inputs": self.n_in, "n_proj": self.n_proj}
        self.max_post = max([p.spec.shape[1] for p in projs], default=1)
        refractory = [p.size if p.refractory else 0 for p in pops]
        # per trial, each population's place in the flat state buffers (inputs first among the spike sources)
        self.state_off = _offsets(sizes)
        self.ref_off = _offsets(refractory)
        self.ring_off = _offsets([d * n for d, n in zip(depth, sizes)])
        self.pending_off = _offsets(depth)
        self.spk_off = _offsets([i.size for i in inputs] + sizes)
        self.neurons = int(self.spk_off[-1])  # per trial, inputs included: every one may spike in a step
        self.largest = max([self.n_pops + self.n_in] + sizes + [i.size for i in inputs])
        self._weights = (None, None)

    def weight_ptrs(self, projs) -> np.ndarray:
        """The projections' weight pointers, made again only when a weight array is replaced (set_weights)."""
        ws = self._weights[0]
        if ws is None or any(a is not p.w for a, p in zip(ws, projs)):
            ws = [p.w for p in projs]
            self._weights = ws, kernel.ptrs(ws or [None])
        return self._weights[1]


#: the kernel records a spike as four 32-bit integers (source, trial, step, neuron)
I32_MAX = 2**31 - 1
#: a cache line: what the kernel writes as it runs sits on lines of its own (zeros_on_own_cache_lines)
CACHE_LINE = 64


class Recorded:
    """A block's spikes as the kernel wrote them: ``chunks`` of (source, trial, step, neuron) int32 records in
    step order, with how many of each are written, and ``counts[source, trial]``; sources are the populations,
    then the inputs."""

    def __init__(self, chunks, counts):
        self.chunks, self.counts = chunks, counts


def zeros_on_own_cache_lines(specs: dict) -> dict[str, np.ndarray]:
    """Zeros of ``{name: (shape, dtype)}``, each on cache lines of its own, carved from one buffer: what the
    kernel writes as it runs, so that blocks running at the same time on other cores never write to one cache
    line (which makes each core wait for the other's)."""
    sizes = {k: math.prod(shape) * np.dtype(dt).itemsize for k, (shape, dt) in specs.items()}
    buf = np.zeros(sum(-(-n // CACHE_LINE) * CACHE_LINE for n in sizes.values()) + 2 * CACHE_LINE, dtype=np.uint8)
    at, out = -kernel.addr(buf) % CACHE_LINE, {}
    for k, (shape, dt) in specs.items():
        out[k] = buf[at:at + sizes[k]].view(dt).reshape(shape)
        at += -(-sizes[k] // CACHE_LINE) * CACHE_LINE
    return out


class BlockState:
    """A block's state buffers, taken from the workspace (the kernel's first call sets them: 0, refractory ends
    -1), and what the kernel writes besides (flags, counts, the row sum) on cache lines of their own."""

    def __init__(self, static: Static, work, projs, learn, trials: int):
        self.work = work
        self.u = work.take(max(1, trials * int(static.state_off[-1])), np.float64)
        self.v = work.take(self.u.shape, np.float64)
        self.ref_end = work.take(max(1, trials * int(static.ref_off[-1])), np.int64)
        self.ring = work.take(max(1, trials * int(static.ring_off[-1])), np.float64)
        self.spk = work.take(max(1, trials * static.neurons), np.uint8)
        n_pops, n_proj, u8 = (max(1, static.n_pops),), (max(1, static.n_proj),), np.uint8
        self.written = zeros_on_own_cache_lines({
            "stable": (n_pops, u8), "rest": (n_pops, u8), "fired": ((max(1, static.n_in + static.n_pops),), u8),
            "x_live": (n_proj, u8), "y_live": (n_proj, u8), "clean": (n_proj, u8),
            "tmp": ((static.max_post,), np.float64), "n_out": ((1,), np.int64),
            "counts": ((static.n_pops + static.n_in, trials), np.int64),
            "pending": ((max(1, int(static.pending_off[-1])),), u8)})
        self.written["clean"][:len(projs)] = [p.clean for p in projs]
        self.learning = [p.plasticity is not None and learn[p.spec.name] for p in projs]
        # STDP traces of the projections that learn (the kernel zeroes nothing of them: they start at zero here)
        self.x = [np.zeros(p.spec.shape[0]) if on else None for p, on in zip(projs, self.learning)]
        self.y = [np.zeros(p.spec.shape[1]) if on else None for p, on in zip(projs, self.learning)]

    def pointer_tables(self, static: Static, trials: int) -> dict[str, np.ndarray]:
        """Each population's (or source's) place in the flat state buffers, as the kernel's ``T **`` tables."""
        def table(buf, offsets):
            return (kernel.addr(buf) + buf.itemsize * trials * offsets[:-1]).astype(np.uintp)

        return {"u": table(self.u, static.state_off), "v": table(self.v, static.state_off),
                "ref_end": table(self.ref_end, static.ref_off), "ring": table(self.ring, static.ring_off),
                "spk": table(self.spk, static.spk_off),
                "pending": (kernel.addr(self.written["pending"]) + static.pending_off[:-1]).astype(np.uintp),
                "x": kernel.ptrs(self.x or [None]), "y": kernel.ptrs(self.y or [None])}

    def give_back(self) -> None:
        self.work.give(self.u, self.v, self.ref_end, self.ring, self.spk)


class RunInputs:
    """A run's inputs as the kernel reads them: each input's raster, and each population's bias, passed once
    when every trial shares it (run_biases broadcasts it: stride 0 over trials); the arrays that the pointer
    tables point into are kept alive here."""

    def __init__(self, pops, inputs, rasters, biases):
        self.bias_shared = kernel.u8([biases[p.name].strides[0] == 0 for p in pops] or [0])
        self.biases = [kernel.f64(biases[p.name][0] if sh else biases[p.name]) for p, sh in zip(pops, self.bias_shared)]
        self.rasters = [np.ascontiguousarray(rasters[i.name]).view(np.uint8) for i in inputs]

    def pointer_tables(self) -> dict[str, np.ndarray]:
        return {"bias_shared": self.bias_shared, "bias": kernel.ptrs(self.biases or [None]),
                "raster": kernel.ptrs(self.rasters or [None])}


class RecordChunks:
    """The kernel's spike records: chunks from the workspace, a new one twice the size of the last when a step
    might not fit in what is left of it, so that nothing is copied to grow."""

    def __init__(self, work, first: int):
        self.work = work
        self.chunks = [[work.take((first, 4), np.int32), 0]]  # [chunk, records written]

    @property
    def last(self) -> np.ndarray:
        """The chunk the kernel writes to."""
        return self.chunks[-1][0]

    @property
    def count(self) -> int:
        """The records written in the last chunk."""
        return self.chunks[-1][1]

    def written(self, n: int) -> None:
        self.chunks[-1][1] = n

    def grow(self) -> None:
        self.chunks.append([self.work.take((2 * len(self.last), 4), np.int32), 0])

    def filled(self) -> list[tuple[np.ndarray, int]]:
        """The chunks that hold records, with how many; the others go back to the workspace."""
        self.work.give(*(c for c, n in self.chunks if not n))
        return [(c, n) for c, n in self.chunks if n]


def weight_history(projs, steps: int, record_weights: bool) -> dict[str, np.ndarray] | None:
    """Room for every plastic projection's weights after each step, when they are recorded."""
    if not record_weights:
        return None
    return {p.spec.name: np.empty((steps,) + p.spec.shape) for p in projs if p.plasticity is not None}


def keep_weights(history, projs, step: int) -> None:
    for p in projs:
        if p.plasticity is not None:
            history[p.spec.name][step] = p.w


def record(compiled, steps, rasters, trials, learn, biases, record_weights):
    """Run the kernel on one block of trials: (:class:`Recorded`, weight history)."""
    static = compiled._c_static
    if static is None:
        static = compiled._c_static = Static(compiled.network, compiled._projs)
    lib, projs, net, work = kernel.load(), compiled._projs, compiled.network, compiled._c_work
    if max(steps, trials, static.largest) > I32_MAX:
        raise RankorderError(f"backend 'numpy': a run of {trials} trials x {steps} steps is beyond the compiled "
                             "loop's 32-bit spike records; compile with engine='numpy'")
    state = BlockState(static, work, projs, learn, trials)
    written = state.written
    inputs = RunInputs(net.populations, net.inputs, rasters, biases)
    arrays = {k: v for k, v in written.items() if k != "pending"} | state.pointer_tables(static, trials) | {
        "learn": kernel.u8(state.learning or [0]), "W": static.weight_ptrs(projs)} | inputs.pointer_tables()
    args = static.args | {k: kernel.addr(a) for k, a in arrays.items()} | {"trials": trials, "steps": steps}
    chunks = RecordChunks(work, 2 * trials * static.neurons + (1 << 16))
    history = weight_history(projs, steps, record_weights)
    k = 0
    while k < steps:
        k_end = k + 1 if record_weights else steps
        written["n_out"][0] = chunks.count
        done = lib.ro_run(k_start=k, k_end=k_end, out=kernel.addr(chunks.last), cap=len(chunks.last), **args)
        if done < 0:
            raise MemoryError("the reference's compiled loop could not allocate its work buffer")
        chunks.written(int(written["n_out"][0]))
        if done < k_end:  # this chunk is full: go on from the step it stopped at in a new one
            chunks.grow()
        k = done
        if history is not None and done == k_end:
            keep_weights(history, projs, k - 1)
    for p, c in zip(projs, written["clean"]):
        p.clean = bool(c)
    state.give_back()
    return Recorded(chunks.filled(), written["counts"]), history


def spikes(compiled, blocks, each=None) -> dict[str, np.ndarray]:
    """``{population or input: (n, 3) spikes}`` of a run from its blocks' records, ``blocks`` being
    ``[(first trial, Recorded)]`` in trial order: each source's rows sorted by (trial, step, neuron), written
    once, straight from the records, a block at a time by ``each(fn, items)`` (parallel_trials.py's threads; ctypes
    releases the GIL), or in turn."""
    net = compiled.network
    names = [p.name for p in net.populations] + [i.name for i in net.inputs]
    counts = np.concatenate([r.counts for _, r in blocks], axis=1)  # (sources, trials)
    ends = np.cumsum(counts, axis=1)
    starts = ends - counts  # per source and trial: the row its first spike goes to
    work = compiled._c_work
    out = {name: work.lend((int(ends[i, -1]) if ends.shape[1] else 0, 3), np.int64) for i, name in enumerate(names)}
    dst = kernel.ptrs(list(out.values()))
    lib = kernel.load()

    def scatter(job):
        (lo, r), cursor = job
        for chunk, n in r.chunks:
            lib.ro_scatter(rec=kernel.addr(chunk), n=n, trials=r.counts.shape[1], lo=lo, dst=kernel.addr(dst),
                           cursor=kernel.addr(cursor))

    jobs = []
    at = 0
    for lo, r in blocks:
        t = r.counts.shape[1]
        jobs.append(((lo, r), np.ascontiguousarray(starts[:, at:at + t])))
        at += t
    (each or (lambda fn, items: [fn(x) for x in items]))(scatter, jobs)
    work.give(*(c for _, r in blocks for c, _ in r.chunks))
    work.end_run()
    return out


def run(compiled, steps, rasters, trials, learn, biases, record_weights):
    """``CompiledNumpy._simulate`` on the C loop: ({population or input: (n, 3) spikes}, weight history)."""
    recorded, history = record(compiled, steps, rasters, trials, learn, biases, record_weights)
    return spikes(compiled, [(0, recorded)]), history
