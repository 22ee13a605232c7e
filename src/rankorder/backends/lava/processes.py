"""Small Lava processes and process models the backend needs beyond Lava's own.

Run control: Lava's ``time_step`` keeps counting across runs, while the
declarative model counts step ``k`` of each run from 0 and starts every run
from rest. Before each run the host writes ``run_<T>.npz`` into the graph's
directory, ``T`` being the Lava time step the run begins at. Every process
here checks for that file at the start of its step and, when it is there,
takes its part (stimulus, biases, weights, learning switch, the step ``t0``
that becomes ``k = 0``). The first ``t0 - T + 1`` steps of a run flush spikes
still in flight from the previous run: populations stay silent and at rest
and ignore their input, so each run starts from rest without a ``Var.set``
of large arrays (``Var.get``/``set`` cost tens of microseconds per element;
``benchmarks/lava_backend.py``).

- :class:`RankLIF`: Lava's ``LIF`` process with LIFReset's periodic reset and
  LIFRefractory's refractory period on the run's own step count, floating
  (``AbstractPyLifModelFloat``) and fixed point (``AbstractPyLifModelFixed``,
  Lava's bit-accurate arithmetic).
- :class:`Source` / :class:`Recorder`: every input's spikes of a run; every
  population's spikes of a run, written once at the run's last step.
- :class:`MaskedLearningDense`: ``LearningDense`` (``Loihi2FLearningRule``)
  with a per-run learning switch, weights clipped to ``[w_min, w_max]`` on
  existing synapses and absent synapses held at 0 (Lava's float model
  saturates excitatory weights at 0 only and updates every matrix entry),
  and an integer delay.
- :class:`SharedDense`: a static connection used by every trial copy of a
  batched graph with the current plastic weights of one trial.
"""

from __future__ import annotations

import os
from collections import deque

import numpy as np
from lava.magma.core.decorator import implements, requires, tag
from lava.magma.core.model.py.model import PyLoihiProcessModel
from lava.magma.core.model.py.ports import PyInPort, PyOutPort
from lava.magma.core.model.py.type import LavaPyType
from lava.magma.core.process.ports.ports import InPort, OutPort
from lava.magma.core.process.process import AbstractProcess
from lava.magma.core.process.variable import Var
from lava.magma.core.resources import CPU
from lava.magma.core.sync.protocols.loihi_protocol import LoihiProtocol
from lava.proc.dense.models import PyLearningDenseModelBitApproximate, PyLearningDenseModelFloat
from lava.proc.dense.process import LearningDense
from lava.proc.lif.models import AbstractPyLifModelFixed, AbstractPyLifModelFloat
from lava.proc.lif.process import LIF


def save_atomic(path: str, array: np.ndarray) -> None:
    tmp = path + ".tmp.npy"
    np.save(tmp, array)
    os.replace(tmp, path)


class _RunControl:
    """Reads the host's run file at the step a run begins; ``k`` is the run's own step (< 0 while flushing)."""

    _t0 = 0
    _steps = 0
    _run = None

    def _k(self) -> int:
        f = os.path.join(self.proc_params["dir"], f"run_{self.time_step}.npz")
        if os.path.exists(f):
            self._run = np.load(f)
            self._t0 = int(self._run["t0"])
            self._steps = int(self._run["steps"])
            self._on_run()
        return int(self.time_step - self._t0 - 1)

    def _on_run(self) -> None:
        pass


# populations --------------------------------------------------------------------------------------------------
class RankLIF(LIF):
    """Lava LIF with run-relative periodic reset (LIFReset) and refractoriness (LIFRefractory)."""

    def __init__(self, *, key: str, dir: str, reset_interval: int = 0, reset_offset: int = 0, refractory: int = 0,
                 **kwargs):
        super().__init__(key=key, dir=dir, reset_interval=reset_interval, reset_offset=reset_offset,
                         refractory=refractory, **kwargs)
        self.ref_end = Var(shape=kwargs["shape"], init=-1)


class _RankLifMixin(_RunControl):
    def _on_run(self) -> None:
        self.u[:] = 0
        self.v[:] = 0
        self.ref_end[:] = -1
        key = self.proc_params["key"]
        self.bias_mant[:] = self._run[f"bias:{key}"]
        if f"bias_exp:{key}" in self._run:
            self.bias_exp[:] = self._run[f"bias_exp:{key}"]

    def _reset_due(self, k: int) -> bool:
        n = self.proc_params["reset_interval"]
        return bool(n) and k % n == self.proc_params["reset_offset"]

    def _begin_step(self):
        """Receive this step's input and apply the periodic reset; (None, k) outside the run (sends silence)."""
        a_in = self.a_in.recv()
        k = self._k()
        if k < 0 or k >= self._steps:
            self._silent()
            return None, k
        if self._reset_due(k):
            self.u[:] = 0
            self.v[:] = 0
        return a_in, k

    def _silent(self):
        self.u[:] = 0
        self.v[:] = 0
        self.s_out.send(np.zeros(self.v.shape, dtype=self.v.dtype))


@implements(proc=RankLIF, protocol=LoihiProtocol)
@requires(CPU)
@tag("floating_pt")
class PyRankLifFloat(_RankLifMixin, AbstractPyLifModelFloat):
    s_out: PyOutPort = LavaPyType(PyOutPort.VEC_DENSE, float)
    vth: float = LavaPyType(float, float)
    ref_end: np.ndarray = LavaPyType(np.ndarray, int)

    def run_spk(self):
        a_in, k = self._begin_step()
        if a_in is None:
            return
        ref = self.proc_params["refractory"]
        if ref:  # PyLifRefractoryModelFloat.subthr_dynamics on the run's step count
            self.u[:] = self.u * (1 - self.du)
            self.u[:] += a_in
            free = self.ref_end < k
            self.v[free] = self.v[free] * (1 - self.dv) + (self.u[free] + self.bias_mant[free])
        else:
            self.subthr_dynamics(activation_in=a_in)
        s = self.v > self.vth
        self.v[s] = 0
        if ref:
            self.ref_end[s] = k + ref
        self.s_out.send(s)


@implements(proc=RankLIF, protocol=LoihiProtocol)
@requires(CPU)
@tag("bit_accurate_loihi", "fixed_pt")
class PyRankLifFixed(_RankLifMixin, AbstractPyLifModelFixed):
    """PyLifModelBitAcc / PyLifResetModelBitAcc arithmetic; refractory neurons keep v, as LIFRefractory does."""

    s_out: PyOutPort = LavaPyType(PyOutPort.VEC_DENSE, np.int32, precision=24)
    vth: int = LavaPyType(int, np.int32, precision=17)
    ref_end: np.ndarray = LavaPyType(np.ndarray, int)

    def scale_threshold(self):
        self.effective_vth = np.left_shift(self.vth, self.vth_shift)
        self.isthrscaled = True

    def run_spk(self):
        a_in, k = self._begin_step()
        if a_in is None:
            return
        self.scale_bias()
        if not self.isthrscaled:
            self.scale_threshold()
        ref = self.proc_params["refractory"]
        held = self.ref_end >= k if ref else None
        v_before = self.v.copy() if ref else None
        self.subthr_dynamics(activation_in=a_in)
        if ref:
            self.v[held] = v_before[held]
        s = self.v > self.effective_vth
        self.v[s] = 0
        if ref:
            self.ref_end[s] = k + ref
        self.s_out.send(s.astype(np.int32))


# inputs and recording -----------------------------------------------------------------------------------------
class Source(AbstractProcess):
    """Every input's spikes of a run (from the run file's ``stim``: (total input neurons, steps))."""

    def __init__(self, *, sizes: tuple[int, ...], dir: str, **kwargs):
        super().__init__(sizes=tuple(sizes), dir=dir, **kwargs)
        for i, n in enumerate(sizes):
            setattr(self, f"out{i}", OutPort(shape=(n,)))


class Recorder(AbstractProcess):
    """Every population's spikes of a run, written to ``rec_<t0>.npy`` (neurons, steps) at its last step."""

    def __init__(self, *, sizes: tuple[int, ...], dir: str, **kwargs):
        super().__init__(sizes=tuple(sizes), dir=dir, **kwargs)
        for i, n in enumerate(sizes):
            setattr(self, f"in{i}", InPort(shape=(n,)))


def _edges(sizes):
    return np.concatenate([[0], np.cumsum(sizes)]).astype(int)


def _source_model(sizes: tuple[int, ...], tag_name: str, dtype):
    edges = _edges(sizes)

    def run_spk(self):
        k = self._k()
        if 0 <= k < self._steps:
            col = self._stim[:, k].astype(dtype)
        else:
            col = np.zeros(edges[-1], dtype=dtype)
        for i in range(len(sizes)):
            getattr(self, f"out{i}").send(col[edges[i]:edges[i + 1]])

    def on_run(self):
        self._stim = self._run["stim"]

    attrs = {f"out{i}": LavaPyType(PyOutPort.VEC_DENSE, dtype) for i in range(len(sizes))}
    attrs.update(run_spk=run_spk, _on_run=on_run)
    cls = type(f"PySource_{tag_name}", (_RunControl, PyLoihiProcessModel), attrs)
    return tag(tag_name)(requires(CPU)(implements(proc=Source, protocol=LoihiProtocol)(cls)))


def _recorder_model(sizes: tuple[int, ...], tag_name: str, dtype):
    edges = _edges(sizes)

    def run_spk(self):
        k = self._k()
        for i in range(len(sizes)):
            x = getattr(self, f"in{i}").recv()
            if 0 <= k < self._steps:
                self._buf[edges[i]:edges[i + 1], k] = x != 0
        if k == self._steps - 1:
            save_atomic(os.path.join(self.proc_params["dir"], f"rec_{self._t0}.npy"), self._buf)

    def on_run(self):
        self._buf = np.zeros((edges[-1], self._steps), dtype=bool)

    attrs = {f"in{i}": LavaPyType(PyInPort.VEC_DENSE, dtype) for i in range(len(sizes))}
    attrs.update(run_spk=run_spk, _on_run=on_run)
    cls = type(f"PyRecorder_{tag_name}", (_RunControl, PyLoihiProcessModel), attrs)
    return tag(tag_name)(requires(CPU)(implements(proc=Recorder, protocol=LoihiProtocol)(cls)))


# connections --------------------------------------------------------------------------------------------------
class MaskedLearningDense(LearningDense):
    """LearningDense with a per-run learning switch, the model's weight bounds on existing synapses, a delay."""

    def __init__(self, *, weights: np.ndarray, mask: np.ndarray, w_lo: float, w_hi: float, key: str, dir: str,
                 delay: int = 1, **kwargs):
        super().__init__(weights=weights, key=key, dir=dir, delay=delay, w_lo=w_lo, w_hi=w_hi,
                         mask=np.asarray(mask, dtype=bool), **kwargs)


class _MaskedLearningMixin(_RunControl):
    def _on_run(self) -> None:
        key = self.proc_params["key"]
        self._learn = bool(self._run[f"learn:{key}"])
        self._history = [] if bool(self._run.get(f"history:{key}", False)) else None
        self.weights = self._run[f"w:{key}"].astype(self.weights.dtype)
        for name in ("x0", "tx", "x1", "x2", "y0", "ty", "y1", "y2", "y3"):
            getattr(self, name)[:] = 0
        self._ring = deque([np.zeros(self.weights.shape[0], dtype=self.weights.dtype)]
                           * self.proc_params["delay"])

    def _accumulate(self, s_in):
        return self.weights[:, s_in.astype(bool)].sum(axis=1)

    def run_spk(self):
        self._kk = k = self._k()
        self.a_out.send(self._ring.popleft())  # send before receiving, as Lava's Dense does (recurrence)
        s_in = self.s_in.recv()
        self._ring.append(self._accumulate(s_in))
        if self._learn and 0 <= k < self._steps:
            self.recv_traces(s_in)
        else:
            self.s_in_bap.recv()  # drained; traces and weights stay frozen

    def lrn_guard(self) -> bool:
        return self._learn and 0 <= self._kk < self._steps and super().lrn_guard()

    def run_lrn(self) -> None:
        super().run_lrn()
        if self._history is not None:
            self._history.append(np.array(self.weights))
        if self._kk == self._steps - 1:
            key, d = self.proc_params["key"], self.proc_params["dir"]
            save_atomic(os.path.join(d, f"w_{key}_{self._t0}.npy"), np.asarray(self.weights))
            if self._history is not None:
                save_atomic(os.path.join(d, f"h_{key}_{self._t0}.npy"), np.stack(self._history))

    def _clip(self, values):
        p = self.proc_params
        return np.where(p["mask"], np.clip(values, p["w_lo"], p["w_hi"]), 0).astype(values.dtype)


@implements(proc=MaskedLearningDense, protocol=LoihiProtocol)
@requires(CPU)
@tag("floating_pt")
class PyMaskedLearningDenseFloat(_MaskedLearningMixin, PyLearningDenseModelFloat):
    implements_process = None  # Lava's decorator refuses to re-target a subclassed model otherwise
    def _saturate_synaptic_variable(self, name, values):
        return self._clip(values) if name == "weights" else super()._saturate_synaptic_variable(name, values)


@implements(proc=MaskedLearningDense, protocol=LoihiProtocol)
@requires(CPU)
@tag("bit_approximate_loihi", "fixed_pt")
class PyMaskedLearningDenseFixed(_MaskedLearningMixin, PyLearningDenseModelBitApproximate):
    implements_process = None
    def _accumulate(self, s_in):
        a = self.weights[:, s_in.astype(bool)].sum(axis=1).astype(np.int32)
        e = self.proc_params.get("weight_exp", 0)
        return np.left_shift(a, e) if e > 0 else np.right_shift(a, -e)

    def _saturate_synaptic_variable(self, name, values):
        return self._clip(values) if name == "weights" else super()._saturate_synaptic_variable(name, values)


class SharedDense(AbstractProcess):
    """``copies`` trial copies of one (post, pre) weight matrix taken from each run's file, with a delay."""

    def __init__(self, *, pre: int, post: int, copies: int, key: str, dir: str, delay: int = 1,
                 weight_exp: int = 0, **kwargs):
        super().__init__(pre=pre, post=post, copies=copies, key=key, dir=dir, delay=delay, weight_exp=weight_exp,
                         **kwargs)
        self.s_in = InPort(shape=(pre * copies,))
        self.a_out = OutPort(shape=(post * copies,))


def _shared_model(tag_name: str, dtype):
    def on_run(self):
        self._w = self._run[f"w:{self.proc_params['key']}"].astype(dtype)  # (post, pre)
        n = self.proc_params["post"] * self.proc_params["copies"]
        self._ring = deque([np.zeros(n, dtype=dtype)] * self.proc_params["delay"])

    def run_spk(self):
        self._k()
        p = self.proc_params
        self.a_out.send(self._ring.popleft())
        s = self.s_in.recv().reshape(p["copies"], p["pre"]).astype(dtype)
        a = (s @ self._w.T).reshape(-1)
        if dtype is not float:
            e = p["weight_exp"]
            a = np.left_shift(a, e) if e > 0 else np.right_shift(a, -e)
        self._ring.append(a)

    attrs = {"s_in": LavaPyType(PyInPort.VEC_DENSE, bool, precision=1),
             "a_out": LavaPyType(PyOutPort.VEC_DENSE, dtype), "run_spk": run_spk, "_on_run": on_run}
    cls = type(f"PySharedDense_{tag_name}", (_RunControl, PyLoihiProcessModel), attrs)
    return tag(tag_name)(requires(CPU)(implements(proc=SharedDense, protocol=LoihiProtocol)(cls)))


def model_map(in_sizes: tuple[int, ...], rec_sizes: tuple[int, ...], precision: str) -> dict:
    """Process -> process model for the custom processes of one graph."""
    fixed = precision == "fixed"
    tag_name, dtype = ("fixed_pt", np.int32) if fixed else ("floating_pt", float)
    return {Source: _source_model(in_sizes, tag_name, dtype), Recorder: _recorder_model(rec_sizes, tag_name, dtype),
            RankLIF: PyRankLifFixed if fixed else PyRankLifFloat,
            MaskedLearningDense: PyMaskedLearningDenseFixed if fixed else PyMaskedLearningDenseFloat,
            SharedDense: _shared_model(tag_name, dtype)}
