"""Quantise a network to Loihi 2 number formats (Lava 0.10 fixed_pt) and report every parameter's error.

Each LIF population gets a voltage scale ``s`` (a power of two: integer v
units per model unit) chosen as large as its threshold, biases (with room
for run-time biases up to twice the threshold), and worst-case synaptic
input per step allow. Then, in the units of Lava's fixed-point models:

- ``du -> round(4096 du) - 1`` (Lava adds 1), ``dv -> round(4096 dv)``, 12 bit;
- ``vth -> round(vth s / 64)`` (Lava shifts it left by 6), 17 bit;
- ``bias -> mant << exp`` per neuron, 13-bit signed mantissa, exponent 0..7;
- weights of a projection into that population: ``w s / 64 = mant * 2**weight_exp``
  with an 8-bit mantissa and one exponent per projection (plastic ones: set by w_max, which takes the
  mantissa's top, 255, where it is a power of two in those units: Lava's learning saturates there);
- STDP: traces of 7 bits whose impulse carries A (``A_eff = m 2**k I`` mantissa steps per
  unit trace, ``m`` a 4-bit mantissa, ``k >= -7``), trace time constants in steps (8 bit), w_min/w_max in mantissa steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from rankorder.fixed_point import formats
from rankorder.errors import RankorderError
from rankorder.model import Network


@dataclass
class QPop:
    name: str
    scale: float          # v units per model unit
    du: int
    dv: int
    vth: int
    bias: np.ndarray      # mantissa per neuron (the Lava LIF's bias_mant)
    bias_exp: np.ndarray  # exponent per neuron


@dataclass
class QProj:
    name: str
    weights: np.ndarray   # (pre, post) signed mantissas
    weight_exp: int
    gain: float           # mantissa steps per model weight unit
    w_lo: int = 0
    w_hi: int = 0
    rule: dict | None = None


@dataclass
class Quantised:
    network: Network
    pops: dict[str, QPop]
    projs: dict[str, QProj]
    errors: list[dict] = field(default_factory=list)

    # the backend's view ---------------------------------------------------------------------------------------
    def lava_params(self):
        pops = {n: _Pop(q.du, q.dv, q.vth, q.bias, q.bias_exp) for n, q in self.pops.items()}
        projs = {n: _Proj(q.weights.astype(np.int64), q.weight_exp, q.w_lo, q.w_hi) for n, q in self.projs.items()}
        return pops, projs

    def weights_to_model(self, name: str, w: np.ndarray) -> np.ndarray:
        q = self.projs[name]
        return np.asarray(w, float) / q.gain

    def weights_to_lava(self, name: str, w: np.ndarray) -> np.ndarray:
        q = self.projs[name]
        m = np.rint(np.asarray(w, float) * q.gain)
        if q.rule:  # plastic: w_max may be 2^8 steps, held at the mantissa's top
            m = np.clip(m, q.w_lo, q.w_hi)
        return m.astype(np.int64)

    def bias_to_lava(self, pop: str, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return _bias(np.asarray(b, float), self.pops[pop].scale, f"population {pop!r}: run-time bias")

    def learning_rule(self, name: str, seed: int = 0):
        from lava.magma.core.learning.learning_rule import Loihi2FLearningRule

        r = self.projs[name].rule
        return Loihi2FLearningRule(dw=r["dw"], x1_impulse=r["x1_impulse"], x1_tau=r["x1_tau"],
                                   y1_impulse=r["y1_impulse"], y1_tau=r["y1_tau"], t_epoch=1, rng_seed=int(seed))

    def report(self) -> dict:
        """Every quantised parameter: model value, the value the fixed-point form represents, errors."""
        return {"populations": {n: {"scale": q.scale, "du": q.du, "dv": q.dv, "vth": q.vth,
                                    "bias_mant": q.bias.tolist(), "bias_exp": q.bias_exp.tolist()}
                                for n, q in self.pops.items()},
                "projections": {n: {"weight_exp": q.weight_exp, "gain": q.gain, "w_lo": q.w_lo, "w_hi": q.w_hi,
                                    "rule": q.rule} for n, q in self.projs.items()},
                "errors": self.errors}


@dataclass
class _Pop:
    du: int
    dv: int
    vth: int
    bias: np.ndarray
    bias_exp: np.ndarray


@dataclass
class _Proj:
    weights: np.ndarray
    weight_exp: int
    w_lo: int
    w_hi: int


def _bias(b: np.ndarray, scale: float, what: str) -> tuple[np.ndarray, np.ndarray]:
    x = b * scale
    exp = np.zeros(x.shape, dtype=np.int64)
    for e in range(formats.BIAS_EXP_MAX + 1):
        if e < formats.BIAS_EXP_MAX:
            exp = np.where(np.abs(np.rint(x / 2.0 ** exp)) > formats.MAX_BIAS_MANT, e + 1, exp)
    mant = np.rint(x / 2.0 ** exp).astype(np.int64)
    if np.any(np.abs(mant) > formats.MAX_BIAS_MANT):
        bad = float(b.flat[int(np.argmax(np.abs(mant)))])
        raise RankorderError(f"{what} {bad!r} exceeds Loihi 2's bias range (13-bit mantissa << 7) at scale {scale}")
    return mant, exp


def _row(errors, kind, owner, param, value, represented):
    value = np.asarray(value, float)
    represented = np.asarray(represented, float)
    err = np.abs(represented - value)
    span = float(np.max(np.abs(value))) if value.size else 0.0
    errors.append({"kind": kind, "name": owner, "parameter": param,
                   "value": float(value.flat[int(np.argmax(err))]) if value.size else 0.0,
                   "max_abs_error": float(err.max(initial=0.0)),
                   "max_rel_error": float(err.max(initial=0.0) / span) if span else 0.0})


def _learning_constant(a_mant: float) -> tuple[int, int, int, float]:
    """(m, k, impulse): Lava's engine adds ``m * 2**k * x1`` mantissa steps per pairing (``k >= -7``), the
    trace ``x1`` being ``impulse`` per unit; closest to ``a_mant``, impulse as large as possible."""
    if a_mant <= 0:
        return 0, 0, 0, 0.0
    best = None
    for k in range(-7, 8):
        for m in range(1, 8):
            imp = int(np.clip(round(a_mant / (m * 2.0 ** k)), 1, formats.MAX_TRACE))
            eff = m * 2.0 ** k * imp
            key = (abs(eff - a_mant) / a_mant, -imp)
            if best is None or key < best[0]:
                best = (key, m, k, imp, eff)
    return best[1], best[2], best[3], best[4]


def quantise(network: Network) -> Quantised:
    net = network
    errors: list[dict] = []
    fanin = {p.name: np.zeros(p.size) for p in net.populations}
    for pr in net.projections:
        w = pr.weights if pr.plasticity is None else np.where(pr.mask, pr.plasticity.w_max, 0.0)
        fanin[pr.post] = fanin[pr.post] + np.abs(w).sum(axis=0)
    pops = {}
    for p in net.populations:
        what = f"population {p.name!r}"
        if p.vth < 0:
            raise RankorderError(f"{what}: vth = {p.vth} < 0; Loihi 2's threshold is unsigned (17 bit)")
        limits = {"none": 2.0 ** 20}
        if p.vth > 0:
            limits["17-bit threshold"] = formats.MAX_VTH * (1 << formats.VTH_SHIFT) / p.vth
        bias_bound = max(float(np.max(np.abs(p.bias))), 2 * p.vth)
        if bias_bound > 0:
            limits["13-bit bias mantissa << 7"] = formats.MAX_BIAS_MANT * 2 ** formats.BIAS_EXP_MAX / bias_bound
        if fanin[p.name].max() > 0:
            limits["weight_bits: 8-bit weights summed into 16-bit synaptic input"] = (
                formats.MAX_ACT * (1 << formats.ACT_SHIFT) / fanin[p.name].max())
        binding = min(limits, key=limits.get)
        scale = 2.0 ** math.floor(math.log2(limits[binding]))
        if scale < 1:
            raise RankorderError(f"{what}: its parameters break Loihi 2's limit {binding} (largest fan-in weight sum "
                                 f"{fanin[p.name].max():g}, vth {p.vth:g}): no integer voltage scale fits")
        du = int(np.clip(round(p.du * formats.DECAY_UNITY) - 1, 0, formats.DECAY_UNITY - 1))
        dv = int(np.clip(round(p.dv * formats.DECAY_UNITY), 0, formats.DECAY_UNITY - 1))
        vth = int(round(p.vth * scale / (1 << formats.VTH_SHIFT)))
        mant, exp = _bias(np.asarray(p.bias, float), scale, f"{what}: bias")
        pops[p.name] = QPop(p.name, scale, du, dv, vth, mant, exp)
        _row(errors, "population", p.name, "du", p.du, (du + 1) / formats.DECAY_UNITY)
        _row(errors, "population", p.name, "dv", p.dv, dv / formats.DECAY_UNITY)
        _row(errors, "population", p.name, "vth", p.vth, vth * (1 << formats.VTH_SHIFT) / scale)
        _row(errors, "population", p.name, "bias", p.bias, mant * 2.0 ** exp / scale)
    projs = {}
    for pr in net.projections:
        what = f"projection {pr.name!r}"
        scale = pops[pr.post].scale
        unit = scale / (1 << formats.ACT_SHIFT)  # a_in units per model weight unit
        top = pr.plasticity.w_max if pr.plasticity is not None else float(np.max(pr.weights, initial=0.0))
        # a plastic projection's w_max that is a power of two in a_in units takes the mantissa's top (2^8 steps,
        # held at 255), where Lava's learning engine saturates: w_max is then enforced by the chip itself
        room = formats.MAX_WEIGHT + (pr.plasticity is not None)
        lowest = formats.WEIGHT_EXP_RANGE[0]
        e = lowest if top <= 0 else max(lowest, math.ceil(math.log2(top * unit / room)))
        if e > formats.WEIGHT_EXP_RANGE[1]:
            raise RankorderError(f"{what}: weight {top} needs weight_exp {e} > {formats.WEIGHT_EXP_RANGE[1]} at the "
                                 f"voltage scale of {pr.post!r}")
        gain = unit / 2.0 ** e
        mant = np.minimum(np.rint(pr.weights * gain), formats.MAX_WEIGHT).astype(np.int64)
        sign = 1 if pr.sign == "excitatory" else -1
        q = QProj(pr.name, sign * mant, e, gain)
        _row(errors, "projection", pr.name, "weights", pr.weights[pr.mask], mant[pr.mask] / gain)
        if pr.plasticity is not None:
            s = pr.plasticity
            q.w_lo = int(round(s.w_min * gain))
            q.w_hi = min(formats.MAX_WEIGHT, int(math.floor(s.w_max * gain + 1e-9)))
            _row(errors, "projection", pr.name, "w_min", s.w_min, q.w_lo / gain)
            _row(errors, "projection", pr.name, "w_max", s.w_max, q.w_hi / gain)
            mp, kp, ip, effp = _learning_constant(s.A_plus * gain)
            mm, km, im, effm = _learning_constant(s.A_minus * gain)
            terms = []
            if ip:
                terms.append(f"({mp}) * 2 ^ {kp} * x1 * y0")
            if im:
                terms.append(f"({-mm}) * 2 ^ {km} * y1 * x0")
            tau_p, tau_m = round(s.tau_plus / net.dt), round(s.tau_minus / net.dt)
            for tau, nm in ((tau_p, "tau_plus"), (tau_m, "tau_minus")):
                if not 1 <= tau < 2 ** formats.TRACE_TAU_BITS:
                    raise RankorderError(f"{what}: STDP {nm} = {tau} steps is outside Loihi 2's 8-bit trace decay")
            q.rule = {"dw": " + ".join(terms) or "0 * x0", "x1_impulse": ip or 1, "x1_tau": tau_p,
                      "y1_impulse": im or 1, "y1_tau": tau_m, "mant_plus": mp if ip else 0, "exp_plus": kp,
                      "mant_minus": mm if im else 0, "exp_minus": km}
            # represented A (model weight per unit trace): m 2**k I mantissa steps, over the gain
            _row(errors, "projection", pr.name, "A_plus", s.A_plus, effp / gain)
            _row(errors, "projection", pr.name, "A_minus", s.A_minus, effm / gain)
            _row(errors, "projection", pr.name, "tau_plus", s.tau_plus, tau_p * net.dt)
            _row(errors, "projection", pr.name, "tau_minus", s.tau_minus, tau_m * net.dt)
        projs[pr.name] = q
    return Quantised(net, pops, projs, errors)
