"""``graph='cpu-custom'``: the network as custom Python-only Lava processes (CPU only, never a chip).

One graph per trial count B (B = 1 for learning runs, up to ``max_batch``
parallel copies for test runs), built once and reused for every run with
that count; a run with more trials than ``max_batch`` runs in batches.
Copy b of neuron i is index ``b * size + i`` of its population's process.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import weakref
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from rankorder.backends.base import Compiled, checked_weights, spikes_from_raster
from rankorder.backends.lava.workers import Workers
from rankorder.errors import RankorderError
from rankorder.model import Network

PRECISIONS = {"floating": "floating_pt", "fixed": "fixed_pt"}
MAX_BATCH = 64


@dataclass
class PopParams:
    """One population's parameters in the units of the selected Lava process model."""

    du: float
    dv: float
    vth: float
    bias: np.ndarray
    bias_exp: np.ndarray | int = 0


@dataclass
class ProjParams:
    weights: np.ndarray  # (pre, post), signed, in Lava units (float, or int mantissa)
    weight_exp: int = 0
    w_lo: float = 0.0
    w_hi: float = 0.0


def float_params(net: Network):
    """The parameter table for floating_pt: the model's values, unchanged (Lava's LIF is the model's LIF)."""
    pops = {p.name: PopParams(p.du, p.dv, p.vth, np.asarray(p.bias, float)) for p in net.populations}
    projs = {p.name: ProjParams(np.array(p.signed_weights, float),
                                w_lo=p.plasticity.w_min if p.plasticity else 0.0,
                                w_hi=p.plasticity.w_max if p.plasticity else 0.0) for p in net.projections}
    return pops, projs


def _stop(procs, directory):
    for p in procs:
        try:
            p.stop()
        except Exception:  # noqa: BLE001 - best effort at interpreter exit
            pass
    shutil.rmtree(directory, ignore_errors=True)


class _Graph:
    """One Lava process graph with ``B`` copies of the network."""

    def __init__(self, owner: "CompiledLava", B: int):
        from lava.magma.core.run_configs import Loihi2SimCfg
        from lava.proc.dense.process import Dense, DelayDense

        from rankorder.backends.lava.processes import (MaskedLearningDense, RankLIF, Recorder, SharedDense, Source,
                                                       model_map)

        net = owner.network
        self.B = B
        self.dir = tempfile.mkdtemp(prefix=f"rankorder-lava-{B}-")
        self.t = 0  # Lava steps run so far
        pops, projs = owner.pop_params, owner.proj_params
        fixed = owner.precision == "fixed"
        self.in_sizes = tuple(B * i.size for i in net.inputs)
        self.rec_sizes = tuple(B * p.size for p in net.populations) + self.in_sizes
        self.source = Source(sizes=self.in_sizes or (1,), dir=self.dir)
        self.recorder = Recorder(sizes=self.rec_sizes, dir=self.dir)
        self.lif = {}
        for p in net.populations:
            q = pops[p.name]
            self.lif[p.name] = RankLIF(shape=(B * p.size,), du=q.du, dv=q.dv, vth=q.vth,
                                       bias_mant=np.tile(q.bias, B), bias_exp=np.tile(np.broadcast_to(q.bias_exp,
                                                                                              (p.size,)), B),
                                       reset_interval=p.reset_interval, reset_offset=p.reset_offset,
                                       refractory=p.refractory, key=p.name, dir=self.dir, name=p.name)
        out = {i.name: getattr(self.source, f"out{k}") for k, i in enumerate(net.inputs)}
        out.update({name: lif.s_out for name, lif in self.lif.items()})
        for k, p in enumerate(net.populations):
            self.lif[p.name].s_out.connect(getattr(self.recorder, f"in{k}"))
        for k, i in enumerate(net.inputs):
            out[i.name].connect(getattr(self.recorder, f"in{len(net.populations) + k}"))
        self.conns = {}
        self.shared_static = {}  # static projections run as SharedDense: name -> (post, pre) weights
        for pr in net.projections:
            q = projs[pr.name]
            exp = {"weight_exp": q.weight_exp, "num_weight_bits": 8} if fixed else {}
            if pr.plasticity is not None and B == 1:
                c = MaskedLearningDense(weights=q.weights.T.copy(), mask=pr.mask.T.copy(), w_lo=q.w_lo,
                                        w_hi=q.w_hi, key=pr.name, dir=self.dir, delay=pr.delay,
                                        learning_rule=owner.rule(pr), name=pr.name, **exp)
                self.lif[pr.post].s_out.connect(c.s_in_bap)
            elif pr.plasticity is not None or pr.delay > 1:
                # batched copies: one (post, pre) matrix for every copy (the current plastic weights, or a
                # static delayed projection, where DelayDense on a block-diagonal matrix costs B^2 per delay)
                c = SharedDense(pre=net.size(pr.pre), post=net.size(pr.post), copies=B, key=pr.name, dir=self.dir,
                                delay=pr.delay, weight_exp=q.weight_exp, name=pr.name)
                if pr.plasticity is None:
                    self.shared_static[pr.name] = q.weights.T.copy()
            else:
                w = np.kron(np.eye(B, dtype=q.weights.dtype), q.weights.T)
                if pr.delay == 1:
                    c = Dense(weights=w, name=pr.name, **exp)
                else:
                    c = DelayDense(weights=w, delays=pr.delay - 1, max_delay=pr.delay - 1, name=pr.name, **exp)
            out[pr.pre].connect(c.s_in)
            c.a_out.connect(self.lif[pr.post].a_in)
            self.conns[pr.name] = c
        self.flush = max((pr.delay for pr in net.projections), default=1)
        models = model_map(self.in_sizes or (1,), self.rec_sizes, owner.precision)
        custom = [self.source, self.recorder, *self.lif.values(),
                  *(c for c in self.conns.values() if type(c) in models)]
        self.cfg = Loihi2SimCfg(select_tag=PRECISIONS[owner.precision],
                                exception_proc_model_map={**models, **{p: models[type(p)] for p in custom}})
        self.procs = [self.recorder]
        self._finalizer = weakref.finalize(self, _stop, self.procs, self.dir)
        self.started = False
        self.workers = Workers()

    def run(self, steps: int, stim: np.ndarray, biases: dict, weights: dict, learn: dict,
            history: bool = False) -> tuple[np.ndarray, dict, dict]:
        """stim (total input neurons, steps) bool -> (recorded (neurons, steps) bool, learned weights (post, pre),
        weight histories (steps, post, pre) of the learning projections when ``history``)."""
        from lava.magma.core.run_conditions import RunSteps

        start = self.t + 1
        t0 = self.t + self.flush
        data = {"t0": np.int64(t0), "steps": np.int64(steps), "stim": stim}
        for name, b in biases.items():
            data[f"bias:{name}"] = b[0]
            if b[1] is not None:
                data[f"bias_exp:{name}"] = b[1]
        for name, w in weights.items():
            data[f"w:{name}"] = w
            data[f"learn:{name}"] = np.bool_(learn.get(name, False))
            data[f"history:{name}"] = np.bool_(history)
        for name, w in self.shared_static.items():
            data[f"w:{name}"] = w
        path = os.path.join(self.dir, f"run_{start}.npz")
        tmp = path + ".tmp.npz"
        np.savez(tmp, **data)
        os.replace(tmp, path)
        total = self.flush + steps
        try:
            if not self.started:
                with self.workers.forking():  # the workers die with this process (graph.py)
                    self.recorder.create_runtime(run_cfg=self.cfg)
            self.started = True
            self.recorder.run(condition=RunSteps(num_steps=total), run_cfg=self.cfg)
        except KeyboardInterrupt:  # (SIGTERM too): kill the workers rather than wait for a runtime mid-run
            self.workers.kill(self.recorder.runtime)
            self._finalizer.detach()
            shutil.rmtree(self.dir, ignore_errors=True)
            raise
        self.t += total
        os.remove(path)
        rec_path = os.path.join(self.dir, f"rec_{t0}.npy")
        rec = np.load(rec_path)
        os.remove(rec_path)
        learned, hist = {}, {}
        for name, on in learn.items():
            if on:
                f = os.path.join(self.dir, f"w_{name}_{t0}.npy")
                learned[name] = np.load(f)
                os.remove(f)
                if history:
                    f = os.path.join(self.dir, f"h_{name}_{t0}.npy")
                    hist[name] = np.load(f)
                    os.remove(f)
        return rec, learned, hist

    def stop(self):
        self._finalizer()


class CompiledLava(Compiled):
    backend = "lava"

    def __init__(self, network: Network, precision: str = "floating", max_batch: int = MAX_BATCH,
                 seed: int = 0, quantised=None):
        if precision not in PRECISIONS:
            raise RankorderError(f"backend 'lava': precision must be one of {sorted(PRECISIONS)}, got {precision!r}")
        self.network = network
        self.precision = precision
        self.settings = {"precision": precision}
        self.max_batch = int(max_batch)
        self.seed = int(seed)
        if precision == "fixed":
            from rankorder.fixed_point.quantise import quantise

            self.quantised = quantised or quantise(network)
            self.pop_params, self.proj_params = self.quantised.lava_params()
        else:
            self.quantised = None
            self.pop_params, self.proj_params = float_params(network)
        # plastic weights, (pre, post), in Lava units; the model's view is .weights
        self._w = {p.name: self.proj_params[p.name].weights.copy() for p in network.plastic_projections}
        self._graphs: dict[int, _Graph] = {}

    # weights ----------------------------------------------------------------------------------------------
    def _to_model(self, name: str, w: np.ndarray) -> np.ndarray:
        if self.quantised is None:
            return w.copy()
        return self.quantised.weights_to_model(name, w)

    @property
    def weights(self) -> dict[str, np.ndarray]:
        return {name: self._to_model(name, w) for name, w in self._w.items()}

    def set_weights(self, weights: Mapping[str, np.ndarray]) -> None:
        for name, w in checked_weights(self.network, weights).items():
            self._w[name] = w if self.quantised is None else self.quantised.weights_to_lava(name, w)

    def rule(self, proj):
        from lava.magma.core.learning.learning_rule import Loihi2FLearningRule

        s, dt = proj.plasticity, self.network.dt
        if self.quantised is None:
            # dw = A+ x1 y0 - A- y1 x0 with the constants carried by unit-less impulses (Lava's rule
            # strings only hold powers of two): x1 = A+ * pre trace, y1 = A- * post trace.
            return Loihi2FLearningRule(dw="x1 * y0 - y1 * x0", x1_impulse=s.A_plus, x1_tau=s.tau_plus / dt,
                                       y1_impulse=s.A_minus, y1_tau=s.tau_minus / dt, t_epoch=1)
        return self.quantised.learning_rule(proj.name, seed=self.seed)

    # running ----------------------------------------------------------------------------------------------
    def graph(self, B: int) -> _Graph:
        if B not in self._graphs:
            self._graphs[B] = _Graph(self, B)
        return self._graphs[B]

    def close(self) -> None:
        for g in self._graphs.values():
            g.stop()
        self._graphs.clear()

    def _bias(self, name: str, b: np.ndarray):
        """(trials, size) model biases -> (Lava mantissa, exponent or None), flattened trial-major."""
        if self.quantised is None:
            return np.asarray(b, float).reshape(-1), None
        mant, exp = self.quantised.bias_to_lava(name, b)
        return mant.reshape(-1), exp.reshape(-1)

    def _simulate(self, steps, rasters, trials, learn, biases, record_weights):
        net = self.network
        history = {n: np.broadcast_to(w, (steps,) + w.shape).copy() for n, w in self.weights.items()} \
            if record_weights else None
        B = min(trials, self.max_batch)
        g = self.graph(B)
        out = {p.name: np.zeros((trials, steps, p.size), dtype=bool) for p in net.populations}
        for lo in range(0, trials, B):
            hi = min(lo + B, trials)
            idx = np.arange(lo, hi)
            pad = B - (hi - lo)
            stim_parts = []
            for i in net.inputs:
                r = rasters[i.name][idx]
                if pad:
                    r = np.concatenate([r, np.zeros((pad, steps, i.size), bool)])
                stim_parts.append(r.transpose(0, 2, 1).reshape(B * i.size, steps))
            stim = np.concatenate(stim_parts) if stim_parts else np.zeros((1, steps), bool)
            bs = {}
            for p in net.populations:
                b = np.asarray(biases[p.name])[idx]
                if pad:
                    b = np.concatenate([b, np.repeat(b[-1:], pad, axis=0)])
                bs[p.name] = self._bias(p.name, b)
            w = {n: x.T.copy() for n, x in self._w.items()}
            rec, learned, hist = g.run(steps, stim, bs, w, learn, history=record_weights)
            row = 0
            for p in net.populations:
                block = rec[row:row + B * p.size].reshape(B, p.size, steps).transpose(0, 2, 1)
                out[p.name][lo:hi] = block[: hi - lo]
                row += B * p.size
            for name, wl in learned.items():
                self._w[name] = np.asarray(wl).T.astype(self._w[name].dtype)
            for name, h in hist.items():
                history[name] = np.stack([self._to_model(name, x.T) for x in h])
        out.update(rasters)
        return {name: spikes_from_raster(r) for name, r in out.items()}, history
