"""The numpy and cython targets: one Brian2 Network built at compile time, run chunk after chunk."""

from __future__ import annotations

import numpy as np


class RuntimeRuns:
    """A run on a runtime target (mixed into CompiledBrian2)."""

    def _run_runtime(self, steps, stim, bias_all, learn, history):
        b2 = self._b2
        bd = self._build
        b2.set_device("runtime")
        b2.prefs.codegen.target = self.target
        dt = self.network.dt
        total = stim.shape[0]
        g0 = int(round(float(bd.network.t_) / dt))
        bd.group.koff = (-g0) % steps
        bd.group.L = steps
        bd.group.lrn = int(any(learn.values()))
        bd.group.act = True  # every neuron updated in the run's first step
        bd.group.bias = bias_all
        on = self._learning_switches(learn)
        for key, w in self._plastic_weights().items():
            bd.syn[key].w, bd.syn[key].learn = w, on[key]
        n_before = bd.monitor.num_spikes
        monitors = []
        if history is not None:
            for key, s in bd.syn.items():
                if key[1]:
                    sm = b2.StateMonitor(s, "w", record=True, when="end", order=10**6)
                    monitors.append((key, sm))
                    bd.network.add(sm)
        C = self._chunk
        hist_rows = {key: [] for key, _ in monitors}
        for o in range(0, total, C):
            n = min(C, total - o)
            bd.stim.values[:] = 0.0
            bd.stim.values[:n] = stim[o:o + n]
            bd.group.t0 = (g0 + o) * dt * b2.second
            bd.network.run(n * dt * b2.second, namespace={})
        for key, sm in monitors:
            hist_rows[key] = np.asarray(sm.w_).T  # (steps, synapses)
            bd.network.remove(sm)
        for key, s in bd.syn.items():
            if key[1]:
                self._store_weights(key, np.asarray(s.w_))
        if history is not None:
            self._append_history(history, hist_rows)
        idx = np.asarray(bd.monitor.i[n_before:], dtype=np.int64)
        gstep = np.rint(np.asarray(bd.monitor.t_[n_before:]) / dt).astype(np.int64) - g0
        return gstep, idx
