"""The compiled step loop's arguments (``_kernel.c``'s ``ro_run``, by the names kernel_signature.py declares).

What the kernel reads of the network and that no run changes (sizes, constants, connectivity, CSR rows,
masks) is built once per compiled network (:class:`Static`), with the layout of everything a block needs:
a block's state (u, v, refractory ends, input rings, spikes) is one buffer from the workspace
(workspace.py), each population's pointer an offset into it, and what the kernel writes besides (flags,
counts, the row sum) one zeroed buffer on cache lines of its own, so that a block costs little besides the
loop itself (:class:`BlockState`), also when a batch runs in many blocks (parallel_trials.py).
"""

from __future__ import annotations

import math

import numpy as np

from rankorder.backends.numpy import kernel

#: a cache line: what the kernel writes as it runs sits on lines of its own (cache_line_layout)
CACHE_LINE = 64


def cache_line_layout(specs: dict) -> tuple[dict[str, tuple[int, tuple, np.dtype]], int]:
    """``{name: (shape, dtype)}`` laid out one after the other, each starting on a cache line of its own:
    ``({name: (byte offset, shape, dtype)}, bytes)``. What the kernel writes as it runs is laid out so, so that
    blocks running at the same time on other cores never write to one cache line (which makes each core wait
    for the other's)."""
    out, at = {}, 0
    for k, (shape, dt) in specs.items():
        out[k] = (at, shape, np.dtype(dt))
        at += -(-math.prod(shape) * np.dtype(dt).itemsize // CACHE_LINE) * CACHE_LINE
    return out, at


def carve(buf: np.ndarray, start: int, entry) -> np.ndarray:
    """The array ``entry`` = (byte offset, shape, dtype) of a :func:`cache_line_layout`, laid out in ``buf`` from
    its byte ``start``."""
    at, shape, dt = entry
    at += start
    return buf[at:at + math.prod(shape) * dt.itemsize].view(dt).reshape(shape)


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
        self._plastic = [i for i, p in enumerate(projs) if p.plasticity is not None]
        # a block's state buffer, per trial: u, v (float64), refractory ends (int64), rings (float64), then the
        # spikes (uint8); each kind's pointer table is a slice of one table of byte offsets per trial
        per_trial, entries, self.table_at = 0, [], {}
        for name, itemsize, off in (("u", 8, self.state_off), ("v", 8, self.state_off), ("ref_end", 8, self.ref_off),
                                    ("ring", 8, self.ring_off), ("spk", 1, self.spk_off)):
            self.table_at[name] = 8 * len(entries)  # the byte offset of its slice in the table
            entries.extend(per_trial + itemsize * off[:-1])
            per_trial += itemsize * int(off[-1])
        self.state_bytes_per_trial, self.state_table = per_trial, kernel.i64(entries or [0])
        n_pops, n_proj, n_in, u8, uintp = (max(1, self.n_pops),), (max(1, self.n_proj),), (max(1, self.n_in),), \
            np.uint8, np.uintp
        # a block's buffer, but its counts (their size depends on the trials), which come after: what the kernel
        # writes as it runs, then its pointer tables and the rest it reads
        self.block, self.block_bytes = cache_line_layout({
            "stable": (n_pops, u8), "rest": (n_pops, u8), "fired": ((max(1, self.n_in + self.n_pops),), u8),
            "x_live": (n_proj, u8), "y_live": (n_proj, u8), "clean": (n_proj, u8),
            "tmp": ((self.max_post,), np.float64), "n_out": ((1,), np.int64),
            "pending": ((max(1, int(self.pending_off[-1])),), u8),
            "state_table": (self.state_table.shape, uintp), "pending_table": (n_pops, uintp),
            "bias_shared": (n_pops, u8), "bias": (n_pops, uintp), "raster": (n_in, uintp),
            "learn": (n_proj, u8), "x": (n_proj, uintp), "y": (n_proj, uintp)})
        self.pending_table = self.block["pending"][0] + self.pending_off[:-1]
        #: what the kernel is passed of a block's buffer: each argument's byte offset in it
        self.block_args = {k: at for k, (at, _, _) in self.block.items()
                           if k not in ("pending", "state_table", "pending_table")}
        self.block_args |= {k: self.block["state_table"][0] + at for k, at in self.table_at.items()}
        self.block_args["pending"] = self.block["pending_table"][0]

    def weight_ptrs(self, projs) -> np.ndarray:
        """The projections' weight pointers, made again only when a weight array is replaced (set_weights, which
        replaces only plastic ones)."""
        ws = self._weights[0]
        if ws is None or any(ws[i] is not projs[i].w for i in self._plastic):
            ws = [p.w for p in projs]
            self._weights = ws, kernel.ptrs(ws or [None])
        return self._weights[1]


class Block:
    """A block's arguments: its state buffer, taken from the workspace (the kernel's first call sets it: 0,
    refractory ends -1), and one zeroed buffer on cache lines of its own (:attr:`Static.block`) with what the
    kernel writes besides (flags, ``counts``, the row sum), its pointer tables, and its inputs: each input's
    raster, each population's bias (passed once when every trial shares it: run_biases broadcasts it, stride
    0 over trials), and the STDP traces of the projections that learn (a learning run: one trial). The
    arrays that the tables point into are kept alive here until the kernel is done."""

    def __init__(self, static: Static, work, projs, learn, trials: int, pops, inputs, rasters, biases):
        self.work = work
        self.state = work.take(max(1, trials * static.state_bytes_per_trial), np.uint8)
        counts = ((static.n_pops + static.n_in, trials), np.dtype(np.int64))
        self.buf = buf = np.zeros(static.block_bytes + math.prod(counts[0]) * 8 + 2 * CACHE_LINE, dtype=np.uint8)
        first = kernel.addr(buf)
        start = -first % CACHE_LINE
        base, block = first + start, static.block
        carve(buf, start, block["state_table"])[:] = kernel.addr(self.state) + trials * static.state_table
        carve(buf, start, block["pending_table"])[:] = base + static.pending_table
        self.counts = carve(buf, start, (static.block_bytes,) + counts)
        self.n_out = carve(buf, start, block["n_out"])
        self.clean = carve(buf, start, block["clean"])
        self.clean[:len(projs)] = [p.clean for p in projs]
        shared = [biases[p.name].strides[0] == 0 for p in pops]
        carve(buf, start, block["bias_shared"])[:len(pops)] = shared
        self.arrays = [kernel.f64(biases[p.name][0] if sh else biases[p.name]) for p, sh in zip(pops, shared)]
        carve(buf, start, block["bias"])[:len(pops)] = [kernel.addr(a) for a in self.arrays]
        rasters = [np.ascontiguousarray(rasters[i.name]).view(np.uint8) for i in inputs]
        carve(buf, start, block["raster"])[:len(inputs)] = [kernel.addr(a) for a in rasters]
        self.arrays += rasters
        learning = [p.plasticity is not None and learn[p.spec.name] for p in projs]
        if any(learning):
            carve(buf, start, block["learn"])[:len(projs)] = learning
            for name, axis in (("x", 0), ("y", 1)):
                traces = [np.zeros(p.spec.shape[axis]) if on else None for p, on in zip(projs, learning)]
                carve(buf, start, block[name])[:len(projs)] = [kernel.addr(t) for t in traces]
                self.arrays += traces
        self.args = {k: base + at for k, at in static.block_args.items()} | {"counts": base + static.block_bytes}

    def give_back(self) -> None:
        self.work.give(self.state)
