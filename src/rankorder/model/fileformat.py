"""The network file: JSON with a schema version, read without executing anything.

Floats are written with Python's ``repr``, which round-trips exactly, so
``load(save(net)) == net``. A weight matrix whose existing synapses share one
value is written as that scalar; an explicit mask as a list of ``[pre, post]``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from rankorder import io
from rankorder.errors import RankorderError
from rankorder.model.network import Network, Readout
from rankorder.model.populations import LIF, LatencyInput, SpikeInput
from rankorder.model.projections import STDP, Projection

SCHEMA_VERSION = 1
FORMAT = "rankorder-network"


def _uniform(values: np.ndarray) -> float | None:
    if values.size and np.all(values == values.flat[0]):
        return float(values.flat[0])
    return None


def to_dict(net: Network) -> dict[str, Any]:
    pops = []
    for p in net.populations:
        b = _uniform(p.bias)
        pops.append({"name": p.name, "size": p.size, "du": p.du, "dv": p.dv, "vth": p.vth,
                     "bias": b if b is not None else p.bias.tolist(), "refractory": p.refractory,
                     "reset_interval": p.reset_interval, "reset_offset": p.reset_offset})
    inputs = []
    for i in net.inputs:
        if isinstance(i, LatencyInput):
            inputs.append({"kind": "latency", "name": i.name, "size": i.size, "contact_period": i.contact_period,
                           "tau_base": i.tau_base, "threshold": i.threshold})
        else:
            inputs.append({"kind": "spikes", "name": i.name, "size": i.size,
                           "spike_times": [list(r) for r in i.spike_times]})
    projs = []
    for pr in net.projections:
        w = pr.weights[pr.mask]
        u = _uniform(w)
        d: dict[str, Any] = {"name": pr.name, "pre": pr.pre, "post": pr.post, "connector": pr.connector,
                             "shape": list(pr.shape), "delay": pr.delay, "sign": pr.sign,
                             "weights": u if u is not None else pr.weights.tolist()}
        if pr.connector == "explicit":
            d["synapses"] = np.argwhere(pr.mask).tolist()
        if pr.plasticity is not None:
            s = pr.plasticity
            d["plasticity"] = {"rule": "stdp", "A_plus": s.A_plus, "A_minus": s.A_minus, "tau_plus": s.tau_plus,
                               "tau_minus": s.tau_minus, "w_min": s.w_min, "w_max": s.w_max}
        projs.append(d)
    out: dict[str, Any] = {"format": FORMAT, "schema_version": SCHEMA_VERSION, "name": net.name, "dt": net.dt,
                           "metadata": dict(net.metadata), "populations": pops, "inputs": inputs,
                           "projections": projs}
    if net.readout is not None:
        r = net.readout
        out["readout"] = {"population": r.population, "lam": r.lam, "contact_period": r.contact_period,
                          "rule": r.rule, "tie": r.tie}
    return out


def _get(d: dict, key: str, where: str, kinds: tuple[type, ...] | None = None, default: Any = ...) -> Any:
    if not isinstance(d, dict):
        raise RankorderError(f"{where} must be an object, got {type(d).__name__}")
    if key not in d:
        if default is ...:
            raise RankorderError(f"{where}: missing field {key!r}")
        return default
    v = d[key]
    if kinds is not None and (not isinstance(v, kinds) or isinstance(v, bool) and bool not in kinds):
        raise RankorderError(f"{where}.{key} must be {' or '.join(k.__name__ for k in kinds)}, got {v!r}")
    return v


NUM = (int, float)


def from_dict(d: dict[str, Any]) -> Network:
    if not isinstance(d, dict):
        raise RankorderError(f"network file must hold a JSON object, got {type(d).__name__}")
    if d.get("format") != FORMAT:
        raise RankorderError(f"not a rankorder network file: format is {d.get('format')!r}, expected {FORMAT!r}")
    version = _get(d, "schema_version", "network", (int,))
    if version > SCHEMA_VERSION:
        raise RankorderError(f"network file has schema_version {version}, newer than this rankorder supports "
                             f"({SCHEMA_VERSION}); upgrade rankorder to read it")
    if version < 1:
        raise RankorderError(f"network file has an invalid schema_version {version}")
    pops = []
    for k, p in enumerate(_get(d, "populations", "network", (list,))):
        w = f"populations[{k}]"
        pops.append(LIF(_get(p, "name", w, (str,)), _get(p, "size", w, (int,)), _get(p, "du", w, NUM),
                        _get(p, "dv", w, NUM), _get(p, "vth", w, NUM), np.asarray(_get(p, "bias", w, NUM + (list,))),
                        _get(p, "refractory", w, (int,), 0), _get(p, "reset_interval", w, (int,), 0),
                        _get(p, "reset_offset", w, (int,), 0)))
    inputs = []
    for k, i in enumerate(_get(d, "inputs", "network", (list,), [])):
        w = f"inputs[{k}]"
        kind = _get(i, "kind", w, (str,))
        if kind == "latency":
            inputs.append(LatencyInput(_get(i, "name", w, (str,)), _get(i, "size", w, (int,)),
                                       _get(i, "contact_period", w, NUM), _get(i, "tau_base", w, NUM),
                                       _get(i, "threshold", w, NUM)))
        elif kind == "spikes":
            times = _get(i, "spike_times", w, (list,), [])
            if not all(isinstance(r, list) and all(isinstance(t, NUM) and not isinstance(t, bool) for t in r)
                       for r in times):
                raise RankorderError(f"{w}.spike_times must be a list of lists of numbers")
            inputs.append(SpikeInput(_get(i, "name", w, (str,)), _get(i, "size", w, (int,)),
                                     tuple(tuple(r) for r in times)))
        else:
            raise RankorderError(f"{w}.kind must be 'latency' or 'spikes', got {kind!r}")
    projs = []
    for k, p in enumerate(_get(d, "projections", "network", (list,), [])):
        w = f"projections[{k}]"
        shape = _get(p, "shape", w, (list,))
        if len(shape) != 2 or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 1 for s in shape):
            raise RankorderError(f"{w}.shape must be two positive integers, got {shape!r}")
        shape = (shape[0], shape[1])
        weights = _get(p, "weights", w, NUM + (list,))
        connector = _get(p, "connector", w, (str,))
        mask = None
        if connector == "explicit":
            syn = np.asarray(_get(p, "synapses", w, (list,)), dtype=int).reshape(-1, 2)
            if syn.size and (syn.min() < 0 or np.any(syn.max(axis=0) >= shape)):
                raise RankorderError(f"{w}.synapses index outside shape {shape}")
            mask = np.zeros(shape, dtype=bool)
            mask[syn[:, 0], syn[:, 1]] = True
        plasticity = None
        if "plasticity" in p:
            s = _get(p, "plasticity", w, (dict,))
            if _get(s, "rule", f"{w}.plasticity", (str,)) != "stdp":
                raise RankorderError(f"{w}.plasticity.rule must be 'stdp', got {s.get('rule')!r}")
            plasticity = STDP(*(_get(s, f, f"{w}.plasticity", NUM)
                                for f in ("A_plus", "A_minus", "tau_plus", "tau_minus", "w_min", "w_max")))
        projs.append(Projection(_get(p, "name", w, (str,)), _get(p, "pre", w, (str,)), _get(p, "post", w, (str,)),
                                connector, np.broadcast_to(np.asarray(weights, dtype=float), shape),
                                _get(p, "delay", w, (int,), 1), _get(p, "sign", w, (str,), "excitatory"),
                                plasticity, mask))
    readout = None
    if "readout" in d:
        r = _get(d, "readout", "network", (dict,))
        readout = Readout(_get(r, "population", "readout", (str,)), _get(r, "lam", "readout", NUM),
                          _get(r, "contact_period", "readout", NUM), _get(r, "rule", "readout", (str,)),
                          _get(r, "tie", "readout", (str,)))
    meta = _get(d, "metadata", "network", (dict,), {})
    return Network(tuple(pops), tuple(inputs), tuple(projs), readout, _get(d, "dt", "network", NUM),
                   _get(d, "name", "network", (str,), "network"), tuple(meta.items()))


def save(net: Network, path: str | Path) -> Path:
    return io.write_text(path, json.dumps(to_dict(net), indent=1) + "\n")


def load(path: str | Path) -> Network:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise RankorderError(f"cannot read network file {str(path)!r}: {e.strerror}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise RankorderError(f"network file {str(path)!r} is not valid JSON: {e.msg} at line {e.lineno}") from None
    try:
        return from_dict(data)
    except RankorderError as e:
        raise RankorderError(f"network file {str(path)!r}: {e}") from None
