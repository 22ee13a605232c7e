"""A batched run's trials split into blocks that run at the same time (the compile setting ``threads``).

Trials of one run are independent copies of the network sharing its weights
(docs/semantics.md), and a run with several trials never learns, so each
block of trials is a run of its own: the same step loop on the same weights,
with its own state. The C loop runs ``BLOCKS_PER_THREAD`` blocks per thread,
and at least ``MIN_BLOCKS``, on the calling thread and a kept pool of
``threads - 1`` threads (the kernel is reentrant and ctypes releases the GIL
for the call); on one thread too,
since a block's state stays in the CPU's caches from step to step where all
trials' would not (``one_block`` against ``threads_1`` in
benchmarks/results/reference_batch.json). The
NumPy loop holds the GIL between its array operations, so threads do not
speed it up, and its cost per step hardly depends on a block's size, so
blocks do not either: with ``threads`` > 1 a batch of at least ``FORK_WORK``
neuron-steps runs one block per thread, one in this process and each other
in a forked child process that sends its spikes back through a pipe; a
smaller batch, or one where ``fork`` does not exist, runs as one block.

The result is that of all trials in one block, bit for bit: a trial's
operations and their order do not depend on the other trials. What does depend on them is only
which work is skipped (a population at a fixed point, a projection with no
spike), now decided per block, and a skip never changes a value. The
spikes of all blocks are put in ``(trial, step, neuron)`` order over all
trials: the C loop's records are written once into the run's arrays, each
trial's rows after those of the trials before it (``c_loop.SpikeArrays``, a
block at a time on each thread: the pool's threads go from their blocks to
these without waiting to be woken again); the NumPy loop's blocks, already in
that order, are concatenated in block order with their trials offset.
"""

from __future__ import annotations

import os
import pickle
import signal
import threading
from concurrent.futures import ThreadPoolExecutor, wait

import numpy as np

from rankorder.backends.numpy import c_loop

#: the C loop: blocks per thread, and at least ``MIN_BLOCKS`` blocks (on one thread too, since a block's state
#: stays in the CPU's caches from step to step where all trials' would not): one and two threads run the same
#: four blocks. More blocks than threads, so that one slow block (trials of one busy class) does not leave the
#: other threads idle; not many more, since each block has its own set-up.
BLOCKS_PER_THREAD = 2
MIN_BLOCKS = 4
#: NumPy loop: the neuron-steps (trials x steps x neurons) from which a batch is split across processes; below,
#: forking and sending spikes back cost more than they save (about a second of the loop)
FORK_WORK = 200_000_000


def c_blocks(threads: int) -> int:
    """How many blocks the C loop splits a batch into on ``threads`` threads."""
    return max(MIN_BLOCKS, BLOCKS_PER_THREAD * threads)


def blocks(trials: int, n: int) -> list[tuple[int, int]]:
    """``n`` (at most ``trials``) contiguous ``[lo, hi)`` blocks of trials, as equal as can be."""
    n = min(trials, n)
    edges = [trials * i // n for i in range(n + 1)]
    return list(zip(edges[:-1], edges[1:]))


def _slices(job, lo: int, hi: int):
    """The arguments of a run of the trials ``[lo, hi)`` alone."""
    compiled, steps, rasters, learn, biases = job
    return (steps, {k: r[lo:hi] for k, r in rasters.items()}, hi - lo, learn,
            {k: b[lo:hi] for k, b in biases.items()}, False)


def _block(job, lo: int, hi: int) -> dict[str, np.ndarray]:
    """A block's spikes on the NumPy loop, their trials already numbered among all trials."""
    spikes, _ = job[0]._simulate_block(*_slices(job, lo, hi))
    if lo:
        for s in spikes.values():
            s[:, 0] += lo
    return spikes


def _gather(parts: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """Each population's blocks, in block order, in one array."""
    return {name: np.concatenate([p[name] for p in parts]) for name in parts[0]}


def _in_children(job, spans: list[tuple[int, int]]) -> list[dict[str, np.ndarray]]:
    """The first span here, each other one in a forked child that pickles its spikes into a pipe."""
    children = []
    try:
        for span in spans[1:]:
            read_end, write_end = os.pipe()
            pid = os.fork()
            if pid == 0:  # the child: compute, send, and leave without running any of the parent's exit code
                os.close(read_end)
                try:
                    data = pickle.dumps((True, _block(job, *span)), protocol=pickle.HIGHEST_PROTOCOL)
                except BaseException as e:  # noqa: BLE001 - any failure is the parent's to raise
                    data = pickle.dumps((False, f"{type(e).__name__}: {e}"))
                try:
                    with os.fdopen(write_end, "wb") as f:
                        f.write(data)
                finally:
                    os._exit(0)
            os.close(write_end)
            children.append((pid, read_end))
        parts = [_block(job, *spans[0])]
        while children:
            pid, read_end = children.pop(0)
            with os.fdopen(read_end, "rb") as f:
                data = f.read()
            os.waitpid(pid, 0)
            ok, value = pickle.loads(data) if data else (False, "the worker process died")
            if not ok:
                raise RuntimeError(f"backend 'numpy': a block of trials failed in its worker process: {value}")
            parts.append(value)
        return parts
    finally:
        for pid, read_end in children:  # after a failure: no child is left behind
            os.close(read_end)
            try:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
            except OSError:
                pass


def _pool(compiled) -> ThreadPoolExecutor:
    """The compiled network's pool of ``threads - 1`` threads, kept from run to run (starting threads for every
    run costs about a millisecond)."""
    threads, pool = compiled._c_pool or (None, None)
    if threads != compiled.threads:
        if pool is not None:
            pool.shutdown(wait=False)
        pool = ThreadPoolExecutor(compiled.threads - 1, thread_name_prefix="rankorder-numpy")
        compiled._c_pool = (compiled.threads, pool)
    return pool


def _in_threads(compiled, first, items, then):
    """``results = [first(x) for x in items]``, then ``filler = then(results)``, then ``filler.fill(job)`` for
    each of ``filler.jobs``; returns ``filler``. On the calling thread and ``threads - 1`` of the pool's, each
    taking the next item when done with one (the caller works too, rather than wait: waking an idle core costs
    time). The pool's threads stay on from the first phase to the second, at a barrier whose last thread to
    arrive runs ``then``, so that each is woken once per run."""
    n = min(compiled.threads, len(items))
    results, lock, phase = [None] * len(items), threading.Lock(), {"todo": iter(range(len(items)))}

    def next_item():
        with lock:
            return next(phase["todo"], None)

    def second_phase():
        phase["filler"] = then(results)
        phase["todo"] = iter(range(len(phase["filler"].jobs)))

    barrier = threading.Barrier(n, action=second_phase)

    def work():
        try:
            while (i := next_item()) is not None:
                results[i] = first(items[i])
        except BaseException:
            barrier.abort()  # the others leave the barrier (BrokenBarrierError) rather than wait for this one
            raise
        barrier.wait()
        while (i := next_item()) is not None:
            phase["filler"].fill(phase["filler"].jobs[i])

    helpers = [_pool(compiled).submit(work) for _ in range(n - 1)]
    try:
        work()
    except threading.BrokenBarrierError:
        wait(helpers)
        for h in helpers:
            h.result()  # the failure that broke the barrier, where it happened
        raise
    finally:
        wait(helpers)  # none is left running on the network, also when this thread's item failed
    for h in helpers:
        h.result()  # an item that failed in a pool thread raises here
    return phase["filler"]


def run_blocks(compiled, steps, rasters, trials, learn, biases, record_weights):
    """``compiled._simulate`` of a run with several trials and no learning, on ``compiled.threads`` threads."""
    job = (compiled, steps, rasters, learn, biases)
    if compiled.engine == "c":
        spans = blocks(trials, c_blocks(compiled.threads))
        record = lambda span: (span[0], c_loop.record(compiled, *_slices(job, *span))[0])  # noqa: E731
        if compiled.threads == 1:
            spikes = c_loop.spikes(compiled, [record(span) for span in spans])
        else:
            arrays = _in_threads(compiled, record, spans, lambda recorded: c_loop.SpikeArrays(compiled, recorded))
            spikes = arrays.done()
    elif hasattr(os, "fork") and trials * steps * sum(p.size for p in compiled.network.populations) >= FORK_WORK:
        spikes = _gather(_in_children(job, blocks(trials, compiled.threads)))
    else:
        spikes = _block(job, 0, trials)
    history = None
    if record_weights:  # no learning: every step's weights are the weights before the run
        history = {}
        for name, w in compiled.weights.items():
            h = np.empty((steps,) + w.shape)
            h[:] = w
            history[name] = h
    return spikes, history
