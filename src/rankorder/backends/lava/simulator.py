"""The ``lava`` backend: the network as a graph of lava-nc 0.10's stock processes on Loihi2SimCfg.

``graph='stock'`` (the default) builds only stock processes (``graph.py``,
the same builder a Loihi 2 bundle's loader uses); ``graph='cpu-custom'``
selects the earlier graph of custom Python-only processes (``custom.py``),
which runs on CPU only and never on a chip.

One graph per (copies, learning projections): a learning run uses one copy
with ``LearningDense`` where learning is on; a test run with T trials runs in
batches of ``min(T, max_batch)`` parallel copies with the current weights as
static ``Dense``. The graphs share the weights, which the host holds between
runs and moves with ``Var.get``/``Var.set`` when they changed.
"""

from __future__ import annotations

import weakref
from typing import Mapping

import numpy as np

from rankorder.backends.base import Compiled, checked_weights, spikes_from_raster
from rankorder.backends.lava import spec as S
from rankorder.backends.lava.declared import DECLARATION
from rankorder.errors import RankorderError
from rankorder.model import Network

MAX_BATCH = DECLARATION.setting("max_batch").default


def _dense(w) -> np.ndarray:
    return w.toarray().astype(float) if hasattr(w, "toarray") else np.array(w, float)


def _stop_all(graphs: dict) -> None:
    for g, _ in graphs.values():
        try:
            g.stop()
        except Exception:  # noqa: BLE001 - best effort at interpreter exit
            pass
    graphs.clear()


class CompiledLava(Compiled):
    backend = "lava"

    def __init__(self, network: Network, precision: str = "floating", max_batch: int = MAX_BATCH, seed: int = 0,
                 quantised=None, merge: str = "kind"):
        DECLARATION.setting("precision").check("lava", precision)
        S.check(network, precision)
        self.network = network
        self.precision = precision
        DECLARATION.setting("merge").check("lava", merge)
        self.settings = {"precision": precision, "graph": "stock", "merge": merge}
        self.merge = merge == "kind"
        self.max_batch = int(max_batch)
        self.seed = int(seed)
        if precision == "fixed":
            from rankorder.fixed_point.quantise import quantise

            self.quantised = quantised or quantise(network)
            self.spec = S.fixed_spec(network, self.quantised, self.seed, lists=False)
        else:
            self.quantised = None
            self.spec = S.float_spec(network, lists=False)
        # plastic weights, (post, pre), in Lava units; the model's view is .weights
        proj = {e["name"]: e for e in self.spec["projections"]}
        self._w = {p.name: _dense(proj[p.name]["weights"]) for p in network.plastic_projections}
        self._w_max = {p.name: proj[p.name]["learning"]["w_max"] for p in network.plastic_projections}
        self._version = {name: 0 for name in self._w}
        self._graphs: dict = {}
        self._held: dict = {}  # graph key -> {projection: weight version it holds}
        self._entries: dict = {}  # graph key -> {entry: its (post, pre) weights on the host}
        self._finalizer = weakref.finalize(self, _stop_all, self._graphs)

    # weights ----------------------------------------------------------------------------------------------
    def _to_model(self, name: str, w: np.ndarray) -> np.ndarray:
        w = np.asarray(w, float).T
        return w.copy() if self.quantised is None else self.quantised.weights_to_model(name, w)

    @property
    def weights(self) -> dict[str, np.ndarray]:
        return {name: self._to_model(name, w) for name, w in self._w.items()}

    def set_weights(self, weights: Mapping[str, np.ndarray]) -> None:
        for name, w in checked_weights(self.network, weights).items():
            self._w[name] = (w if self.quantised is None else self.quantised.weights_to_lava(name, w)).T.astype(float)
            self._version[name] += 1

    # graphs -----------------------------------------------------------------------------------------------
    def graph(self, copies: int, learning: frozenset):
        """(graph, layout) for ``copies`` copies with ``learning`` on, holding the current weights."""
        from rankorder.backends.lava import merge as M
        from rankorder.backends.lava.graph import Graph

        key = (copies, learning)
        if key not in self._graphs:
            spec = dict(self.spec, projections=[dict(e, weights=self._w[e["name"]]) if e["name"] in self._w else e
                                                for e in self.spec["projections"]])
            if self.merge:
                spec, layout, learns = M.plan(spec, learning, carried=self._w)
            else:
                (spec, layout), learns = M.identity(spec), learning
            self._graphs[key] = Graph(spec, copies=copies, learning=learns), layout
            # the host's copy of every entry that carries plastic weights
            self._entries[key] = {e["name"]: _dense(e["weights"]) for e in spec["projections"]
                                  if any(b[0] in self._w for b in layout.blocks[e["name"]])}
            self._held[key] = dict(self._version)
        (g, layout), held = self._graphs[key], self._held[key]
        stale = {layout.entry_of[n][0] for n, v in self._version.items() if held[n] != v}
        for name, (entry, r0, r1, c0, c1) in layout.entry_of.items():
            if name in self._w and entry in stale:
                self._entries[key][entry][r0:r1, c0:c1] = self._w[name]
        for entry in stale:
            g.set_weights(entry, self._entries[key][entry])
        held.update(self._version)
        return g, layout

    def processes(self) -> list:
        """The Lava processes of this network's graph (one copy, learning on every plastic projection)."""
        return self.graph(1, frozenset(self._w))[0].processes()

    def close(self) -> None:
        _stop_all(self._graphs)
        self._held.clear()
        self._entries.clear()

    def _bias(self, name: str, b: np.ndarray):
        """(trials, size) model biases -> (Lava mantissa, exponent), flattened trial-major."""
        if self.quantised is None:
            return np.asarray(b, float).reshape(-1), np.zeros(b.size, int)
        mant, exp = self.quantised.bias_to_lava(name, b)
        return mant.reshape(-1), exp.reshape(-1)

    # running ----------------------------------------------------------------------------------------------
    def _simulate(self, steps, rasters, trials, learn, biases, record_weights):
        try:
            return self._simulate_graphs(steps, rasters, trials, learn, biases, record_weights)
        except KeyboardInterrupt:  # (SIGTERM too): no runtime is waited for, every worker is killed now
            for g, _ in self._graphs.values():
                g.kill()
            self.close()
            raise

    def _simulate_graphs(self, steps, rasters, trials, learn, biases, record_weights):
        net = self.network
        on = frozenset(n for n, v in learn.items() if v)
        B = 1 if on else min(trials, self.max_batch)
        g, layout = self.graph(B, on)
        history = {n: np.broadcast_to(w, (steps,) + w.shape).copy() for n, w in self.weights.items()} \
            if record_weights else None
        probe = None
        if record_weights and on:
            def probe(k):
                for name, w in self._read(g, layout, on).items():
                    history[name][k] = self._to_model(name, w)
        out = {p.name: np.zeros((trials, steps, p.size), dtype=bool) for p in net.populations}
        for lo in range(0, trials, B):
            hi = min(lo + B, trials)
            pad = B - (hi - lo)
            idx = np.r_[np.arange(lo, hi), np.full(pad, hi - 1)].astype(int)
            stim = {}
            for i in net.inputs:
                r = rasters[i.name][idx]
                if pad:
                    r[hi - lo:] = False
                stim[i.name] = r.transpose(0, 2, 1).reshape(B * i.size, steps)
            bs = {p.name: self._bias(p.name, np.asarray(biases[p.name])[idx]) for p in net.populations}
            bs = {group: tuple(layout.join(group, {m: bs[m][j] for m, _, _ in ms}, B) for j in (0, 1))
                  for group, ms in layout.members.items()}
            rec = g.run(steps, stim, bs, weight_probe=probe)
            for group in layout.members:
                for name, block in layout.split(group, rec[group], B).items():
                    out[name][lo:hi] = block.transpose(0, 2, 1)[: hi - lo]
        for name, w in self._read(g, layout, on).items():
            self._learned(name, w, (B, on))
        return {name: spikes_from_raster(r) for name, r in out.items()}, history

    @staticmethod
    def _read(g, layout, on) -> dict[str, np.ndarray]:
        """The weights of the projections that learn in graph ``g``: projection -> (post, pre)."""
        out = {}
        for entry in {layout.entry_of[n][0] for n in on}:
            w = g.get_weights(entry)
            for name, r0, r1, c0, c1 in layout.blocks[entry]:
                out[name] = w[r0:r1, c0:c1]
        return out

    def _learned(self, name: str, w: np.ndarray, key) -> None:
        top = float(w.max(initial=0.0))
        if top > self._w_max[name] * (1 + 1e-12):
            raise RankorderError(
                f"backend 'lava': projection {name!r}: a weight reached {self._to_model(name, w).max():g}, above "
                f"w_max = {self.network.projection(name).plasticity.w_max:g}; the stock LearningDense saturates "
                f"weights at 0 (sign_mode EXCITATORY) and at the top of its 8-bit mantissa only, so this run's "
                f"learning is not the semantics' (fixed point: choose w_max at the mantissa's saturation)")
        self._w[name] = np.asarray(w, float)
        self._version[name] += 1
        self._held[key][name] = self._version[name]
        entry, r0, r1, c0, c1 = self._graphs[key][1].entry_of[name]
        self._entries[key][entry][r0:r1, c0:c1] = self._w[name]


class LavaBackend:
    name = "lava"
    declaration = DECLARATION

    def refusal(self, network: Network, precision: str = "floating", graph: str = "stock", **_) -> str | None:
        """Why this configuration cannot run ``network`` (None: it can)."""
        return S.refusal(network, precision) if graph == "stock" else None

    def compile(self, network: Network, **settings):
        s = DECLARATION.check(settings)
        graph = s.pop("graph")
        if graph == "cpu-custom":
            from rankorder.backends.lava.custom import CompiledLava as CompiledCustom

            s.pop("merge")  # one graph of custom processes
            return CompiledCustom(network, **s)
        return CompiledLava(network, **s)


BACKEND = LavaBackend()
