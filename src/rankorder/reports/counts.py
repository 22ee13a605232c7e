"""Operation counts of one run, per population / projection and per trial, from its spikes alone.

Every count is defined in docs/energy.md. Inputs: the network as run (its
masks, delays and weights) and the spikes ``{pop: (n, 3) (trial, step,
neuron)}`` of every population and input; nothing else from the simulator.
One trial of a test run is one inference.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from rankorder.backends.base import learning_switches
from rankorder.errors import RankorderError
from rankorder.model import Network

#: bytes per stored value in the memory footprint (float32 / int32, a deployment's width)
BYTES_PER_VALUE = 4


def _per_trial(s: np.ndarray, trials: int, weights: np.ndarray | None = None) -> np.ndarray:
    if s.shape[0] == 0:
        return np.zeros(trials, dtype=np.int64)
    w = None if weights is None else weights[s[:, 2]]
    return np.rint(np.bincount(s[:, 0], weights=w, minlength=trials)).astype(np.int64)


def count_run(network: Network, spikes: Mapping[str, np.ndarray], trials: int, steps: int,
              learning: bool | Mapping[str, bool] = False) -> dict:
    """Counts of one run. Returns a JSON-ready dict (see docs/energy.md for every field).

    ``per_trial`` lists hold one value per trial; ``total`` sums them; the
    ``per_inference`` section is the mean over trials.
    """
    sources = [p.name for p in network.populations] + [i.name for i in network.inputs]
    missing = set(sources) - set(spikes)
    if missing:
        raise RankorderError(f"spikes are missing populations {sorted(missing)}")
    sp = {name: np.asarray(spikes[name], dtype=np.int64).reshape(-1, 3) for name in sources}
    for name, s in sp.items():
        if s.size and (s[:, 0].max() >= trials or s[:, 1].max() >= steps or s[:, 2].max() >= network.size(name)):
            raise RankorderError(f"spikes of {name!r} fall outside ({trials} trials, {steps} steps, "
                                 f"{network.size(name)} neurons)")
    learn = learning_switches(network, learning)
    lif = {p.name for p in network.populations}

    pops: dict[str, dict] = {}
    for name in sources:
        pops[name] = {"kind": "lif" if name in lif else "input", "size": network.size(name),
                      "spikes": _per_trial(sp[name], trials),
                      "events_out": np.zeros(trials, dtype=np.int64), "events_in": np.zeros(trials, dtype=np.int64)}
    projs: dict[str, dict] = {}
    arrivals: dict[str, list] = {p.name: [] for p in network.populations}  # (trial, step, neuron) linear
    for pr in network.projections:
        fan_out = pr.mask.sum(axis=1).astype(float)
        nonzero = (pr.mask & (pr.weights != 0)).sum(axis=1).astype(float)
        pre = sp[pr.pre]
        events = _per_trial(pre, trials, fan_out)
        d = {"pre": pr.pre, "post": pr.post, "synapses": pr.n_synapses, "delay": pr.delay, "events": events,
             "effective_acs": _per_trial(pre, trials, nonzero), "plastic_updates": np.zeros(trials, dtype=np.int64)}
        if learn.get(pr.name, False):
            fan_in = pr.mask.sum(axis=0).astype(float)
            d["plastic_updates"] = events + _per_trial(sp[pr.post], trials, fan_in)
        projs[pr.name] = d
        pops[pr.pre]["events_out"] += events
        pops[pr.post]["events_in"] += events
        # which post neurons receive at least one event at each step (arrival = send step + delay)
        p = pre[pre[:, 1] + pr.delay < steps]
        if p.shape[0]:
            rows, cols = np.nonzero(pr.mask)  # row-major: each pre neuron's targets are contiguous
            start = np.searchsorted(rows, np.arange(pr.mask.shape[0]))
            n_t = pr.mask.sum(axis=1)[p[:, 2]]
            which = np.repeat(np.arange(p.shape[0]), n_t)
            offset = np.arange(which.size) - np.repeat(np.cumsum(n_t) - n_t, n_t)
            post_size = network.size(pr.post)
            arrivals[pr.post].append(np.unique((p[which, 0] * steps + p[which, 1] + pr.delay) * post_size
                                               + cols[start[p[which, 2]] + offset]))
    for p in network.populations:
        pops[p.name]["neuron_updates"] = np.full(trials, p.size * steps, dtype=np.int64)
        lin = np.unique(np.concatenate(arrivals[p.name])) if arrivals[p.name] else np.zeros(0, np.int64)
        pops[p.name]["active_updates"] = np.bincount(lin // (steps * p.size), minlength=trials).astype(np.int64)

    def total(rows, key):
        return sum((r[key] for r in rows), np.zeros(trials, dtype=np.int64))

    lif_rows = [pops[n] for n in sources if n in lif]
    lif_spikes = total(lif_rows, "spikes")
    lif_updates = total(lif_rows, "neuron_updates")
    totals = {
        "spikes": total(pops.values(), "spikes"),
        "lif_spikes": lif_spikes,
        "synaptic_events": total(projs.values(), "events"),
        "effective_acs": total(projs.values(), "effective_acs"),
        "neuron_updates": lif_updates,
        "active_updates": total(lif_rows, "active_updates"),
        "plastic_updates": total(projs.values(), "plastic_updates"),
    }
    sparsity = 1.0 - lif_spikes / np.maximum(lif_updates, 1)

    def finish(d: dict) -> dict:
        out = {}
        for k, v in d.items():
            if isinstance(v, np.ndarray):
                out[k] = {"total": int(v.sum()), "per_inference": float(v.mean()) if trials else 0.0,
                          "per_trial": v.tolist()}
            else:
                out[k] = v
        return out

    return {
        "trials": int(trials), "steps": int(steps), "learning": learn,
        "populations": {n: finish(d) for n, d in pops.items()},
        "projections": {n: finish(d) for n, d in projs.items()},
        "totals": finish(totals),
        "neurobench": {
            "effective_synaptic_operations": {"acs_per_inference": float(totals["effective_acs"].mean()),
                                              "macs_per_inference": 0.0},
            "activation_sparsity": {"mean": float(sparsity.mean()), "per_trial": sparsity.tolist()},
            "memory_footprint": footprint(network),
        },
    }


def footprint(network: Network) -> dict:
    """Values a deployment stores: parameters (weights, delays, neuron and STDP constants) and state."""
    params = {"synaptic_weights": sum(p.n_synapses for p in network.projections),
              "delays": len(network.projections),
              "neuron_parameters": sum(p.size + 4 for p in network.populations),  # bias per neuron; du dv vth refr
              "stdp_parameters": 6 * len(network.plastic_projections)}
    max_delay: dict[str, int] = {}
    for pr in network.projections:
        max_delay[pr.post] = max(max_delay.get(pr.post, 0), pr.delay)
    state = {"neuron_state": sum(p.size * (3 if p.refractory else 2) for p in network.populations),  # u, v (+ counter)
             "stdp_traces": sum(network.size(p.pre) + network.size(p.post) for p in network.plastic_projections),
             "delay_buffers": sum(d * network.size(post) for post, d in max_delay.items())}
    n_params, n_state = sum(params.values()), sum(state.values())
    return {"parameters": params, "state": state, "parameter_values": n_params, "state_values": n_state,
            "bytes_per_value": BYTES_PER_VALUE, "parameter_bytes": n_params * BYTES_PER_VALUE,
            "state_bytes": n_state * BYTES_PER_VALUE, "total_bytes": (n_params + n_state) * BYTES_PER_VALUE}


def count_result(result, learning: bool | Mapping[str, bool] = False) -> dict:
    """:func:`count_run` of a backend ``Result``."""
    return count_run(result.network, result.spikes, result.trials, result.steps, learning)
