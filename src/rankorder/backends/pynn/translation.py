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
(``PROFILES``: for NEST and Brian2, memory ``exp(-16)`` ~ 1e-7 per step and
decay ~ 1e-8 per step; for sPyNNaker's fixed point, coarser ones).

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

import numpy as np

CM = 1.0            # nF; any value works, weights and currents scale with it
#: time constants (in steps) standing in for d = 1 (fast) and d = 0 (slow), synapse and membrane (they must
#: differ: iaf_psc_exp needs tau_m != tau_syn). "simulator": memory exp(-16) ~ 1e-7 and decay ~ 1e-8 per
#: step (NEST, Brian2: double precision). "spinnaker": sPyNNaker holds parameters in 16.15 fixed point
#: (|x| < 65536) and weights in 16 bits, so fast = dt/2 (memory exp(-2) ~ 0.14 per step) and slow = 1000 dt
#: (decay 1e-3 per step): an approximation the bundle declares (docs/deploy.md).
PROFILES = {"simulator": dict(fast_syn=1 / 16, fast_mem=1 / 17, slow_syn=1e8, slow_mem=1.1e8),
            "spinnaker": dict(fast_syn=1 / 2, fast_mem=1 / 2.2, slow_syn=1e3, slow_mem=1.1e3)}

#: model parameter -> (IF_curr_exp parameter, how it is derived). The one table; documented in docs/backends.md.
TABLE = {
    "du": ("tau_syn_E, tau_syn_I", "-dt / ln(1 - du); du = 1 -> fast, du = 0 -> slow (PROFILES)  (swapped: tau_m)"),
    "dv": ("tau_m", "-dt / ln(1 - dv); dv = 1 -> fast, dv = 0 -> slow (PROFILES)  (swapped: tau_syn = fast)"),
    "vth": ("v_thresh", "vth (mV), v_rest = v_reset = 0  (swapped: vth - bias, per neuron)"),
    "bias": ("i_offset", "bias / P20 (nA)  (swapped: 0; the bias moves into v_thresh)"),
    "refractory": ("tau_refrac", "refractory * dt"),
    "weight": ("weight", "w / P21 of the post population (nA); sign -> receptor_type"),
    "delay": ("delay", "delay * dt"),
    "cm": ("cm", f"{CM} nF"),
    "STDP A_plus, A_minus": ("SpikePairRule A_plus, A_minus", "A / w_max (PyNN scales the step by w_max)"),
    "STDP tau_plus, tau_minus": ("SpikePairRule tau_plus, tau_minus", "seconds -> ms"),
    "STDP w_min, w_max": ("AdditiveWeightDependence w_min, w_max", "w / P21 (nA)"),
}


def tau(d: float, dt_ms: float, fast: float, slow: float) -> float:
    if d >= 1.0:
        return fast * dt_ms
    if d <= 0.0:
        return slow * dt_ms
    return -dt_ms / math.log1p(-d)


def p21(tau_m: float, tau_s: float, h: float) -> float:
    """V after one step of h from V = 0, I = 1 nA (iaf_psc_exp's propagator)."""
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
    v_thresh: float               # scalar threshold (normal mode)
    tau_refrac: float

    def params(self, bias: np.ndarray) -> dict:
        """IF_curr_exp parameters for a run whose bias is ``bias`` (size,)."""
        p = dict(cm=CM, tau_m=self.tau_m, tau_syn_E=self.tau_syn, tau_syn_I=self.tau_syn, v_rest=0.0, v_reset=0.0,
                 tau_refrac=self.tau_refrac)
        if self.swapped:
            p.update(v_thresh=self.v_thresh - np.asarray(bias, float), i_offset=0.0)
        else:
            p.update(v_thresh=self.v_thresh, i_offset=np.asarray(bias, float) * self.i_scale)
        return p


def cell(pop, dt_ms: float, profile: str = "simulator") -> Cell:
    f = PROFILES[profile]
    swapped = pop.reset_interval > 0 and pop.dv >= 1.0
    if swapped:
        tau_m = tau(pop.du, dt_ms, f["fast_mem"], f["slow_mem"])
        tau_s = f["fast_syn"] * dt_ms
    else:
        tau_m = tau(pop.dv, dt_ms, f["fast_mem"], f["slow_mem"])
        tau_s = tau(pop.du, dt_ms, f["fast_syn"], f["slow_syn"])
    return Cell(swapped, tau_m, tau_s, 1.0 / p21(tau_m, tau_s, dt_ms), 0.0 if swapped else 1.0 / p20(tau_m, dt_ms),
                float(pop.vth), pop.refractory * dt_ms)


def stdp_params(stdp, w_scale: float) -> dict:
    """SpikePairRule / AdditiveWeightDependence parameters for the model's STDP on a post population."""
    w_max = stdp.w_max if stdp.w_max > 0 else 1.0
    return dict(tau_plus=stdp.tau_plus * 1e3, tau_minus=stdp.tau_minus * 1e3, A_plus=stdp.A_plus / w_max,
                A_minus=stdp.A_minus / w_max, w_min=stdp.w_min * w_scale, w_max=stdp.w_max * w_scale)
