"""A batched run's trials split into blocks that run at the same time (the compile setting ``threads``).

Trials of one run are independent copies of the network sharing its weights
(docs/semantics.md), and a run with several trials never learns, so each
block of trials is a run of its own: the same step loop on the same weights,
with its own state. The C loop is called on each block from a pool of
threads (the kernel is reentrant and ctypes releases the GIL for the call);
the NumPy loop, which holds the GIL between its array operations, runs its
blocks in forked worker processes (threads where ``fork`` does not exist).

The result is one thread's, bit for bit: a trial's operations and their
order do not depend on the other trials. What does depend on them is only
which work is skipped (a population at a fixed point, a projection with no
spike), now decided per block, and a skip never changes a value. The
blocks' spikes, ``(trial, step, neuron)`` sorted, are concatenated in block
order with their trials offset, which is that same order over all trials.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ThreadPoolExecutor

import numpy as np

#: blocks per thread: more blocks than threads, so that one slow block (trials of one busy class) does not
#: leave the other threads idle
BLOCKS_PER_THREAD = 4

_job = None  # the run a forked worker computes blocks of (inherited at fork)


def blocks(trials: int, threads: int) -> list[tuple[int, int]]:
    """Contiguous ``[lo, hi)`` blocks of trials, as equal as can be, at most BLOCKS_PER_THREAD per thread."""
    n = min(trials, threads * BLOCKS_PER_THREAD)
    edges = [trials * i // n for i in range(n + 1)]
    return list(zip(edges[:-1], edges[1:]))


def _block(job, lo: int, hi: int) -> dict[str, np.ndarray]:
    compiled, steps, rasters, learn, biases = job
    spikes, _ = compiled._simulate_block(steps, {k: r[lo:hi] for k, r in rasters.items()}, hi - lo, learn,
                                         {k: b[lo:hi] for k, b in biases.items()}, False)
    return spikes


def _forked_block(span: tuple[int, int]) -> dict[str, np.ndarray]:
    return _block(_job, *span)


def run_blocks(compiled, steps, rasters, trials, learn, biases, record_weights):
    """``compiled._simulate`` of a run with several trials and no learning, on ``compiled.threads`` threads."""
    global _job
    spans = blocks(trials, compiled.threads)
    job = (compiled, steps, rasters, learn, biases)
    workers = min(compiled.threads, len(spans))
    if compiled.engine == "numpy" and "fork" in multiprocessing.get_all_start_methods():
        _job = job
        try:
            with multiprocessing.get_context("fork").Pool(workers) as pool:
                parts = pool.map(_forked_block, spans, chunksize=1)
        finally:
            _job = None
    else:
        with ThreadPoolExecutor(workers) as pool:
            parts = list(pool.map(lambda span: _block(job, *span), spans))
    spikes = {}
    for name in parts[0]:
        blocks_of_name = []
        for (lo, _), part in zip(spans, parts):
            s = part[name]
            if lo:
                s = s.copy()
                s[:, 0] += lo
            blocks_of_name.append(s)
        spikes[name] = np.concatenate(blocks_of_name)
    history = None
    if record_weights:  # no learning: every step's weights are the weights before the run
        history = {}
        for name, w in compiled.weights.items():
            h = np.empty((steps,) + w.shape)
            h[:] = w
            history[name] = h
    return spikes, history
