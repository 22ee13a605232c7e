"""The one translation table: discrete CUBA LIF (docs/semantics.md) -> PyNN's ``IF_curr_exp``.

PyNN's ``IF_curr_exp`` (NEST's ``iaf_psc_exp``, Brian2's exact linear solver)
on a grid of ``h = dt`` updates, per step n::

    V[n+1] = P22 V[n] + P21 I[n] + P20 i_offset          P22 = exp(-h / tau_m)
    I[n]   = P11 I[n-1] + (weights arriving at step n)   P11 = exp(-h / tau_syn)

which is the reference's ``v[k] = (1 - dv) v[k-1] + u[k] + bias`` with
``u[k] = (1 - du) u[k-1] + a_in[k]`` when ``P22 = 1 - dv``, ``P11 = 1 - du``,
weights are scaled by ``1 / P21`` and the bias by ``1 / P20`` -- except that
the voltage lags the current by one step: each PyNN neuron answers one step
later than the reference's. ``d = 1`` (no memory) and ``d = 0`` (no decay)
have no finite time constant; they get the fast and slow ones of a profile
(``PROFILES``: for NEST and Brian2, a synapse's memory ``exp(-100)`` ~ 4e-44
per step, a membrane's ``exp(-17)`` ~ 4e-8, decay ~ 1e-8 per step; for
sPyNNaker's fixed point, coarser ones).

A population with ``reset_interval`` needs its memory cleared on schedule;
NEST cannot set a synaptic current, only ``V_m``. When ``dv = 1``
(``v = u + bias``) the population is run *swapped*: the membrane plays ``u``
(``tau_m`` from ``du``), the synapse is a one-step pulse, the bias becomes a
per-neuron threshold ``vth - bias``. Then clearing ``V`` clears ``u``. The
cost: a spike resets ``V`` (= ``u``), where the reference resets ``v`` and
keeps ``u``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

CM = 1.0            # nF at v_scale 1; any value works, weights and currents scale with it
#: time constants (in steps) standing in for d = 1 (fast) and d = 0 (slow), synapse and membrane (they must
#: differ: iaf_psc_exp needs tau_m != tau_syn). "simulator" (NEST, Brian2: double precision): a synapse keeps
#: exp(-100) ~ 4e-44 of its current for a further step, below the rounding of any voltage it reaches (at dt/16
#: its exp(-16) ~ 1.1e-7 fired 18 detector spikes the reference does not in the 77 x 64 traversal test,
#: docs/backends.md); a membrane keeps exp(-17) ~ 4e-8 (a dv = 1 neuron's voltage at the grid point is what its
#: current gave within the step: with a membrane as fast as the synapse P21 would vanish); decay ~ 1e-8 per
#: step. "spinnaker": sPyNNaker holds parameters in 16.15 fixed point
#: (|x| < 65536) and weights in 16 bits, so fast = dt/2 (memory exp(-2) ~ 0.14 per step) and slow = 1000 dt
#: (decay 1e-3 per step): an approximation the bundle declares (docs/deploy.md).
PROFILES = {"simulator": dict(fast_syn=1 / 100, fast_mem=1 / 17, slow_syn=1e8, slow_mem=1.1e8),
            "spinnaker": dict(fast_syn=1 / 2, fast_mem=1 / 2.2, slow_syn=1e3, slow_mem=1.1e3)}


@dataclass(frozen=True)
class Entry:
    """One row of the translation: a model parameter, the PyNN parameter it becomes, the function there
    (``to_pynn(value, scale)``) and the one back (``from_pynn(value, scale)``). ``scale``: the row's
    :class:`Scale` (time step and the post population's current scales)."""

    model: str
    pynn: str
    to_pynn: Callable[[float, "Scale"], float]
    from_pynn: Callable[[float, "Scale"], float]
    how: str


@dataclass(frozen=True)
class Scale:
    dt_ms: float
    profile: str = "simulator"
    w_scale: float = 1.0   # nA per model weight unit (1 / P21 of the post population)
    i_scale: float = 1.0   # nA per model bias unit (1 / P20)
    w_max: float = 1.0     # the STDP rule's w_max (PyNN scales its steps by it)
    v_scale: float = 1.0   # s: the model's voltage unit is s mV (cm = CM s, voltages / s); see V_SCALE


def _tau(which: str):
    def to(d, sc):
        f = PROFILES[sc.profile]
        return tau(d, sc.dt_ms, f[f"fast_{which}"], f[f"slow_{which}"])

    def back(t, sc):
        f = PROFILES[sc.profile]
        if math.isclose(t, f[f"fast_{which}"] * sc.dt_ms, rel_tol=1e-12):
            return 1.0
        if math.isclose(t, f[f"slow_{which}"] * sc.dt_ms, rel_tol=1e-12):
            return 0.0
        return -math.expm1(-sc.dt_ms / t)

    return to, back


#: The one table, model -> IF_curr_exp / SpikePairRule, both ways (``cell`` and ``stdp_params`` go there,
#: ``model_params`` and ``model_weight`` come back); documented in docs/backends.md. Swapped populations
#: (below) take tau_m from du and the bias into v_thresh instead.
TABLE = (
    Entry("du", "tau_syn_E", *_tau("syn"), "-dt / ln(1 - du); du = 1 -> fast, du = 0 -> slow (PROFILES); "
          "tau_syn_I the same"),
    Entry("dv", "tau_m", *_tau("mem"), "-dt / ln(1 - dv); dv = 1 -> fast, dv = 0 -> slow (PROFILES)"),
    Entry("vth", "v_thresh", lambda v, sc: v / sc.v_scale, lambda v, sc: v * sc.v_scale,
          "vth / s (mV); v_rest = v_reset = initial v = 0"),
    Entry("v_scale", "cm", lambda s, sc: CM * s, lambda c, sc: c / CM,
          "CM s (nF): s = 1, except where the spinnaker export needs it (V_SCALE)"),
    Entry("bias", "i_offset", lambda b, sc: b * sc.i_scale, lambda i, sc: i / sc.i_scale, "bias / P20 at s = 1 (nA)"),
    Entry("refractory", "tau_refrac", lambda r, sc: r * sc.dt_ms, lambda t, sc: int(round(t / sc.dt_ms)),
          "refractory * dt"),
    Entry("weight", "weight", lambda w, sc: w * sc.w_scale, lambda w, sc: w / sc.w_scale,
          "w / P21 of the post population at s = 1 (nA); sign -> receptor_type"),
    Entry("delay", "delay", lambda d, sc: d * sc.dt_ms, lambda t, sc: int(round(t / sc.dt_ms)), "delay * dt"),
    Entry("A_plus", "A_plus", lambda a, sc: a / sc.w_max, lambda a, sc: a * sc.w_max,
          "A / w_max (PyNN scales the step by w_max)"),
    Entry("A_minus", "A_minus", lambda a, sc: a / sc.w_max, lambda a, sc: a * sc.w_max, "A / w_max"),
    Entry("tau_plus", "tau_plus", lambda t, sc: t * 1e3, lambda t, sc: t * 1e-3, "seconds -> ms"),
    Entry("tau_minus", "tau_minus", lambda t, sc: t * 1e3, lambda t, sc: t * 1e-3, "seconds -> ms"),
    Entry("w_min", "w_min", lambda w, sc: w * sc.w_scale, lambda w, sc: w / sc.w_scale, "w / P21 (nA)"),
    Entry("w_max", "w_max", lambda w, sc: w * sc.w_scale, lambda w, sc: w / sc.w_scale, "w / P21 (nA)"),
)
ROW = {e.model: e for e in TABLE}
LIF_FIELDS = ("du", "dv", "vth", "bias", "refractory")
STDP_FIELDS = ("A_plus", "A_minus", "tau_plus", "tau_minus", "w_min", "w_max")

#: The voltage scale s (row ``v_scale``): cm = CM s and every voltage (v_thresh, v_rest, v_reset, initial v)
#: divided by s, weights and currents (nA) unchanged. IF_curr_exp's V is linear in 1 / cm, so V(t) / v_thresh,
#: and with it every spike, is the same for any s in exact arithmetic; for s a power of two also in binary
#: floating point (NEST: every propagator term scales by exactly 1 / s). s = 1 except in the spinnaker export,
#: which takes per population the least power of two that keeps sPyNNaker's alpha = I tau_m / cm within s16.15
#: (rankorder.deploy.spinnaker.voltage_scale.voltage_scales). The cost is resolution: sPyNNaker holds V in steps of
#: 2^-15 mV, that is 2^-15 s / v_thresh of the threshold.
V_SCALE = ROW["v_scale"]


def tau(d: float, dt_ms: float, fast: float, slow: float) -> float:
    if d >= 1.0:
        return fast * dt_ms
    if d <= 0.0:
        return slow * dt_ms
    return -dt_ms / math.log1p(-d)


def p21(tau_m: float, tau_s: float, h: float) -> float:
    """V after one step of h from V = 0, I = 1 nA (iaf_psc_exp's propagator); at tau_m = tau_s (du = dv) its
    limit, h exp(-h / tau) / CM, as NEST's propagator takes it (pyNN.brian2's solution has
    no such limit: capabilities.py refuses du = dv there)."""
    if math.isclose(tau_m, tau_s, rel_tol=1e-9):
        return h * math.exp(-h / tau_m) / CM
    return (tau_m * tau_s / (CM * (tau_m - tau_s))) * (math.expm1(-h / tau_m) - math.expm1(-h / tau_s))


def p20(tau_m: float, h: float) -> float:
    """V after one step of h from V = 0 under a constant 1 nA."""
    return -(tau_m / CM) * math.expm1(-h / tau_m)


@dataclass(frozen=True)
class Cell:
    """One population's IF_curr_exp parameters and scales."""

    swapped: bool
    tau_m: float
    tau_syn: float
    w_scale: float                # nA per model weight unit
    i_scale: float                # nA per model bias unit (0 when swapped)
    vth: float                    # the model's vth (swapped: v_thresh is vth - bias, per neuron)
    tau_refrac: float
    v_scale: float = 1.0          # s (V_SCALE)

    def params(self, bias: np.ndarray) -> dict:
        """IF_curr_exp parameters for a run whose bias is ``bias`` (size,)."""
        sc = Scale(1.0, v_scale=self.v_scale)
        p = dict(cm=V_SCALE.to_pynn(self.v_scale, sc), tau_m=self.tau_m, tau_syn_E=self.tau_syn,
                 tau_syn_I=self.tau_syn, v_rest=0.0, v_reset=0.0, tau_refrac=self.tau_refrac)
        if self.swapped:
            p.update(v_thresh=ROW["vth"].to_pynn(self.vth - np.asarray(bias, float), sc), i_offset=0.0)
        else:
            p.update(v_thresh=ROW["vth"].to_pynn(self.vth, sc), i_offset=np.asarray(bias, float) * self.i_scale)
        return p


def cell(pop, dt_ms: float, profile: str = "simulator", v_scale: float = 1.0) -> Cell:
    f = PROFILES[profile]
    sc = Scale(dt_ms, profile)
    swapped = pop.reset_interval > 0 and pop.dv >= 1.0
    if swapped:
        tau_m = tau(pop.du, dt_ms, f["fast_mem"], f["slow_mem"])
        tau_s = f["fast_syn"] * dt_ms
    else:
        tau_m = ROW["dv"].to_pynn(pop.dv, sc)
        tau_s = ROW["du"].to_pynn(pop.du, sc)
    return Cell(swapped, tau_m, tau_s, 1.0 / p21(tau_m, tau_s, dt_ms), 0.0 if swapped else 1.0 / p20(tau_m, dt_ms),
                float(pop.vth), ROW["refractory"].to_pynn(pop.refractory, sc), float(v_scale))


def model_params(params: dict, dt_ms: float, profile: str = "simulator") -> dict:
    """The table backwards: IF_curr_exp parameters (not swapped) -> the LIF's du, dv, vth, bias, refractory."""
    s = V_SCALE.from_pynn(params["cm"], Scale(dt_ms))
    sc = Scale(dt_ms, profile, i_scale=1.0 / p20(params["tau_m"], dt_ms), v_scale=s)
    return {name: ROW[name].from_pynn(params[ROW[name].pynn], sc) for name in LIF_FIELDS}


def pynn_weight(w, c: Cell):
    """A model weight onto a population translated as ``c`` -> PyNN's (nA)."""
    return ROW["weight"].to_pynn(w, Scale(1.0, w_scale=c.w_scale))


def model_weight(w, c: Cell):
    """A PyNN weight (nA) onto a population translated as ``c`` -> the model's weight."""
    return ROW["weight"].from_pynn(w, Scale(1.0, w_scale=c.w_scale))


def stdp_params(stdp, w_scale: float) -> dict:
    """SpikePairRule / AdditiveWeightDependence parameters for the model's STDP on a post population."""
    sc = Scale(1.0, w_scale=w_scale, w_max=stdp.w_max if stdp.w_max > 0 else 1.0)
    return {name: ROW[name].to_pynn(getattr(stdp, name), sc) for name in STDP_FIELDS}


def stdp_model(params: dict, w_scale: float) -> dict:
    """The table backwards for STDP: SpikePairRule / AdditiveWeightDependence parameters -> the model's."""
    w_max = ROW["w_max"].from_pynn(params["w_max"], Scale(1.0, w_scale=w_scale))
    sc = Scale(1.0, w_scale=w_scale, w_max=w_max if w_max > 0 else 1.0)
    return {name: ROW[name].from_pynn(params[name], sc) for name in STDP_FIELDS}
