"""The reference's compiled network: its plastic weights, its engine, and which loop runs a run.

Two engines compute docs/semantics.md, chosen by the setting ``engine``: ``c`` (the compiled step loop,
c_loop.py and ``_kernel.c``: the same operations in the same order, no fused multiply-add), ``numpy``
(numpy_loop.py), or ``auto`` (the default: ``c`` when the kernel builds, else ``numpy``). Both are held bit
for bit to the loop as first written (tests/backends) and to each other (the conformance matrix's
``numpy-engines`` row).

A run of several trials (independent, and never learning: docs/semantics.md) runs in blocks of trials, at
the same time on ``threads`` threads (parallel_trials.py): the result is that of one block, bit for bit.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from rankorder.backends.base import Compiled, checked_weights
from rankorder.backends.numpy import c_loop, kernel, numpy_loop, parallel_trials
from rankorder.backends.numpy.delivery import Projection
from rankorder.backends.numpy.workspace import Workspace
from rankorder.errors import RankorderError
from rankorder.model import Network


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
        self._projs = [Projection(p, network.dt) for p in network.projections]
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
            return parallel_trials.run_blocks(self, steps, rasters, trials, learn, biases, record_weights)
        return self._simulate_block(steps, rasters, trials, learn, biases, record_weights)

    def _simulate_block(self, steps, rasters, trials, learn, biases, record_weights):
        """One block of trials, as one run, on this network's engine."""
        if self.engine == "c":
            return c_loop.run(self, steps, rasters, trials, learn, biases, record_weights)
        return numpy_loop.simulate_block(self, steps, rasters, trials, learn, biases, record_weights)
