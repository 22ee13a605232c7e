"""The network file: JSON with a schema version, read without executing anything.

Floats are written with Python's ``repr``, which round-trips exactly, so
``load(save(net)) == net``. Weights that share one value are written as that
number. Schema 2 writes what a projection stores: ``all_to_all`` a (pre,
post) matrix, ``one_to_one`` one weight per neuron, ``explicit`` its
``synapses`` as ``[pre, post]`` pairs (sorted) and one weight per synapse.
Schema 1 (dense (pre, post) weights for every connector) is still read.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from rankorder import io
from rankorder.errors import RankorderError
from rankorder.model import _schema as S
from rankorder.model.network import Network, Readout
from rankorder.model.populations import LIF, LatencyInput, SpikeInput
from rankorder.model.projections import STDP, Projection

SCHEMA_VERSION = 2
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
        w = pr.synapse_weights
        u = _uniform(w)
        if u is None:
            u = pr.weights.tolist() if pr.connector == "all_to_all" else w.tolist()  # all_to_all: a view
        d: dict[str, Any] = {"name": pr.name, "pre": pr.pre, "post": pr.post, "connector": pr.connector,
                             "shape": list(pr.shape), "delay": pr.delay, "sign": pr.sign, "weights": u}
        if pr.connector == "explicit":
            pre_i, post_i, _ = pr.synapses()
            d["synapses"] = np.stack([pre_i, post_i], axis=1).tolist()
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


def _population(p: Any, w: str) -> LIF:
    S.fields(p, "population", w)
    size = S.integer(p, "size", w, 1, S.MAX_SIZE)
    interval = S.integer(p, "reset_interval", w, 0, S.MAX_STEPS, default=0)
    offset = S.integer(p, "reset_offset", w, 0, max(interval - 1, 0), default=0)
    if offset and not interval:
        raise RankorderError(f"{w}.reset_offset is {offset}, but there is no reset_interval to offset")
    return LIF(S.text(p, "name", w), size, S.number(p, "du", w, 0.0, 1.0), S.number(p, "dv", w, 0.0, 1.0),
               S.number(p, "vth", w, -S.MAGNITUDE, S.MAGNITUDE),
               S.scalar_or_values(p, "bias", w, (size,), -S.MAGNITUDE, S.MAGNITUDE),
               S.integer(p, "refractory", w, 0, S.MAX_STEPS, default=0), interval, offset)


def _input(i: Any, w: str):
    kind = i.get("kind") if isinstance(i, dict) else None
    if kind == "latency":
        S.fields(i, "latency input", w)
        return LatencyInput(S.text(i, "name", w), S.integer(i, "size", w, 1, S.MAX_SIZE),
                            S.number(i, "contact_period", w, 0.0, S.LONGEST, lo_open=True),
                            S.number(i, "tau_base", w, 0.0, S.LONGEST, lo_open=True),
                            S.number(i, "threshold", w, 0.0, S.MAGNITUDE))
    if kind == "spikes":
        S.fields(i, "spike input", w)
        size = S.integer(i, "size", w, 1, S.MAX_SIZE)
        times = i.get("spike_times", [])
        if not isinstance(times, list) or not all(isinstance(r, list) for r in times):
            raise RankorderError(f"{w}.spike_times must be a list of lists of numbers")
        rows = tuple(tuple(S.values(r, f"{w}.spike_times[{n}]", (len(r),), 0.0, S.LONGEST).tolist())
                     for n, r in enumerate(times))
        return SpikeInput(S.text(i, "name", w), size, rows)
    raise RankorderError(f"{w}.kind must be 'latency' or 'spikes', got {kind!r}")


def _projection(p: Any, w: str, sizes: dict[str, int], version: int) -> Projection:
    S.fields(p, "projection", w)
    pre, post, connector = S.text(p, "pre", w), S.text(p, "post", w), S.text(p, "connector", w)
    shape = p["shape"]
    if not (isinstance(shape, list) and len(shape) == 2 and all(isinstance(s, int) and not isinstance(s, bool)
                                                                 and 1 <= s <= S.MAX_SIZE for s in shape)):
        raise RankorderError(f"{w}.shape must be two integers in [1, {S.MAX_SIZE:g}], got {shape!r}")
    shape = (shape[0], shape[1])
    for end, name in (("pre", pre), ("post", post)):
        if name not in sizes:
            raise RankorderError(f"{w}.{end}: unknown population or input {name!r}; known: {', '.join(sizes)}")
    if shape != (sizes[pre], sizes[post]):
        raise RankorderError(f"{w}.shape is {list(shape)}, but {pre!r} -> {post!r} has sizes "
                             f"[{sizes[pre]}, {sizes[post]}]")
    synapses = None
    if connector == "explicit":
        if "synapses" not in p:
            raise RankorderError(f"{w}: missing field 'synapses' (an explicit connector lists its synapses)")
        syn = S.index_pairs(p["synapses"], f"{w}.synapses", shape)
        synapses = (syn[:, 0], syn[:, 1])
    elif "synapses" in p:
        raise RankorderError(f"{w}.synapses is only for connector 'explicit', got connector {connector!r}")
    if version == 1:  # dense (pre, post) weights for every connector
        weights = S.scalar_or_values(p, "weights", w, shape, 0.0, S.MAGNITUDE)
        if synapses is not None and not isinstance(weights, float):
            weights = weights[syn[:, 0], syn[:, 1]]
    else:  # what the projection stores: see to_dict
        per = {"one_to_one": (shape[0],), "explicit": (len(syn),) if synapses is not None else ()}
        weights = S.scalar_or_values(p, "weights", w, per.get(connector, shape), 0.0, S.MAGNITUDE)
    plasticity = None
    if "plasticity" in p:
        s, ws = S.fields(p["plasticity"], "plasticity", f"{w}.plasticity"), f"{w}.plasticity"
        if S.text(s, "rule", ws) != "stdp":
            raise RankorderError(f"{ws}.rule must be 'stdp', got {s['rule']!r}")
        amp = [S.number(s, f, ws, 0.0, S.MAGNITUDE) for f in ("A_plus", "A_minus")]
        tau = [S.number(s, f, ws, 0.0, S.LONGEST, lo_open=True) for f in ("tau_plus", "tau_minus")]
        bounds = [S.number(s, f, ws, 0.0, S.MAGNITUDE) for f in ("w_min", "w_max")]
        plasticity = STDP(*amp, *tau, *bounds)
    return Projection(S.text(p, "name", w), pre, post, connector, weights,
                      S.integer(p, "delay", w, 1, S.MAX_STEPS, default=1),
                      S.text(p, "sign", w, default="excitatory"), plasticity, shape=shape, synapses=synapses)


def _estimate(d: dict, where: str) -> None:
    """Refuse, before allocating, a network whose neurons and synapses would not fit (rankorder.budget)."""
    from rankorder import budget

    neurons = sum(p.get("size", 0) for p in d["populations"] if isinstance(p, dict) and isinstance(p.get("size"), int))
    synapses = listed = 0
    for p in d.get("projections", []):
        shape = p.get("shape") if isinstance(p, dict) else None
        if not (isinstance(shape, list) and len(shape) == 2 and all(isinstance(s, int) and s > 0 for s in shape)):
            continue
        if p.get("connector") == "explicit" and isinstance(p.get("synapses"), list):
            synapses += len(p["synapses"])
            listed += len(p["synapses"])
        elif p.get("connector") == "one_to_one":
            synapses += min(shape)
        else:  # all_to_all (a dense weight list in the file is bounded by the file's own size)
            synapses += shape[0] * shape[1]
    budget.check(f"{where} ({neurons:,} neurons, {synapses:,} synapses)",
                 budget.network_bytes(neurons, synapses, listed))


def from_dict(d: dict[str, Any]) -> Network:
    """A network from the parsed file; every field checked for type and range, unknown fields refused."""
    if not isinstance(d, dict):
        raise RankorderError(f"network file must hold a JSON object, got {type(d).__name__}")
    if d.get("format") != FORMAT:
        raise RankorderError(f"not a rankorder network file: format is {d.get('format')!r}, expected {FORMAT!r}")
    version = S.integer(d, "schema_version", "network", 0, 2**31)
    if version > SCHEMA_VERSION:
        raise RankorderError(f"network file has schema_version {version}, newer than this rankorder supports "
                             f"({SCHEMA_VERSION}); upgrade rankorder to read it")
    if version < 1:
        raise RankorderError(f"network file has an invalid schema_version {version}")
    S.fields(d, "network", "network")
    for key in ("populations", "inputs", "projections"):
        if not isinstance(d.get(key, []), list):
            raise RankorderError(f"network.{key} must be a list, got {S._kind(d[key])}")
    _estimate(d, "the network")
    dt = S.number(d, "dt", "network", *S.DT_RANGE)
    pops = [_population(p, f"populations[{k}]") for k, p in enumerate(d["populations"])]
    inputs = [_input(i, f"inputs[{k}]") for k, i in enumerate(d.get("inputs", []))]
    sizes = {p.name: p.size for p in pops} | {i.name: i.size for i in inputs}
    projs = [_projection(p, f"projections[{k}]", sizes, version) for k, p in enumerate(d.get("projections", []))]
    readout = None
    if "readout" in d:
        r = S.fields(d["readout"], "readout", "readout")
        readout = Readout(S.text(r, "population", "readout"), S.number(r, "lam", "readout", 0.0, 1.0),
                          S.number(r, "contact_period", "readout", 0.0, S.LONGEST, lo_open=True),
                          S.text(r, "rule", "readout"), S.text(r, "tie", "readout"))
    meta = d.get("metadata", {})
    if not isinstance(meta, dict) or not all(isinstance(v, str) for v in meta.values()):
        raise RankorderError("network.metadata must be an object of strings")
    return Network(tuple(pops), tuple(inputs), tuple(projs), readout, dt, S.text(d, "name", "network", "network"),
                   tuple(meta.items()))


def save(net: Network, path: str | Path) -> Path:
    return io.write_text(path, json.dumps(to_dict(net), indent=1) + "\n")


def load(path: str | Path) -> Network:
    """Read a network file: strict UTF-8 JSON (:func:`rankorder.io.read_json`), then :func:`from_dict`."""
    path = Path(path)
    data = io.read_json(path, "network file")
    try:
        return from_dict(data)
    except RankorderError as e:
        raise RankorderError(f"network file {str(path)!r}: {e}") from None
