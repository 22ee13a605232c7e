"""One run of the compiled step loop (``_kernel.c``, loaded by kernel.py): its arguments, and the spikes it records.

What the kernel reads of the network and that no run changes (sizes, constants, connectivity, CSR rows,
masks) is built once per compiled network (:class:`Static`). Per run only the state is set: one flat
buffer per kind (u, v, refractory ends, input rings, spikes), with each population's pointer an offset into
it, so that a run costs little besides the loop itself, also when a batch runs in many blocks (parallel_trials.py).
The state buffers and the spike records are taken from the compiled network's workspace (workspace.py)
and given back; the spike arrays returned are lent from it, and come back when the caller drops them.
"""

from __future__ import annotations

import ctypes
import math

import numpy as np

from rankorder.backends.numpy import kernel
from rankorder.errors import RankorderError

I64, P = ctypes.c_int64, ctypes.c_void_p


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
        self.ptr = {k: P(kernel.addr(a)) for k, a in arrays.items()}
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


class Recorded:
    """A block's spikes as the kernel wrote them: ``chunks`` of (source, trial, step, neuron) int32 records in
    step order, with how many of each are written, and ``counts[source, trial]``; sources are the populations,
    then the inputs."""

    def __init__(self, chunks, counts):
        self.chunks, self.counts = chunks, counts


def _own(specs: dict) -> dict[str, np.ndarray]:
    """Zeros of ``{name: (shape, dtype)}``, each on cache lines of its own, carved from one buffer: what the
    kernel writes as it runs, so that blocks running at the same time on other cores never write to one cache
    line (which makes each core wait for the other's)."""
    line = 64
    sizes = {k: math.prod(shape) * np.dtype(dt).itemsize for k, (shape, dt) in specs.items()}
    buf = np.zeros(sum(-(-n // line) * line for n in sizes.values()) + 2 * line, dtype=np.uint8)
    at, out = -kernel.addr(buf) % line, {}
    for k, (shape, dt) in specs.items():
        out[k] = buf[at:at + sizes[k]].view(dt).reshape(shape)
        at += -(-sizes[k] // line) * line
    return out


def record(compiled, steps, rasters, trials, learn, biases, record_weights):
    """Run the kernel: (:class:`Recorded`, weight history)."""
    st = compiled._c_static
    if st is None:
        st = compiled._c_static = Static(compiled.network, compiled._projs)
    lib, projs, pops, inputs = kernel.load(), compiled._projs, compiled.network.populations, compiled.network.inputs
    if max(steps, trials, st.largest) > I32_MAX:
        raise RankorderError(f"backend 'numpy': a run of {trials} trials x {steps} steps is beyond the compiled "
                             "loop's 32-bit spike records; compile with engine='numpy'")
    a, work = st.ptr, compiled._c_work
    # set by the kernel's first call (0; refractory ends -1), outside the GIL
    u = work.take(max(1, trials * int(st.state_off[-1])), np.float64)
    v = work.take(u.shape, np.float64)
    ref_end = work.take(max(1, trials * int(st.ref_off[-1])), np.int64)
    ring = work.take(max(1, trials * int(st.ring_off[-1])), np.float64)
    spk = work.take(max(1, trials * st.neurons), np.uint8)
    pu, pv, pre_end, pring, pspk = [(kernel.addr(buf) + buf.itemsize * trials * off[:-1]).astype(np.uintp)
                                    for buf, off in ((u, st.state_off), (v, st.state_off), (ref_end, st.ref_off),
                                                     (ring, st.ring_off), (spk, st.spk_off))]
    on = [p.plasticity is not None and learn[p.spec.name] for p in projs]
    n_pops, n_proj, u8 = (max(1, st.n_pops),), (max(1, st.n_proj),), np.uint8
    small = _own({"stable": (n_pops, u8), "rest": (n_pops, u8), "fired": ((max(1, st.n_in + st.n_pops),), u8),
                  "x_live": (n_proj, u8), "y_live": (n_proj, u8), "clean": (n_proj, u8),
                  "tmp": ((st.max_post,), np.float64), "n_out": ((1,), np.int64),
                  "counts": ((st.n_pops + st.n_in, trials), np.int64), "pending": ((max(1, int(st.pending_off[-1])),), u8)})
    small["clean"][:len(projs)] = [p.clean for p in projs]
    small["learn"] = kernel.u8(on or [0])
    counts, pending = small["counts"], small.pop("pending")
    ppend = (kernel.addr(pending) + st.pending_off[:-1]).astype(np.uintp)
    # a bias shared by every trial is passed once (run_biases broadcasts it: stride 0 over trials)
    shared = kernel.u8([biases[p.name].strides[0] == 0 for p in pops] or [0])
    bias = [kernel.f64(biases[p.name][0] if sh else biases[p.name]) for p, sh in zip(pops, shared)]
    raster = [np.ascontiguousarray(rasters[i.name]).view(np.uint8) for i in inputs]
    xs = [np.zeros(p.spec.shape[0]) if o else None for p, o in zip(projs, on)]
    ys = [np.zeros(p.spec.shape[1]) if o else None for p, o in zip(projs, on)]
    lists = {"bias": kernel.ptrs(bias or [None]), "u": pu, "v": pv, "ref_end": pre_end, "ring": pring, "pending": ppend,
             "raster": kernel.ptrs(raster or [None]), "spk": pspk, "W": st.weight_ptrs(projs),
             "x": kernel.ptrs(xs or [None]), "y": kernel.ptrs(ys or [None]), "shared": shared}
    b = {k: P(kernel.addr(x)) for k, x in (small | lists).items()}
    # records go into chunks, a new one twice the size when a step might not fit: nothing is copied to grow
    chunks = [[work.take((2 * trials * st.neurons + (1 << 16), 4), np.int32), 0]]
    history = {p.spec.name: np.empty((steps,) + p.spec.shape) for p in projs
               if p.plasticity is not None} if record_weights else None
    k = 0
    while k < steps:
        k_end = k + 1 if record_weights else steps
        out = chunks[-1][0]
        small["n_out"][0] = chunks[-1][1]
        done = lib.ro_run(
            I64(k), I64(k_end), I64(trials), I64(steps),
            I64(st.n_pops), a["size"], a["depth"], a["refractory"], a["reset_interval"], a["reset_offset"],
            a["keep_u"], a["keep_v"], a["vth"], b["bias"], b["shared"], b["u"], b["v"], b["ref_end"], b["ring"],
            b["pending"], b["stable"], b["rest"],
            I64(st.n_in), a["in_size"], b["raster"], b["spk"], b["fired"],
            I64(st.n_proj), a["pre"], a["post"], a["delay"], a["kind"], b["W"], a["indptr"], a["indices"], a["data"],
            b["tmp"],
            b["learn"], a["A_plus"], a["A_minus"], a["dx"], a["dy"], a["w_min"], a["w_max"], a["full"], a["mask"],
            b["x"], b["y"], b["x_live"], b["y_live"], b["clean"],
            P(kernel.addr(out)), b["n_out"], I64(len(out)), b["counts"])
        if done < 0:
            raise MemoryError("the reference's compiled loop could not allocate its work buffer")
        chunks[-1][1] = int(small["n_out"][0])
        if done < k_end:  # this chunk is full: go on from the step it stopped at in a new one
            chunks.append([work.take((2 * len(out), 4), np.int32), 0])
        k = done
        if history is not None and done == k_end:
            for p in projs:
                if p.plasticity is not None:
                    history[p.spec.name][k - 1] = p.w
    for p, c in zip(projs, small["clean"]):
        p.clean = bool(c)
    work.give(u, v, ref_end, ring, spk, *(c for c, n in chunks if not n))
    return Recorded([(c, n) for c, n in chunks if n], counts), history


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
            lib.ro_scatter(P(kernel.addr(chunk)), I64(n), I64(r.counts.shape[1]), I64(lo), P(kernel.addr(dst)),
                           P(kernel.addr(cursor)))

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
