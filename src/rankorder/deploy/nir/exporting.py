"""``rankorder export --target nir``: a network (frozen weights) as a standard NIR 1.0 graph.

- each LIF population -> ``nir.CubaLIF`` whose fields make NIR's forward-Euler step equal the reference's
  (encoding.TABLE: finite taus, ``w_in``, ``r``, the bias in ``v_leak``, ``v_reset = 0``);
- each projection -> ``nir.Linear`` (signed weights, NIR's (post, pre) layout), then, when its delay is more
  than the one step every hop takes, a ``nir.Delay`` of the extra steps in seconds;
- inputs -> ``nir.Input`` named ``input`` (one input) or ``input_<name>``; the readout population (else every
  population that feeds nothing) -> ``nir.Output`` named ``output`` (one) or ``output_<name>``.

What NIR has no field for stays in the ``rankorder`` metadata (schema.KEYS): scheduled resets,
refractoriness, plasticity, the inputs' encoding, the connector and the readout. ``foreign_view`` lists
what a consumer that ignores that metadata will not see; ``export`` prints it and writes it to nir.json.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rankorder import budget, io
from rankorder.deploy.nir import encoding, schema
from rankorder.deploy.nir.library import nir_module
from rankorder.errors import RankorderError
from rankorder.model import LatencyInput, Network

GRAPH_FILE = "network.nir"


def io_names(net: Network) -> tuple[dict[str, str], dict[str, str]]:
    """Input name -> its node's name; population -> its Output node's name."""
    ins = {i.name: ("input" if len(net.inputs) == 1 else f"input_{i.name}") for i in net.inputs}
    if net.readout is not None:
        outs = [net.readout.population]
    else:
        fed = {pr.pre for pr in net.projections}
        outs = [p.name for p in net.populations if p.name not in fed]
    out_names = {p: ("output" if len(outs) == 1 else f"output_{p}") for p in outs}
    taken = {x.name for x in net.populations + net.projections} | {f"{pr.name}.delay" for pr in net.projections}
    for node in list(ins.values()) + list(out_names.values()):
        if node in taken:
            raise RankorderError(f"NIR export: the name {node!r} is the graph's input/output node; rename the "
                                 f"population or projection {node!r}")
    return ins, out_names


def to_graph(net: Network):
    """The network as a ``nir.NIRGraph`` (frozen weights)."""
    nir = nir_module()
    for pr in net.projections:
        # NIR's Linear is dense: its (post, pre) matrix and the model's dense view, refused when they would not
        # fit, before any node is made (a population's fields alone are arrays of its size)
        budget.check(f"export nir: projection {pr.name!r} as a dense NIR Linear of {pr.shape[1]:,} x "
                     f"{pr.shape[0]:,}", 16 * pr.shape[0] * pr.shape[1])
    nodes, edges = {}, []
    ins, outs = io_names(net)
    for i in net.inputs:
        if isinstance(i, LatencyInput):
            m = dict(kind="latency", name=i.name, contact_period=i.contact_period, tau_base=i.tau_base,
                     threshold=i.threshold)
        else:
            m = dict(kind="spikes", name=i.name, spike_times=[list(r) for r in i.spike_times])
        nodes[ins[i.name]] = nir.Input(input_type={"input": np.array([i.size])}, metadata=schema.dumps(**m))
    for p in net.populations:
        nodes[p.name] = nir.CubaLIF(**encoding.encode_lif(p, net.dt), metadata=schema.dumps(
            du=p.du, dv=p.dv, bias=p.bias.tolist(), refractory=p.refractory, reset_interval=p.reset_interval,
            reset_offset=p.reset_offset))
    for pr in net.projections:
        m = dict(connector=pr.connector, sign=pr.sign, delay=pr.delay,
                 synapses=np.stack(pr.synapses()[:2], axis=1).tolist() if pr.connector == "explicit" else None)
        if pr.plasticity is not None:
            s = pr.plasticity
            m["plasticity"] = dict(rule="stdp", A_plus=s.A_plus, A_minus=s.A_minus, tau_plus=s.tau_plus,
                                   tau_minus=s.tau_minus, w_min=s.w_min, w_max=s.w_max)
        nodes[pr.name] = nir.Linear(weight=np.ascontiguousarray(pr.signed_weights.T), metadata=schema.dumps(**m))
        edges.append((ins.get(pr.pre, pr.pre), pr.name))
        if pr.delay > 1:
            dname = f"{pr.name}.delay"
            nodes[dname] = nir.Delay(delay=np.full(pr.shape[1], (pr.delay - 1) * net.dt))
            edges += [(pr.name, dname), (dname, pr.post)]
        else:
            edges.append((pr.name, pr.post))
    for pop, node in outs.items():
        nodes[node] = nir.Output(output_type={"output": np.array([net.size(pop)])})
        edges.append((pop, node))
    meta = dict(format=schema.FORMAT, name=net.name, dt=net.dt, metadata=dict(net.metadata),
                order=[x.name for x in net.inputs + net.populations + net.projections])
    if net.readout is not None:
        r = net.readout
        meta["readout"] = dict(population=r.population, lam=r.lam, contact_period=r.contact_period, rule=r.rule,
                               tie=r.tie)
    return nir.NIRGraph(nodes=nodes, edges=edges, metadata=schema.dumps(**meta))


def foreign_view(net: Network) -> list[str]:
    """What a NIR consumer reading only NIR's own fields will not see of ``net``."""
    hidden = []
    resets = [p.name for p in net.populations if p.reset_interval]
    if resets:
        hidden.append(f"scheduled resets (reset_interval) of {', '.join(resets)}: NIR has no reset schedule")
    refr = [p.name for p in net.populations if p.refractory]
    if refr:
        hidden.append(f"refractory periods of {', '.join(refr)}: NIR's CubaLIF has none")
    plastic = [pr.name for pr in net.plastic_projections]
    if plastic:
        hidden.append(f"STDP on {', '.join(plastic)}: NIR has no plasticity node (the frozen weights are exported)")
    latency = [i.name for i in net.inputs if isinstance(i, LatencyInput)]
    if latency:
        hidden.append(f"the latency code of input {', '.join(latency)}: a consumer must feed spikes itself")
    if net.readout is not None:
        hidden.append(f"the readout rule ({net.readout.rule} on {net.readout.population}): only its Output node")
    return hidden


def export(network: Network, out: str | Path, source=None, profile: str = "default") -> Path:
    """Write ``out/network.nir`` (HDF5) and ``out/nir.json`` (what is in it); print what a consumer will not see.
    ``profile`` (profiles.PROFILES): the graph in the form one consumer's importer runs whole."""
    from rankorder.deploy.nir import profiles

    nir = nir_module()
    out = Path(out)
    profiles.check_profile(profile)
    graph = to_graph(network) if profile == "default" else profiles.to_graph(network, profile)
    path = io.atomic_write(out / GRAPH_FILE, lambda p: nir.write(p, graph))
    kinds: dict[str, int] = {}
    for node in graph.nodes.values():
        kinds[type(node).__name__] = kinds.get(type(node).__name__, 0) + 1
    hidden = foreign_view(network)
    ins, outs = io_names(network)
    io.write_json(out / "nir.json", {
        "graph": GRAPH_FILE, "nir_version": getattr(nir, "__version__", "unknown"), "network": network.name,
        "source": str(source) if source is not None else None, "nodes": kinds, "edges": len(graph.edges),
        "inputs": ins, "outputs": outs, "weights": "frozen (the network's current weights)",
        "encoding": {row.model: row.how for row in encoding.TABLE}, "dt": network.dt,
        "not_seen_by_a_foreign_consumer": hidden, "profile": profile,
        **({} if profile == "default" else profiles.describe(network, profile)),
    })
    if hidden:
        print("NIR: a consumer that reads only NIR's own fields will not see (kept in the 'rankorder' metadata):")
        for h in hidden:
            print(f"  - {h}")
    return path
