"""``rankorder import nir``: a NIR graph -> Network, the subset rankorder can represent, anything else refused.

NIR's own fields are the truth (encoding.decode_lif); the ``rankorder`` metadata of a graph written here
adds what NIR cannot say (schema.KEYS) and the exact floats of du, dv and bias, which must agree with the
NIR fields. Every refusal is a RankorderError naming the node, the field and the value.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from rankorder.deploy.nir import encoding, schema
from rankorder.deploy.nir.library import nir_module
from rankorder.errors import RankorderError
from rankorder.model import LIF, STDP, LatencyInput, Network, Projection, Readout, SpikeInput
from rankorder.model import fileformat

SUPPORTED = ("Input", "Output", "CubaLIF", "LIF", "Linear", "Affine", "Delay")
#: longest delay line accepted (steps): a longer one is almost surely a unit mistake (10 s at dt = 1 ms)
MAX_DELAY_STEPS = 10_000
MAX_NEURONS = 10_000_000


def _size(shape, name: str) -> int:
    try:
        dims = [int(d) for d in np.atleast_1d(np.asarray(shape)).reshape(-1)]
    except (TypeError, ValueError):
        raise RankorderError(f"NIR node {name!r}: its type is not a shape, got {shape!r}") from None
    n = math.prod(dims)
    if not dims or min(dims) < 1 or n > MAX_NEURONS:
        raise RankorderError(f"NIR node {name!r}: size {dims} must be positive and at most {MAX_NEURONS}")
    return n


def _agree(meta_value, nir_value, name: str, field: str) -> None:
    a, b = np.asarray(meta_value, float), np.asarray(nir_value, float)
    if a.shape != b.shape and a.size != 1:
        raise RankorderError(f"NIR node {name!r}: metadata {field} has {a.size} values, the node {b.size}")
    if not np.allclose(a, b, rtol=1e-6, atol=1e-12):
        raise RankorderError(f"NIR node {name!r}: metadata {field} = {a.reshape(-1)[0]} disagrees with the NIR "
                             f"fields' {b.reshape(-1)[0]}")


def _population(node, name: str, dt: float, nir, model_name: str):
    d = encoding.decode_lif(node, name, dt, isinstance(node, nir.CubaLIF))
    m = schema.read(node, name)
    bias, du, dv, extra = d["bias"], d["du"], d["dv"], {}
    if m is not None:
        schema.check(m, "population", f"NIR node {name!r}")
        _agree(m["du"], du, name, "du")
        _agree(m["dv"], dv, name, "dv")
        _agree(m["bias"], bias, name, "bias")
        _agree(d["gain"], np.ones_like(d["gain"]), name, "input gain (w_in dt/tau_syn) (r dt/tau_mem)")
        du, dv, bias, d["gain"] = m["du"], m["dv"], np.asarray(m["bias"], float), np.ones_like(d["gain"])
        extra = dict(refractory=m["refractory"], reset_interval=m["reset_interval"], reset_offset=m["reset_offset"])
    return LIF(model_name, d["size"], du, dv, d["vth"], bias, **extra), d["gain"]


def _input(node, name: str):
    size = _size(next(iter(node.input_type.values()), None) if isinstance(node.input_type, dict) else None, name)
    m = schema.read(node, name)
    if m is None:
        return SpikeInput(name, size)
    kind = m.get("kind")
    if kind not in ("latency", "spikes"):
        raise RankorderError(f"NIR node {name!r}: metadata kind must be 'latency' or 'spikes', got {kind!r}")
    schema.check(m, f"input:{kind}", f"NIR node {name!r}")
    if kind == "latency":
        return LatencyInput(m["name"], size, m["contact_period"], m["tau_base"], m["threshold"])
    return SpikeInput(m["name"], size, tuple(tuple(r) for r in m["spike_times"]))


def _mask(m: dict, shape: tuple[int, int], name: str) -> np.ndarray:
    syn = m["synapses"]
    mask = np.zeros(shape, dtype=bool)
    try:
        syn = np.asarray(syn, dtype=float).reshape(-1, 2)
    except (TypeError, ValueError):
        raise RankorderError(f"NIR node {name!r}: metadata synapses must be (pre, post) index pairs") from None
    if syn.size and (np.any(syn != np.rint(syn)) or syn.min() < 0 or np.any(syn.max(axis=0) >= shape)):
        bad = syn[(syn != np.rint(syn)).any(axis=1) | (syn < 0).any(axis=1) | (syn >= shape).any(axis=1)][0]
        raise RankorderError(f"NIR node {name!r}: metadata synapse {bad.tolist()} is outside the weight matrix "
                             f"(pre < {shape[0]}, post < {shape[1]})")
    s = syn.astype(np.int64)
    mask[s[:, 0], s[:, 1]] = True
    return mask


def from_graph(graph, dt: float | None = None) -> Network:
    """A ``nir.NIRGraph`` -> Network."""
    nir = nir_module()
    if not isinstance(getattr(graph, "nodes", None), dict) or not graph.nodes:
        raise RankorderError("the NIR graph has no nodes")
    gmeta = schema.read(graph, "graph") or {}
    if gmeta:
        schema.check(gmeta, "graph", "NIR graph")
        if gmeta["format"] != schema.FORMAT:
            raise RankorderError(f"NIR graph: metadata format must be {schema.FORMAT!r}, got {gmeta['format']!r}")
        if gmeta.get("profile", "default") != "default":
            raise RankorderError(f"NIR graph: written for {gmeta['profile']!r} (export --nir-profile "
                                 f"{gmeta['profile']}), one recurrent layer; import a graph exported without a profile")
    dt = dt if dt is not None else gmeta.get("dt", 0.001)
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not (0 < dt <= 1.0):
        raise RankorderError(f"NIR graph: dt must be a number in (0, 1] s, got {dt!r}")
    dt = float(dt)
    for name, node in graph.nodes.items():
        if type(node).__name__ not in SUPPORTED:
            raise RankorderError(f"NIR node {name!r} is a {type(node).__name__}, which rankorder cannot represent "
                                 f"(supported: {', '.join(SUPPORTED)})")
    succ: dict[str, list[str]] = {}
    pred: dict[str, list[str]] = {}
    for e in graph.edges:
        if len(e) != 2 or e[0] not in graph.nodes or e[1] not in graph.nodes:
            raise RankorderError(f"NIR edge {tuple(e)!r} names a node that is not in the graph")
        succ.setdefault(e[0], []).append(e[1])
        pred.setdefault(e[1], []).append(e[0])
    kinds = {name: type(node).__name__ for name, node in graph.nodes.items()}
    allowed = {"Input": {"Linear", "Affine"}, "Linear": {"Delay", "CubaLIF", "LIF"},
               "Affine": {"Delay", "CubaLIF", "LIF"}, "Delay": {"CubaLIF", "LIF"},
               "CubaLIF": {"Linear", "Affine", "Output"}, "LIF": {"Linear", "Affine", "Output"}, "Output": set()}
    for a, bs in succ.items():
        for b in bs:
            if kinds[b] not in allowed[kinds[a]]:
                raise RankorderError(f"NIR edge ({a!r}, {b!r}): a {kinds[a]} cannot feed a {kinds[b]} in a rankorder "
                                     f"network (a projection is Linear [Delay] between inputs and populations)")

    inputs, pops, gains, model_name = [], [], {}, {}
    for name, node in graph.nodes.items():
        if kinds[name] == "Input":
            i = _input(node, name)
            inputs.append(i)
            model_name[name] = i.name
        elif kinds[name] in ("CubaLIF", "LIF"):
            model_name[name] = name
            p, gains[name] = _population(node, name, dt, nir, name)
            pops.append(p)
    if not pops:
        raise RankorderError("the NIR graph has no CubaLIF or LIF node: no population to import")
    projs = [_projection(graph, name, node, dt, pred, succ, model_name, gains)
             for name, node in graph.nodes.items() if kinds[name] in ("Linear", "Affine")]
    order = {n: k for k, n in enumerate(gmeta.get("order", []) or [])}
    for items in (inputs, pops, projs):  # HDF5 stores nodes by name: restore the network's order
        items.sort(key=lambda x: (order.get(x.name, len(order)), x.name))
    readout = None
    if gmeta.get("readout") is not None:
        r = gmeta["readout"]
        if not isinstance(r, dict):
            raise RankorderError(f"NIR graph: metadata readout must be an object, got {r!r}")
        readout = Readout(**schema.check(r, "readout", "NIR graph readout"))
    meta = gmeta.get("metadata", {}) or {}
    if not isinstance(meta, dict):
        raise RankorderError(f"NIR graph: metadata 'metadata' must be an object, got {type(meta).__name__}")
    return Network(tuple(pops), tuple(inputs), tuple(projs), readout, dt=dt, name=gmeta.get("name", "nir"),
                   metadata=tuple(meta.items()))


def _sole_neighbour(neighbours: dict, name: str, what: str) -> str:
    """The one predecessor or successor (``what``) of node ``name`` in ``neighbours`` (node -> its list of them)."""
    got = neighbours.get(name, [])
    if len(got) != 1:
        raise RankorderError(f"NIR node {name!r} must have exactly one {what}, got {got}")
    return got[0]


def _projection(graph, name, node, dt, pred, succ, model_name, gains) -> Projection:
    nir = nir_module()
    m = schema.read(node, name)
    if m is not None:
        schema.check(m, "projection", f"NIR node {name!r}")
    pre = _sole_neighbour(pred, name, "predecessor")
    post = _sole_neighbour(succ, name, "successor")
    delay = 1
    if isinstance(graph.nodes[post], nir.Delay):
        d = np.atleast_1d(np.asarray(graph.nodes[post].delay, float))
        steps = np.rint(d / dt)
        if not np.all(np.isfinite(d)) or np.any(d < 0) or np.any(steps != steps.flat[0]) \
                or not np.allclose(steps * dt, d, rtol=1e-9, atol=1e-12):
            raise RankorderError(f"NIR node {post!r}: delays must be one whole number of steps of {dt} s, got "
                                 f"{d.tolist()[:4]}")
        if steps.flat[0] + 1 > MAX_DELAY_STEPS:
            raise RankorderError(f"NIR node {post!r}: delay {d.flat[0]} s is {int(steps.flat[0]) + 1} steps, more "
                                 f"than {MAX_DELAY_STEPS}")
        delay = 1 + int(steps.flat[0])
        post = _sole_neighbour(succ, post, "successor")
    w = np.asarray(node.weight, float)  # NIR: (post, pre)
    shape = (graph.nodes[post].v_threshold.size, _pre_size(graph.nodes[pre], pre, nir))
    if w.ndim != 2 or w.shape != shape:
        raise RankorderError(f"NIR node {name!r}: weight has shape {list(w.shape)}, {pre!r} -> {post!r} needs "
                             f"{list(shape)} (post, pre)")
    if not np.all(np.isfinite(w)):
        raise RankorderError(f"NIR node {name!r}: weights must be finite")
    if isinstance(node, nir.Affine):
        b = np.atleast_1d(np.asarray(node.bias, float)).reshape(-1)
        if b.size != shape[0]:
            raise RankorderError(f"NIR node {name!r}: Affine bias has {b.size} values, its output has {shape[0]}")
        if np.any(b != 0):
            raise RankorderError(f"NIR node {name!r}: an Affine with a non-zero bias is not representable (put the "
                                 f"bias in the population's v_leak)")
    w = (w * gains[post][:, None]).T
    if m is not None:
        sign = m["sign"]
        if sign not in ("excitatory", "inhibitory"):
            raise RankorderError(f"NIR node {name!r}: metadata sign must be 'excitatory' or 'inhibitory', got {sign!r}")
        if np.any(w * (1 if sign == "excitatory" else -1) < 0):
            raise RankorderError(f"NIR node {name!r}: weights of the wrong sign for a {sign} projection")
    elif np.all(w >= 0):
        sign = "excitatory"
    elif np.all(w <= 0):
        sign = "inhibitory"
    else:
        raise RankorderError(f"NIR node {name!r}: mixed-sign weights; rankorder projections have one sign")
    mag = np.abs(w)
    connector = m["connector"] if m is not None else ("all_to_all" if np.all(mag != 0) else "explicit")
    mask = None
    if connector == "explicit":
        mask = _mask(m, mag.shape, name) if m is not None and m["synapses"] is not None else mag != 0
    plasticity = None
    if m is not None and m.get("plasticity"):
        s = schema.check(dict(m["plasticity"]), "plasticity", f"NIR node {name!r} plasticity")
        if s.pop("rule") != "stdp":
            raise RankorderError(f"NIR node {name!r}: plasticity rule must be 'stdp'")
        plasticity = STDP(**s)
    if m is not None and m["delay"] != delay:
        raise RankorderError(f"NIR node {name!r}: metadata delay {m['delay']} disagrees with the graph's {delay}")
    return Projection(name, model_name[pre], post, connector, mag, delay=delay, sign=sign, plasticity=plasticity,
                      mask=mask)


def _pre_size(node, name: str, nir) -> int:
    if isinstance(node, nir.Input):
        return _size(next(iter(node.input_type.values()), None), name)
    return np.atleast_1d(np.asarray(node.v_threshold)).size


FOREIGN_ERRORS = (AssertionError, AttributeError, TypeError, ValueError, KeyError, IndexError, OverflowError,
                  RecursionError, UnicodeError)


def load(path: str | Path, dt: float | None = None) -> Network:
    nir = nir_module()
    path = Path(path)
    if not path.is_file():
        raise RankorderError(f"no such NIR file: {str(path)!r}")
    try:
        graph = nir.read(path)
    except (OSError, *FOREIGN_ERRORS) as e:  # h5py's and nir's own errors on a file that is not a NIR graph
        raise RankorderError(f"{str(path)!r} is not a readable NIR graph: {type(e).__name__}: "
                             f"{str(e).splitlines()[0] if str(e) else ''}") from None
    try:
        with np.errstate(all="ignore"):  # a foreign file's inf/NaN are refused by name, not warned about
            net = from_graph(graph, dt)
        fileformat.from_dict(fileformat.to_dict(net))  # held to the network file's limits: what imports, saves
        return net
    except RankorderError as e:
        raise RankorderError(f"{str(path)!r}: {e}") from None
    except FOREIGN_ERRORS as e:  # a field of the wrong type deep in a node: the file's fault, named
        raise RankorderError(f"{str(path)!r}: NIR graph with a malformed field: {type(e).__name__}: "
                             f"{str(e).splitlines()[0] if str(e) else ''}") from None
