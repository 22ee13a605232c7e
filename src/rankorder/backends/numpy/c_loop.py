"""One run of the compiled step loop (``_kernel.c``, loaded by kernel.py): its arguments, and the spikes it records.

What the kernel reads of the network and that no run changes (sizes, constants, connectivity, CSR rows,
masks) is built once per compiled network (:class:`Static`). Per run only the state is allocated: one flat
buffer per kind (u, v, refractory ends, input rings, spikes), with each population's pointer an offset into
it, so that a run costs little besides the loop itself, also when a batch runs in many blocks (split.py).
"""

from __future__ import annotations

import ctypes

import numpy as np

from rankorder.backends.numpy import kernel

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


def run(compiled, steps, rasters, trials, learn, biases, record_weights, views=False):
    """``CompiledNumpy._simulate`` on the C loop: ({population or input: (n, 3) spikes}, weight history).

    ``views``: the spike arrays are views of one buffer of this run (not contiguous), to be copied once."""
    st = compiled._c_static
    if st is None:
        st = compiled._c_static = Static(compiled.network, compiled._projs)
    lib, projs, pops, inputs = kernel.load(), compiled._projs, compiled.network.populations, compiled.network.inputs
    a = st.ptr
    u = np.zeros(max(1, trials * int(st.state_off[-1])))
    v = np.zeros_like(u)
    ref_end = np.full(max(1, trials * int(st.ref_off[-1])), -1, dtype=np.int64)
    ring = np.zeros(max(1, trials * int(st.ring_off[-1])))
    pending = np.zeros(max(1, int(st.pending_off[-1])), dtype=np.uint8)
    spk = np.zeros(max(1, trials * st.neurons), dtype=np.uint8)
    pu, pv, pre_end, pring, pspk = [(kernel.addr(buf) + buf.itemsize * trials * off[:-1]).astype(np.uintp)
                                    for buf, off in ((u, st.state_off), (v, st.state_off), (ref_end, st.ref_off),
                                                     (ring, st.ring_off), (spk, st.spk_off))]
    ppend = (kernel.addr(pending) + st.pending_off[:-1]).astype(np.uintp)
    # a bias shared by every trial is passed once (run_biases broadcasts it: stride 0 over trials)
    shared = kernel.u8([biases[p.name].strides[0] == 0 for p in pops] or [0])
    bias = [kernel.f64(biases[p.name][0] if sh else biases[p.name]) for p, sh in zip(pops, shared)]
    raster = [np.ascontiguousarray(rasters[i.name]).view(np.uint8) for i in inputs]
    on = [p.plasticity is not None and learn[p.spec.name] for p in projs]
    xs = [np.zeros(p.spec.shape[0]) if o else None for p, o in zip(projs, on)]
    ys = [np.zeros(p.spec.shape[1]) if o else None for p, o in zip(projs, on)]
    small = {"stable": np.zeros(max(1, st.n_pops), dtype=np.uint8), "rest": np.zeros(max(1, st.n_pops), dtype=np.uint8),
             "fired": np.zeros(max(1, st.n_in + st.n_pops), dtype=np.uint8),
             "x_live": np.zeros(max(1, st.n_proj), dtype=np.uint8), "y_live": np.zeros(max(1, st.n_proj), dtype=np.uint8),
             "clean": kernel.u8([p.clean for p in projs] or [0]), "learn": kernel.u8(on or [0]),
             "tmp": np.zeros(st.max_post), "n_out": np.zeros(1, dtype=np.int64)}
    lists = {"bias": kernel.ptrs(bias or [None]), "u": pu, "v": pv, "ref_end": pre_end, "ring": pring, "pending": ppend,
             "raster": kernel.ptrs(raster or [None]), "spk": pspk, "W": kernel.ptrs([p.w for p in projs] or [None]),
             "x": kernel.ptrs(xs or [None]), "y": kernel.ptrs(ys or [None]), "shared": shared}
    b = {k: P(kernel.addr(x)) for k, x in (small | lists).items()}
    out = np.empty((2 * trials * st.neurons + (1 << 16), 4), dtype=np.int64)  # grows (doubling) when a step might not fit
    history = {p.spec.name: np.empty((steps,) + p.spec.shape) for p in projs
               if p.plasticity is not None} if record_weights else None
    k = 0
    while k < steps:
        k_end = k + 1 if record_weights else steps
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
            P(kernel.addr(out)), b["n_out"], I64(len(out)))
        if done < 0:
            raise MemoryError("the reference's compiled loop could not allocate its work buffer")
        if done < k_end:  # the spike buffer is full: grow it and go on from the step it stopped at
            out = np.concatenate([out, np.empty_like(out)])
        k = done
        if history is not None and done == k_end:
            for p in projs:
                if p.plasticity is not None:
                    history[p.spec.name][k - 1] = p.w
    for p, c in zip(projs, small["clean"]):
        p.clean = bool(c)
    rec = out[: int(small["n_out"][0])]
    order = np.argsort(rec[:, 0] * trials + rec[:, 1], kind="stable")
    rec = rec[order]
    bounds = np.searchsorted(rec[:, 0], np.arange(st.n_pops + st.n_in + 1))
    names = [p.name for p in pops] + [inp.name for inp in inputs]
    own = (lambda a: a) if views else np.ascontiguousarray
    return {name: own(rec[bounds[i]:bounds[i + 1], 1:]) for i, name in enumerate(names)}, history
