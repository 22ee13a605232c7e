"""NIR 1.0 export and import of a (trained) network: ``rankorder export --target nir`` / ``rankorder import nir``.

The graph is the inference network with frozen weights:

- each input -> ``nir.Input``; each LIF population -> ``nir.CubaLIF`` whose
  continuous time constants are the discrete decays' equivalents
  (``tau = -dt / ln(1 - d)``; ``d = 0`` -> ``inf``, ``d = 1`` -> ``0``),
  ``v_threshold = vth``, ``v_reset = 0``, ``r = 1``, ``v_leak = 0``;
- each projection -> ``nir.Linear`` (signed weights, NIR's (post, pre) layout)
  followed, when its delay is more than the one step every hop takes, by a
  ``nir.Delay`` of the extra steps in seconds;
- the readout population also feeds ``nir.Output``.

NIR leaves discretisation, reset and plasticity to each backend, so every
node also carries the exact discrete parameters in its metadata (``du``,
``dv``, ``bias``, ``refractory``, ``reset_interval``, ``reset_offset``, the
connector, the synapse mask, the STDP rule, which NIR has no node for). The
importer prefers that metadata, so a graph written here reads back into the
same network; a foreign graph's CubaLIF/LIF/Linear/Affine/Delay/Input/Output
nodes are read from their NIR parameters, and any other node is refused by
name.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from rankorder import io
from rankorder.errors import BackendUnavailable, RankorderError
from rankorder.model import LIF, STDP, LatencyInput, Network, Projection, Readout, SpikeInput

GRAPH_FILE = "network.nir"
OUTPUT = "output"


def _nir():
    try:
        import nir
    except ImportError:
        raise BackendUnavailable("NIR export/import needs the package 'nir': pip install nir") from None
    return nir


def _tau(d: float, dt: float) -> float:
    if d <= 0.0:
        return math.inf
    if d >= 1.0:
        return 0.0
    return -dt / math.log(1.0 - d)


def _decay(tau: float, dt: float) -> float:
    if not math.isfinite(tau):
        return 0.0
    if tau <= 0.0:
        return 1.0
    return 1.0 - math.exp(-dt / tau)


def _meta(**kw) -> dict:
    return {"rankorder": json.dumps(kw)}


def _read_meta(node) -> dict | None:
    m = getattr(node, "metadata", None) or {}
    raw = m.get("rankorder")
    if raw is None:
        return None
    if isinstance(raw, bytes):
        raw = raw.decode()
    try:
        return json.loads(str(raw))
    except json.JSONDecodeError as e:
        raise RankorderError(f"NIR node metadata 'rankorder' is not valid JSON: {e}") from None


def to_graph(net: Network):
    """The network as a ``nir.NIRGraph`` (frozen weights; discrete parameters in metadata)."""
    nir = _nir()
    nodes, edges = {}, []
    for i in net.inputs:
        if isinstance(i, LatencyInput):
            m = dict(kind="latency", contact_period=i.contact_period, tau_base=i.tau_base, threshold=i.threshold)
        else:
            m = dict(kind="spikes", spike_times=[list(r) for r in i.spike_times])
        nodes[i.name] = nir.Input(input_type={"input": np.array([i.size])}, metadata=_meta(**m))
    for p in net.populations:
        n = p.size
        nodes[p.name] = nir.CubaLIF(
            tau_syn=np.full(n, _tau(p.du, net.dt)), tau_mem=np.full(n, _tau(p.dv, net.dt)), r=np.ones(n),
            v_leak=np.zeros(n), v_threshold=np.full(n, p.vth), v_reset=np.zeros(n), w_in=np.ones(n),
            metadata=_meta(du=p.du, dv=p.dv, bias=p.bias.tolist(), refractory=p.refractory,
                           reset_interval=p.reset_interval, reset_offset=p.reset_offset))
    for pr in net.projections:
        m = dict(connector=pr.connector, sign=pr.sign, delay=pr.delay,
                 synapses=np.argwhere(pr.mask).tolist() if pr.connector == "explicit" else None)
        if pr.plasticity is not None:
            s = pr.plasticity
            m["plasticity"] = dict(rule="stdp", A_plus=s.A_plus, A_minus=s.A_minus, tau_plus=s.tau_plus,
                                   tau_minus=s.tau_minus, w_min=s.w_min, w_max=s.w_max)
        nodes[pr.name] = nir.Linear(weight=np.ascontiguousarray(pr.signed_weights.T), metadata=_meta(**m))
        edges.append((pr.pre, pr.name))
        if pr.delay > 1:
            dname = f"{pr.name}.delay"
            nodes[dname] = nir.Delay(delay=np.full(pr.shape[1], (pr.delay - 1) * net.dt))
            edges += [(pr.name, dname), (dname, pr.post)]
        else:
            edges.append((pr.name, pr.post))
    meta = dict(format="rankorder-nir", name=net.name, dt=net.dt, metadata=dict(net.metadata),
                order=[x.name for x in net.inputs + net.populations + net.projections])
    if net.readout is not None:
        r = net.readout
        nodes[OUTPUT] = nir.Output(output_type={"output": np.array([net.size(r.population)])})
        edges.append((r.population, OUTPUT))
        meta["readout"] = dict(population=r.population, lam=r.lam, contact_period=r.contact_period, rule=r.rule,
                               tie=r.tie)
    return nir.NIRGraph(nodes=nodes, edges=edges, metadata=_meta(**meta))


def export(network: Network, out: str | Path, source=None) -> Path:
    """Write ``out/network.nir`` (HDF5) and ``out/nir.json`` (what is in it)."""
    nir = _nir()
    out = Path(out)
    graph = to_graph(network)
    path = io.atomic_write(out / GRAPH_FILE, lambda p: nir.write(p, graph))
    kinds: dict[str, int] = {}
    for node in graph.nodes.values():
        kinds[type(node).__name__] = kinds.get(type(node).__name__, 0) + 1
    io.write_json(out / "nir.json", {
        "graph": GRAPH_FILE, "nir_version": getattr(nir, "__version__", "unknown"), "network": network.name,
        "source": str(source) if source is not None else None, "nodes": kinds, "edges": len(graph.edges),
        "weights": "frozen (the network's current weights)",
        "plasticity": "not representable in NIR 1.0; STDP parameters are in the Linear nodes' metadata",
    })
    return path


# import -----------------------------------------------------------------------------------------------

SUPPORTED = ("Input", "Output", "CubaLIF", "LIF", "Linear", "Affine", "Delay")


def from_graph(graph, dt: float | None = None) -> Network:
    """A ``nir.NIRGraph`` -> Network (the subset we can represent; anything else is refused by name)."""
    nir = _nir()
    gmeta = _read_meta(graph) or {}
    dt = float(dt if dt is not None else gmeta.get("dt", 0.001))
    for name, node in graph.nodes.items():
        kind = type(node).__name__
        if kind not in SUPPORTED:
            raise RankorderError(f"NIR node {name!r} is a {kind}, which rankorder cannot represent "
                                 f"(supported: {', '.join(SUPPORTED)})")
    succ: dict[str, list[str]] = {}
    pred: dict[str, list[str]] = {}
    for a, b in graph.edges:
        if a not in graph.nodes or b not in graph.nodes:
            raise RankorderError(f"NIR edge ({a!r}, {b!r}) names a node that is not in the graph")
        succ.setdefault(a, []).append(b)
        pred.setdefault(b, []).append(a)

    def one(d, name, what):
        got = d.get(name, [])
        if len(got) != 1:
            raise RankorderError(f"NIR node {name!r} must have exactly one {what}, got {got}")
        return got[0]

    inputs, pops, projs = [], [], []
    for name, node in graph.nodes.items():
        m = _read_meta(node) or {}
        if isinstance(node, nir.Input):
            size = int(np.prod(np.asarray(next(iter(node.input_type.values())))))
            if m.get("kind") == "latency":
                inputs.append(LatencyInput(name, size, m["contact_period"], m["tau_base"], m["threshold"]))
            else:
                inputs.append(SpikeInput(name, size, tuple(tuple(r) for r in m.get("spike_times", []))))
        elif isinstance(node, (nir.CubaLIF, nir.LIF)):
            vth = np.atleast_1d(np.asarray(node.v_threshold, float))
            size = vth.size
            if m:
                pops.append(LIF(name, size, m["du"], m["dv"], float(vth[0]), np.asarray(m["bias"]),
                                m["refractory"], m["reset_interval"], m["reset_offset"]))
                continue
            if np.ptp(vth) != 0:
                raise RankorderError(f"NIR node {name!r}: per-neuron thresholds are not representable")
            for field in ("v_leak", "v_reset"):
                val = getattr(node, field, None)
                if val is not None and np.any(np.asarray(val) != 0):
                    raise RankorderError(f"NIR node {name!r}: non-zero {field} is not representable")
            if np.any(np.asarray(node.r) != 1) or np.any(np.asarray(getattr(node, "w_in", 1.0)) != 1):
                raise RankorderError(f"NIR node {name!r}: r and w_in other than 1 are not representable")
            tau_syn = np.atleast_1d(np.asarray(node.tau_syn, float)) if isinstance(node, nir.CubaLIF) else [0.0]
            tau_mem = np.atleast_1d(np.asarray(node.tau_mem, float))
            if np.ptp(tau_syn) != 0 or np.ptp(tau_mem) != 0:
                raise RankorderError(f"NIR node {name!r}: per-neuron time constants are not representable")
            pops.append(LIF(name, size, _decay(float(tau_syn[0]), dt), _decay(float(tau_mem[0]), dt), float(vth[0])))
    for name, node in graph.nodes.items():
        if not isinstance(node, (nir.Linear, nir.Affine)):
            continue
        m = _read_meta(node) or {}
        if isinstance(node, nir.Affine) and np.any(np.asarray(node.bias) != 0):
            raise RankorderError(f"NIR node {name!r}: an Affine with a non-zero bias is not representable")
        pre = one(pred, name, "predecessor")
        post = one(succ, name, "successor")
        delay = 1
        if isinstance(graph.nodes[post], nir.Delay):
            d = np.asarray(graph.nodes[post].delay, float)
            steps = np.rint(d / dt)
            if np.ptp(steps) != 0 or not np.allclose(steps * dt, d, rtol=1e-9, atol=1e-12):
                raise RankorderError(f"NIR node {post!r}: delays must be one whole number of steps, got {d.tolist()}")
            delay = 1 + int(steps.flat[0])
            post = one(succ, post, "successor")
        w = np.asarray(node.weight, float).T  # NIR: (post, pre)
        if "sign" in m:
            sign = m["sign"]
        elif np.all(w >= 0):
            sign = "excitatory"
        elif np.all(w <= 0):
            sign = "inhibitory"
        else:
            raise RankorderError(f"NIR node {name!r}: mixed-sign weights; rankorder projections have one sign")
        mag = np.abs(w)
        connector, mask = m.get("connector"), None
        if connector is None:
            connector = "all_to_all" if np.all(mag != 0) else "explicit"
        if connector == "explicit":
            mask = np.zeros(mag.shape, dtype=bool)
            syn = m.get("synapses")
            if syn is None:
                mask = mag != 0
            elif syn:
                syn = np.asarray(syn, int).reshape(-1, 2)
                mask[syn[:, 0], syn[:, 1]] = True
        plasticity = None
        if m.get("plasticity"):
            s = dict(m["plasticity"])
            s.pop("rule", None)
            plasticity = STDP(**s)
        if "delay" in m and m["delay"] != delay:
            raise RankorderError(f"NIR node {name!r}: metadata delay {m['delay']} disagrees with the graph's {delay}")
        projs.append(Projection(name, pre, post, connector, mag, delay=delay, sign=sign, plasticity=plasticity,
                                mask=mask))
    order = {n: k for k, n in enumerate(gmeta.get("order", []))}
    for items in (inputs, pops, projs):  # HDF5 stores nodes by name: restore the network's order
        items.sort(key=lambda x: (order.get(x.name, len(order)), x.name))
    readout = None
    if "readout" in gmeta:
        readout = Readout(**gmeta["readout"])
    return Network(tuple(pops), tuple(inputs), tuple(projs), readout, dt=dt, name=gmeta.get("name", "nir"),
                   metadata=tuple(dict(gmeta.get("metadata", {})).items()))


def load(path: str | Path, dt: float | None = None) -> Network:
    nir = _nir()
    path = Path(path)
    if not path.is_file():
        raise RankorderError(f"no such NIR file: {str(path)!r}")
    try:
        graph = nir.read(path)
    except (OSError, KeyError, ValueError) as e:
        raise RankorderError(f"{str(path)!r} is not a readable NIR graph: {e}") from None
    return from_graph(graph, dt)
