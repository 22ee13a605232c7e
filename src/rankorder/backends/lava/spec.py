"""A network -> the stock-process graph spec of ``graph.py``, per precision, and what has no stock equivalent.

One table per precision: floating point takes the model's values unchanged
(Lava's floating-point LIF is the model's LIF); fixed point takes the
integers of ``rankorder.fixed_point.quantise`` (docs/deploy.md).
"""

from __future__ import annotations

import numpy as np

from rankorder.errors import RankorderError
from rankorder.model import Network

#: STDP as a Loihi2FLearningRule in floating point: the amplitudes ride on the trace impulses (Lava's rule
#: strings hold only constants m * 2^e), the time constants are in steps.
FLOAT_DW = "x1 * y0 - y1 * x0"


def refusal(network: Network, precision: str) -> str | None:
    """Why ``network`` has no graph of stock processes at ``precision`` (None: it has one)."""
    for p in network.populations:
        if p.refractory and p.reset_interval:
            return (f"population {p.name!r}: refractory with reset_interval: LIFRefractory has no periodic reset "
                    f"and LIFReset no refractory period")
        if p.refractory and precision == "fixed":
            return (f"population {p.name!r}: refractory = {p.refractory}: lava-nc 0.10's LIFRefractory has no "
                    f"fixed_pt model")
    for pr in network.plastic_projections:
        s = pr.plasticity
        if pr.delay != 1:
            return f"plastic projection {pr.name!r}: delay {pr.delay}: LearningDense has no delay (delay 1 only)"
        if not pr.mask.all():
            return (f"plastic projection {pr.name!r}: connector {pr.connector!r} leaves synapses out, and "
                    f"LearningDense updates every entry of its matrix")
        if pr.sign != "excitatory":
            return f"plastic projection {pr.name!r}: sign {pr.sign!r}: learning maps to sign_mode EXCITATORY only"
        if s.w_min != 0:
            return (f"plastic projection {pr.name!r}: w_min = {s.w_min}: LearningDense with sign_mode "
                    f"EXCITATORY bounds weights below at 0")
    return None


def _pop(p, du, dv, vth, bias_mant, bias_exp) -> dict:
    process = "LIFRefractory" if p.refractory else "LIFReset" if p.reset_interval else "LIF"
    return {"name": p.name, "size": p.size, "process": process, "du": du, "dv": dv, "vth": vth,
            "bias_mant": np.asarray(bias_mant).tolist(), "bias_exp": np.asarray(bias_exp).tolist(),
            "reset_interval": p.reset_interval, "reset_offset": p.reset_offset, "refractory": p.refractory}


def _process(pr) -> str:
    """The process of a projection in a learning graph (a plastic one is ``Dense`` where learning is off)."""
    return "LearningDense" if pr.plasticity is not None else "Dense" if pr.delay == 1 else "DelayDense"


def float_spec(network: Network) -> dict:
    net = network
    pops = [_pop(p, p.du, p.dv, p.vth, np.broadcast_to(p.bias, (p.size,)), np.zeros(p.size, int))
            for p in net.populations]
    projs = []
    for pr in net.projections:
        entry = {"name": pr.name, "pre": pr.pre, "post": pr.post, "process": _process(pr), "delay": pr.delay,
                 "weight_exp": 0,
                 "weights": np.asarray(pr.signed_weights, float).T.tolist(), "learning": None}
        if pr.plasticity is not None:
            s = pr.plasticity
            entry["learning"] = {"dw": FLOAT_DW, "x1_impulse": s.A_plus, "x1_tau": s.tau_plus / net.dt,
                                 "y1_impulse": s.A_minus, "y1_tau": s.tau_minus / net.dt, "rng_seed": None,
                                 "w_max": s.w_max}
        projs.append(entry)
    return {"precision": "floating", "inputs": [{"name": i.name, "size": i.size} for i in net.inputs],
            "populations": pops, "projections": projs}


def fixed_spec(network: Network, q, seed: int = 0) -> dict:
    """``q``: the network's ``Quantised`` form."""
    net = network
    pops = [_pop(p, q.pops[p.name].du, q.pops[p.name].dv, q.pops[p.name].vth, q.pops[p.name].bias,
                 q.pops[p.name].bias_exp) for p in net.populations]
    projs = []
    for pr in net.projections:
        qp = q.projs[pr.name]
        entry = {"name": pr.name, "pre": pr.pre, "post": pr.post, "process": _process(pr), "delay": pr.delay,
                 "weight_exp": qp.weight_exp,
                 "weights": np.asarray(qp.weights, np.int64).T.tolist(), "learning": None}
        if pr.plasticity is not None:
            r = qp.rule
            entry["learning"] = {"dw": r["dw"], "x1_impulse": r["x1_impulse"], "x1_tau": r["x1_tau"],
                                 "y1_impulse": r["y1_impulse"], "y1_tau": r["y1_tau"], "rng_seed": int(seed),
                                 "w_max": qp.w_hi}
        projs.append(entry)
    return {"precision": "fixed", "inputs": [{"name": i.name, "size": i.size} for i in net.inputs],
            "populations": pops, "projections": projs}


def check(network: Network, precision: str) -> None:
    reason = refusal(network, precision)
    if reason:
        raise RankorderError(f"backend 'lava' (graph 'stock'): {reason}; no stock Lava process does this "
                             f"(graph='cpu-custom' runs it on CPU only)")
