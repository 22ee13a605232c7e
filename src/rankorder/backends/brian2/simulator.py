"""Brian2 backend: every construct of docs/semantics.md written as custom Brian2 code.

No Brian2 neuron model or integration method is used. All inputs and LIF
populations are one NeuronGroup of plain variables, updated by a
``run_regularly`` block in the ``groups`` slot in exactly the order of
docs/semantics.md; its per-neuron parameters come from the model through the
one table ``mapping.MAPPING``. Projections are merged into one Synapses object
per (delay, STDP rule or static). docs/backends.md explains every choice.

Time layout. Trials of a run are laid out back to back in simulated time; a
per-trial step counter ``kk = (timestep + koff) % L`` (``L`` = steps per
trial) clears every state variable at ``kk == 0``, so each trial starts from
rest. A projection with delay ``d`` adds, in the step its pre spike happens,
``sign * w`` into slot ``b<d>`` of its post neuron's delay line; the line
shifts by one slot per step and slot 1 is the next step's ``a_in``. Only a
population's own depth (its longest incoming delay) is shifted. Weights
are therefore read when the spike is sent, as the semantics require (Brian2's
own synaptic delays read them on arrival), and every piece of state is an
ordinary variable, so a run can be cut into chunks.

Runs. Inputs are TimedArrays of ``chunk_steps`` rows, refilled for every
chunk of a run. ``numpy`` and ``cython`` build one Brian2 Network at compile
time and run it chunk after chunk. ``cpp_standalone`` builds one binary that
simulates up to one chunk per execution (it stops after the run's last
step), cached per network structure in the project's ``.cache/brian2``. The
binary runs as one process for the life of the compiled network (loop.py):
its synapses are created once, and each execution (a chunk of a run) is a
command on its stdin carrying Brian2's run-time arguments (``name=file``:
inputs, biases, learning switches, and the weights only when the process
does not hold them already); the weights and the neurons' state stay in its
memory from one execution to the next.

Modules: ``mapping`` (the parameter table and the code generated from it),
``layout`` (where neurons and synapses live), ``build`` (the Brian2 objects),
``runtime`` and ``standalone`` (the two ways of running them), ``loop`` (the
standalone binary's loop over executions), this one
(the compiled network and the backend).
"""


from __future__ import annotations

import time

import numpy as np

from rankorder import cache
from rankorder.backends.base import HeldWeights
from rankorder.backends.brian2.build import Build
from rankorder.backends.brian2.declared import DECLARATION
from rankorder.backends.brian2.layout import Layout, segments
from rankorder.backends.brian2.runtime import RuntimeRuns
from rankorder.backends.brian2.standalone import StandaloneRuns, cache_root
from rankorder.errors import RankorderError
from rankorder.model import Network


class CompiledBrian2(RuntimeRuns, StandaloneRuns, HeldWeights):
    """One Brian2 build of a network, reused by every run."""

    backend = "brian2"

    def __init__(self, network: Network, target: str, cache_dir=None, chunk_steps: int | None = None):
        import brian2 as b2

        self.network = network
        self.target = target
        self.settings = {"target": target}
        self._b2 = b2
        self._layout = Layout(network)
        self._plastic = [p for p in network.projections if p.plasticity is not None]
        self._w = {p.name: np.array(p.weights, dtype=float) for p in self._plastic}
        self._w_version = 0  # counts the changes of self._w (cpp_standalone sends the weights only when changed)
        self.timings: dict[str, float] = {}
        # the setting is the user's choice; rankorder's own cache folder only if its parents are safe
        self._cache = cache_root(cache_dir) / "brian2" if cache_dir else cache.private("brian2")
        self._chunk = int(chunk_steps or 65536)
        self._bins: dict[bool, Binary] = {}
        t0 = time.perf_counter()
        b2.prefs.logging.file_log = False
        b2.prefs.logging.delete_log_on_exit = True
        b2.prefs.codegen.cpp.extra_compile_args_gcc = ["-w", "-O2", "-std=c++11"]  # no -ffast-math: IEEE order
        if target == "cpp_standalone":
            self._binary(history=False)
        else:
            b2.prefs.codegen.runtime.cython.cache_dir = str(self._cache / "cython")
            b2.prefs.codegen.runtime.cython.multiprocess_safe = True
            b2.set_device("runtime")
            b2.prefs.codegen.target = target
            self._build = Build(b2, network, self._layout, self._chunk)
            self._build.network.run(0 * b2.second, namespace={})  # generate (cython: compile) the code now
        self.timings["compile_s"] = time.perf_counter() - t0

    def _plastic_weights(self) -> dict[tuple, np.ndarray]:
        """Per plastic Synapses object: the weight of every synapse, in creation order."""
        out = {}
        for key, projs in self._layout.groups.items():
            if key[1]:
                parts = [self._w[pr.name][self._layout.where[pr.name][2:]] for pr in projs]  # [(ii, jj)]
                out[key] = np.concatenate(parts)
        return out

    def _learning_switches(self, learn: dict[str, bool]) -> dict[tuple, np.ndarray]:
        """Per plastic Synapses object: the run's learning switch of every synapse, in creation order."""
        out = {}
        for key, projs in self._layout.groups.items():
            if key[1]:
                out[key] = np.concatenate([np.full(len(self._layout.where[pr.name][2]), bool(learn[pr.name]))
                                           for pr in projs])
        return out

    def set_weights(self, weights) -> None:
        super().set_weights(weights)
        self._w_version += 1  # a standalone process holding the earlier weights is sent these

    def _store_weights(self, key, w: np.ndarray) -> None:
        for pr in self._layout.groups[key]:
            _, start, ii, jj = self._layout.where[pr.name]
            self._w[pr.name][ii, jj] = w[start:start + len(ii)]

    # a run ---------------------------------------------------------------------------------------------
    def _simulate(self, steps, rasters, trials, learn, biases, record_weights):
        net = self.network
        lay = self._layout
        t0 = time.perf_counter()
        spikes = []
        history = {p.name: [] for p in self._plastic} if record_weights else None
        for lo, hi in segments(biases, trials):
            stim = np.zeros(((hi - lo) * steps, max(lay.n_in, 1)))
            for inp in net.inputs:
                o = lay.offset[inp.name]
                stim[:, o:o + inp.size] = rasters[inp.name][lo:hi].reshape(-1, inp.size)
            bias_all = np.zeros(lay.n)
            for p in net.populations:
                bias_all[lay.offset[p.name]:lay.offset[p.name] + p.size] = biases[p.name][lo]
            run = self._run_standalone if self.target == "cpp_standalone" else self._run_runtime
            gstep, idx = run(steps, stim, bias_all, learn, history)
            spikes.append((lo * steps + gstep, idx))
        self.timings["last_run_s"] = time.perf_counter() - t0
        gstep = np.concatenate([a for a, _ in spikes])
        idx = np.concatenate([b for _, b in spikes])
        out = {}
        for p in net.populations:
            o = lay.offset[p.name]
            sel = (idx >= o) & (idx < o + p.size)
            s = np.stack([gstep[sel] // steps, gstep[sel] % steps, idx[sel] - o], axis=1).astype(np.int64)
            out[p.name] = s[np.lexsort((s[:, 2], s[:, 1], s[:, 0]))]
        hist = None
        if history is not None:
            hist = {name: np.concatenate(h) for name, h in history.items()}
        return out, hist

    def _append_history(self, history, rows: dict) -> None:
        for key, r in rows.items():
            for pr in self._layout.groups[key]:
                _, start, ii, jj = self._layout.where[pr.name]
                w = np.zeros((r.shape[0],) + self._w[pr.name].shape)
                w[:, ii, jj] = r[:, start:start + len(ii)]
                history[pr.name].append(w)


class Brian2Backend:
    name = "brian2"
    declaration = DECLARATION

    def compile(self, network: Network, **settings) -> CompiledBrian2:
        s = DECLARATION.check(settings)
        chunk = s["chunk_steps"]
        if chunk is not None and chunk < 1:
            raise RankorderError(f"backend 'brian2': chunk_steps must be a positive integer, got {chunk!r}")
        return CompiledBrian2(network, s["target"], s["cache_dir"], chunk)


BACKEND = Brian2Backend()
