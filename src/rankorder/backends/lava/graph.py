"""One network as a graph of lava-nc 0.10's stock processes, and the runs on it.

Standalone (numpy and lava-nc only): the ``lava`` backend simulates this graph,
and a Loihi 2 bundle carries this file as ``lava_graph.py`` and builds the same
graph from its manifest, so what is simulated is what would be deployed.

The graph is described by a plain, JSON-able ``spec``::

    {"precision": "floating" | "fixed",
     "inputs": [{"name", "size"}],
     "populations": [{"name", "size", "process": "LIF" | "LIFReset" | "LIFRefractory", "du", "dv", "vth",
                      "bias_mant": [...], "bias_exp": [...], "reset_interval", "reset_offset", "refractory"}],
     "projections": [{"name", "pre", "post", "process": "Dense" | "DelayDense" | "LearningDense" | "Sparse" |
                      "DelaySparse", "delay", "weight_exp", "weights": [[...]] (post, pre), signed (or an
                      array, or a scipy CSR matrix),
                      "learning": None | {"dw", "x1_impulse", "x1_tau", "y1_impulse", "y1_tau", "rng_seed"}}]}

in the units of the selected process models (floating: the model's values;
fixed: Lava's integers). Processes (docs/backends.md has the full table):

- input: ``lava.proc.io.injector.Injector`` (the host sends each step's spikes);
- population: ``LIF``, ``LIFReset`` (reset_interval > 0) or ``LIFRefractory``;
- projection: ``Dense`` (delay 1), ``DelayDense`` (delay d > 1: ``delays = d - 1``), or where the spec
  says so ``lava.proc.sparse``'s ``Sparse`` / ``DelaySparse`` (static, CSR weights),
  ``LearningDense`` with a ``Loihi2FLearningRule`` and ``sign_mode=EXCITATORY``
  where learning is on (post spikes on ``s_in_bap``);
- output: ``lava.proc.io.extractor.Extractor`` per population.

``copies`` parallel copies share one graph (copy b of neuron i is index
``b * size + i``; static weights block-diagonal); learning graphs have one copy.

Runs: every run starts from rest. Between runs the host pads with silent steps
to the grid of the populations' reset intervals (LIFReset counts Lava's own
time step), then sets ``u``, ``v``, LIFRefractory's period ends, the
connections' activation buffers and the learning traces to 0 (``Var.set``);
before a pad too, so that nothing of the last run (a spike in flight, a trace)
reaches a learning connection in the pad.

Workers: Lava forks a process per process model and runtime service, and
its managers' servers. They die with the process that made them (Linux's
``PR_SET_PDEATHSIG``, so a SIGKILL of that process takes them along too) and
ignore SIGINT and SIGTERM, which a terminal or ``timeout`` sends to the whole
process group: the parent alone decides. When a run is interrupted
(``KeyboardInterrupt``, as which rankorder and the bundle's loader raise
SIGTERM) the graph kills its workers instead of waiting for a runtime that is
mid-run, and cannot run again.
"""

from __future__ import annotations

import math

import numpy as np

from rankorder.backends.lava.workers import Workers

PRECISION_TAGS = {"floating": "floating_pt", "fixed": "fixed_pt"}


class GraphError(ValueError):
    """A spec this builder cannot turn into stock processes."""


def components(spec: dict) -> list[set[str]]:
    """Connected sets of populations (a Lava runtime holds the processes connected to the one it is run on)."""
    names = [p["name"] for p in spec["populations"]] + [i["name"] for i in spec["inputs"]]
    parent = {n: n for n in names}

    def find(n):
        while parent[n] != n:
            parent[n] = parent[parent[n]]
            n = parent[n]
        return n

    for pr in spec["projections"]:
        parent[find(pr["pre"])] = find(pr["post"])
    groups: dict[str, set[str]] = {}
    for p in spec["populations"]:
        groups.setdefault(find(p["name"]), set()).add(p["name"])
    return list(groups.values())


def reset_grid(spec: dict) -> int:
    """Every run starts at a Lava time step t with (t - 1) % grid == 0 (so LIFReset's offsets hold)."""
    g = 1
    for p in spec["populations"]:
        if p["reset_interval"]:
            g = g * p["reset_interval"] // math.gcd(g, p["reset_interval"])
    return g


def _assign(var, value, started: bool) -> None:
    """A Var's value: through the runtime once it runs, else as the value it is built with."""
    value = np.asarray(value)
    if started:
        var.set(value.astype(float))
    else:
        var.init = value.astype(np.asarray(var.init).dtype) if np.ndim(var.init) else value


class _Component:
    """The processes of one connected component, their runtime and their host I/O."""

    def __init__(self, spec: dict, pops: set[str], copies: int, learning: frozenset, chunk: int):
        from lava.magma.core.learning.learning_rule import Loihi2FLearningRule
        from lava.proc.dense.process import DelayDense, Dense, LearningDense
        from lava.proc.io.extractor import Extractor
        from lava.proc.io.injector import Injector
        from lava.proc.lif.process import LIF, LIFRefractory, LIFReset
        from lava.proc.sparse.process import DelaySparse, Sparse
        from lava.utils.weightutils import SignMode
        from scipy import sparse

        fixed = spec["precision"] == "fixed"
        self.copies = copies
        self.lif, self.extract, self.inject, self.conns = {}, {}, {}, {}
        out = {}
        for p in spec["populations"]:
            if p["name"] not in pops:
                continue
            n = copies * p["size"]
            kw = dict(shape=(n,), du=p["du"], dv=p["dv"], vth=p["vth"], name=p["name"],
                      bias_mant=np.tile(np.asarray(p["bias_mant"]), copies),
                      bias_exp=np.tile(np.broadcast_to(np.asarray(p["bias_exp"]), (p["size"],)), copies))
            if p["refractory"] and p["reset_interval"]:
                raise GraphError(f"population {p['name']!r}: refractory with reset_interval has no stock process")
            if p["refractory"]:
                if fixed:
                    raise GraphError(f"population {p['name']!r}: refractory = {p['refractory']}: LIFRefractory has "
                                     f"no fixed_pt model in lava-nc 0.10")
                proc = LIFRefractory(refractory_period=p["refractory"], **kw)
            elif p["reset_interval"]:
                # run steps k start at Lava time steps t = 1 (mod grid): reset where k % n == offset
                proc = LIFReset(reset_interval=p["reset_interval"],
                                reset_offset=(p["reset_offset"] + 1) % p["reset_interval"], **kw)
            else:
                proc = LIF(**kw)
            self.lif[p["name"]] = proc
            self.extract[p["name"]] = ex = Extractor(shape=(n,), buffer_size=chunk)
            proc.s_out.connect(ex.in_port)
            out[p["name"]] = proc.s_out
        for i in spec["inputs"]:
            if any(pr["pre"] == i["name"] and pr["post"] in pops for pr in spec["projections"]):
                self.inject[i["name"]] = inj = Injector(shape=(copies * i["size"],), buffer_size=chunk)
                out[i["name"]] = inj.out_port
        for pr in spec["projections"]:
            if pr["post"] not in pops:
                continue
            dtype = np.int32 if fixed else float
            stored = pr.get("process") in ("Sparse", "DelaySparse") and pr["name"] not in learning
            w = pr["weights"]  # (post, pre)
            w = (sparse.csr_matrix(w, dtype=dtype) if stored else
                 np.asarray(w.toarray() if sparse.issparse(w) else w, dtype=dtype))
            kw = dict(weight_exp=pr["weight_exp"], num_weight_bits=8) if fixed else {}
            if pr["name"] in learning:
                if copies != 1:
                    raise GraphError("a learning graph has one copy")
                r = pr["learning"]
                rule = Loihi2FLearningRule(dw=r["dw"], x1_impulse=r["x1_impulse"], x1_tau=r["x1_tau"],
                                           y1_impulse=r["y1_impulse"], y1_tau=r["y1_tau"], t_epoch=1,
                                           rng_seed=r.get("rng_seed"))
                c = LearningDense(weights=w, learning_rule=rule, sign_mode=SignMode.EXCITATORY, name=pr["name"],
                                  **kw)
                self.lif[pr["post"]].s_out.connect(c.s_in_bap)
            elif stored:
                if copies > 1:
                    w = sparse.kron(sparse.identity(copies, dtype=w.dtype), w, format="csr")
                w.eliminate_zeros()
                if pr["delay"] == 1:
                    c = Sparse(weights=w, name=pr["name"], **kw)
                else:
                    delays = w.copy()
                    delays.data = np.full(w.nnz, pr["delay"] - 1, dtype=int)
                    c = DelaySparse(weights=w, delays=delays, max_delay=pr["delay"] - 1, name=pr["name"], **kw)
            else:
                if copies > 1:
                    w = np.kron(np.eye(copies, dtype=w.dtype), w)
                if pr["delay"] == 1:
                    c = Dense(weights=w, name=pr["name"], **kw)
                else:
                    c = DelayDense(weights=w, delays=pr["delay"] - 1, max_delay=pr["delay"] - 1, name=pr["name"],
                                   **kw)
            out[pr["pre"]].connect(c.s_in)
            c.a_out.connect(self.lif[pr["post"]].a_in)
            self.conns[pr["name"]] = c
        self.handle = next(iter(self.lif.values()))
        self.started = False
        self.workers = Workers()

    def processes(self) -> list:
        return [*self.inject.values(), *self.lif.values(), *self.conns.values(), *self.extract.values()]

    def run(self, steps: int, stim: dict[str, np.ndarray], cfg) -> dict[str, np.ndarray]:
        """stim: input -> (copies * size, steps); returns population -> (copies * size, steps) bool."""
        from lava.magma.core.run_conditions import RunSteps

        if self.workers.killed:
            raise RuntimeError("this graph's runtime was killed by an interrupt; build the graph again")
        if not self.started:
            with self.workers.forking():
                self.handle.create_runtime(run_cfg=cfg)
            self.started = True
        for name, inj in self.inject.items():
            x = stim.get(name)
            for k in range(steps):
                inj.send(np.zeros(inj.out_port.shape) if x is None else x[:, k].astype(float))
        self.handle.run(condition=RunSteps(num_steps=steps), run_cfg=cfg)
        return {name: np.stack([ex.receive() for _ in range(steps)], axis=1) != 0
                for name, ex in self.extract.items()}

    def kill(self) -> None:
        self.workers.kill(self.handle.runtime)
        self.started = False

    def to_rest(self) -> None:
        """u = v = 0, no refractory period running, nothing in flight, traces 0."""
        for proc in self.lif.values():
            proc.u.set(np.zeros(proc.u.shape))
            proc.v.set(np.zeros(proc.v.shape))
            if hasattr(proc, "refractory_period_end"):  # refractory while end >= t: 0 is in the past
                proc.refractory_period_end.set(np.zeros(proc.refractory_period_end.shape))
        for c in self.conns.values():
            c.a_buff.set(np.zeros(c.a_buff.shape))
            if hasattr(c, "x1"):
                for name in ("x1", "y1"):
                    var = getattr(c, name)
                    var.set(np.zeros(var.shape))

    def stop(self) -> None:
        if self.started:
            self.handle.stop()
            self.started = False


class Graph:
    """The stock-process graph of ``spec`` with ``copies`` parallel copies; ``learning``: the projections that
    are ``LearningDense`` here (the others are ``Dense``/``DelayDense`` with their current weights)."""

    def __init__(self, spec: dict, copies: int = 1, learning=(), chunk: int = 256):
        from lava.magma.core.run_configs import Loihi2SimCfg

        self.spec = spec
        self.copies = int(copies)
        self.learning = frozenset(learning)
        self.chunk = int(chunk)
        self.grid = reset_grid(spec)
        self.t = 0  # Lava time steps run so far
        self.parts = [_Component(spec, pops, self.copies, self.learning, self.chunk) for pops in components(spec)]
        from lava.proc.io.extractor import PyLoihiExtractorModel
        from lava.proc.io.injector import PyLoihiInjectorModel

        # the io models carry no precision tag: name them
        models = {p: PyLoihiInjectorModel for c in self.parts for p in c.inject.values()}
        models.update({p: PyLoihiExtractorModel for c in self.parts for p in c.extract.values()})
        if spec["precision"] == "floating":
            # lava-nc 0.10 registers its floating-point LIFReset model for TernaryLIF; name it for LIFReset
            from lava.proc.lif.models import PyLifResetModelFloat
            from lava.proc.lif.process import LIFReset

            models.update({p: PyLifResetModelFloat for c in self.parts for p in c.lif.values()
                           if isinstance(p, LIFReset)})
        self.cfg = Loihi2SimCfg(select_tag=PRECISION_TAGS[spec["precision"]], exception_proc_model_map=models)
        self.bias = {p["name"]: (np.tile(np.asarray(p["bias_mant"]), self.copies),
                                 np.tile(np.broadcast_to(np.asarray(p["bias_exp"]), (p["size"],)), self.copies))
                     for p in spec["populations"]}

    def processes(self) -> list:
        return [p for c in self.parts for p in c.processes()]

    def _find(self, table: str, name: str):
        for c in self.parts:
            if name in getattr(c, table):
                return getattr(c, table)[name]
        raise KeyError(name)

    def run(self, steps: int, stim: dict[str, np.ndarray], bias: dict | None = None,
            weight_probe=None) -> dict[str, np.ndarray]:
        """One run from rest. ``stim``: input -> (copies * size, steps) bool; ``bias``: population -> (mantissa,
        exponent) per neuron of every copy, kept until changed; ``weight_probe(k)`` is called after each step
        k when given (the run then advances one step at a time). Returns population -> (copies * size, steps)."""
        if self.t:
            pad = (-self.t) % self.grid
            if pad:  # the pad starts from rest too: no spike of the last run arrives in it, no trace pairs in it
                for c in self.parts:
                    c.to_rest()
            for start in range(0, pad, self.chunk):
                self._steps(min(self.chunk, pad - start), {})
            for c in self.parts:
                c.to_rest()
        for name, (mant, exp) in (bias or {}).items():
            old = self.bias[name]
            proc = self._find("lif", name)
            if not np.array_equal(old[0], mant):
                _assign(proc.bias_mant, mant, self.started)
            if not np.array_equal(old[1], exp):
                _assign(proc.bias_exp, exp, self.started)
            self.bias[name] = (np.asarray(mant).copy(), np.asarray(exp).copy())
        step = 1 if weight_probe else self.chunk
        out: dict[str, list] = {}
        for start in range(0, steps, step):
            n = min(step, steps - start)
            part = self._steps(n, {k: v[:, start:start + n] for k, v in stim.items()})
            for name, x in part.items():
                out.setdefault(name, []).append(x)
            if weight_probe:
                weight_probe(start)
        return {name: np.concatenate(x, axis=1) for name, x in out.items()}

    def _steps(self, n: int, stim: dict) -> dict:
        out = {}
        try:
            for c in self.parts:
                out.update(c.run(n, stim, self.cfg))
        except KeyboardInterrupt:
            self.kill()
            raise
        self.t += n
        return out

    def kill(self) -> None:
        """Kill every worker of this graph's runtimes at once (after an interrupt); the graph cannot run again."""
        for c in self.parts:
            c.kill()

    def get_weights(self, name: str) -> np.ndarray:
        return np.asarray(self._find("conns", name).weights.get())

    def set_weights(self, name: str, w: np.ndarray) -> None:
        c = self._find("conns", name)
        if self.copies > 1 and name not in self.learning:
            w = np.kron(np.eye(self.copies), w)
        _assign(c.weights, w, self.started)

    @property
    def started(self) -> bool:
        return any(c.started for c in self.parts)

    def stop(self) -> None:
        for c in self.parts:
            c.stop()
