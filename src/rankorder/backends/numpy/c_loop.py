"""One run of the compiled step loop (``_kernel.c``, loaded by kernel.py) on a block of trials, and the spikes
it records.

Its arguments are built by c_arguments.py: what no run changes once per compiled network, a block's state
and the rest per block. The state buffer and the spike records are taken from the compiled network's
workspace (workspace.py) and given back; the spike arrays returned are slices of one array lent from it,
which comes back when the caller has dropped them all.
"""

from __future__ import annotations

import numpy as np

from rankorder.backends.numpy import kernel
from rankorder.backends.numpy.c_arguments import Block, Static
from rankorder.errors import RankorderError

#: the kernel records a spike as four 32-bit integers (source, trial, step, neuron)
I32_MAX = 2**31 - 1


class Recorded:
    """A block's spikes as the kernel wrote them: ``chunks`` of (source, trial, step, neuron) int32 records in
    step order, with how many of each are written, and ``counts[source, trial]``; sources are the populations,
    then the inputs."""

    def __init__(self, chunks, counts):
        self.chunks, self.counts = chunks, counts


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
    block = Block(static, work, projs, learn, trials, net.populations, net.inputs, rasters, biases)
    args = static.args | block.args | {"W": kernel.addr(static.weight_ptrs(projs)), "trials": trials, "steps": steps}
    chunks = RecordChunks(work, 2 * trials * static.neurons + (1 << 16))
    history = weight_history(projs, steps, record_weights)
    k = 0
    while k < steps:
        k_end = k + 1 if record_weights else steps
        block.n_out[0] = chunks.count
        done = lib.ro_run(k_start=k, k_end=k_end, out=kernel.addr(chunks.last), cap=len(chunks.last), **args)
        if done < 0:
            raise MemoryError("the reference's compiled loop could not allocate its work buffer")
        chunks.written(int(block.n_out[0]))
        if done < k_end:  # this chunk is full: go on from the step it stopped at in a new one
            chunks.grow()
        k = done
        if history is not None and done == k_end:
            keep_weights(history, projs, k - 1)
    for p, c in zip(projs, block.clean.tolist()):
        p.clean = bool(c)
    block.give_back()
    return Recorded(chunks.filled(), block.counts), history


class SpikeArrays:
    """A run's ``{population or input: (n, 3) spikes}`` from its blocks' records, ``blocks`` being
    ``[(first trial, Recorded)]`` in trial order: each source's rows sorted by (trial, step, neuron), written
    once, straight from the records (:meth:`fill`, one job per block: parallel_trials.py runs them on its
    threads, since ctypes releases the GIL). The counts give each trial's first row in its source's array.

    The arrays are slices of one array lent by the workspace: its memory comes back when the caller has
    dropped every one of them (and every view of them)."""

    def __init__(self, compiled, blocks):
        net, self.work, self.blocks = compiled.network, compiled._c_work, blocks
        names = [p.name for p in net.populations] + [i.name for i in net.inputs]
        counts = np.concatenate([r.counts for _, r in blocks], axis=1)  # (sources, trials)
        ends = np.cumsum(counts, axis=1)
        starts = ends - counts  # per source and trial: the row of its array its first spike goes to
        first = np.concatenate([[0], np.cumsum(ends[:, -1] if ends.shape[1] else np.zeros(len(names), np.int64))])
        rows = self.work.lend((int(first[-1]), 3), np.int64)
        self.out = {name: rows[first[i]:first[i + 1]] for i, name in enumerate(names)}
        self.dst = (kernel.addr(rows) + rows.itemsize * 3 * first[:-1]).astype(np.uintp)
        self.jobs, at = [], 0
        for lo, r in blocks:
            t = r.counts.shape[1]
            self.jobs.append(((lo, r), np.ascontiguousarray(starts[:, at:at + t])))
            at += t

    def fill(self, job) -> None:
        """Write one block's records into their rows."""
        (lo, r), cursor = job
        lib = kernel.load()
        for chunk, n in r.chunks:
            lib.ro_scatter(rec=kernel.addr(chunk), n=n, trials=r.counts.shape[1], lo=lo, dst=kernel.addr(self.dst),
                           cursor=kernel.addr(cursor))

    def done(self) -> dict[str, np.ndarray]:
        """The arrays, once every job is done; the records go back to the workspace."""
        self.work.give(*(c for _, r in self.blocks for c, _ in r.chunks))
        self.work.end_run()
        return self.out


def spikes(compiled, blocks) -> dict[str, np.ndarray]:
    """:class:`SpikeArrays` of ``blocks``, filled in turn."""
    arrays = SpikeArrays(compiled, blocks)
    for job in arrays.jobs:
        arrays.fill(job)
    return arrays.done()


def run(compiled, steps, rasters, trials, learn, biases, record_weights):
    """``CompiledNumpy._simulate`` on the C loop: ({population or input: (n, 3) spikes}, weight history)."""
    recorded, history = record(compiled, steps, rasters, trials, learn, biases, record_weights)
    return spikes(compiled, [(0, recorded)]), history
