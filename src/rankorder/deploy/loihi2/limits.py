"""Loihi 2 hardware limits as data, each with its source (docs/deploy.md), and the resource report.

The mapping is an estimate of what Lava's Loihi 2 compiler would need, not its
output: each population gets cores of its own, as few as hold its neurons and
the synaptic memory of its incoming synapses.
"""

from __future__ import annotations

import math

import numpy as np

from rankorder.fixed_point import formats as F
from rankorder.errors import RankorderError
from rankorder.model import Network

LIMITS = {
    "cores_per_chip": {"value": 128, "source": "Intel Labs, 'Taking Neuromorphic Computing to the Next Level with "
                       "Loihi 2', technology brief (2021): 128 neuromorphic cores per chip"},
    "neurons_per_chip": {"value": 1_000_000, "source": "Intel Loihi 2 technology brief (2021): up to 1M neurons"},
    "synapses_per_chip": {"value": 120_000_000, "source": "Intel Loihi 2 technology brief (2021): up to 120M "
                          "synapses"},
    "neurons_per_core": {"value": 8192, "source": "1M neurons over 128 cores (Intel Loihi 2 technology brief, "
                         "2021): 8192 per core"},
    "synaptic_memory_per_core_bytes": {"value": 128 * 1024, "source": "Davies et al. 2018, IEEE Micro 38(1), "
                                       "Table 2 (Loihi: 128 KB synaptic memory per core); taken as Loihi 2's "
                                       "per-core bound for lack of a published Loihi 2 figure"},
    "weight_bits": {"value": F.WEIGHT_BITS, "source": "lava-nc 0.10 PyDenseModelBitAcc (8-bit weights, "
                    "clip_weights) and magma/core/learning/constants.py W_WEIGHTS_U = 8"},
    "max_delay_steps": {"value": F.DELAY_MAX, "source": "lava-nc 0.10 PyDelayDenseModelBitAcc: 6-bit delays"},
    "fan_in_per_neuron": {"value": 128 * 1024 * 8 // F.WEIGHT_BITS, "source": "one neuron's incoming synapses must "
                          "fit the synaptic memory of its core: 128 KB at 8 bits per synapse"},
}

DELAY_BITS = 6
INDEX_BITS = 16  # sparse (explicit-mask) synapses carry a presynaptic index


def synapse_bits(proj) -> int:
    """Estimated bits per synapse: weight, a delay field when delayed, an index when sparse."""
    bits = F.WEIGHT_BITS
    if proj.delay > 1:
        bits += DELAY_BITS
    if proj.connector == "explicit":
        bits += INDEX_BITS
    return bits


def resources(network: Network) -> dict:
    """Per population: neurons, incoming synapses, synaptic memory, cores; totals against a chip's limits."""
    L = {k: v["value"] for k, v in LIMITS.items()}
    pops = {}
    for p in network.populations:
        incoming = [pr for pr in network.projections if pr.post == p.name]
        synapses = sum(pr.n_synapses for pr in incoming)
        mem = sum(math.ceil(pr.n_synapses * synapse_bits(pr) / 8) for pr in incoming)
        fan_in = int(sum((pr.fan_in() for pr in incoming), np.zeros(p.size, dtype=np.int64)).max())
        cores = max(1, math.ceil(p.size / L["neurons_per_core"]),
                    math.ceil(mem / L["synaptic_memory_per_core_bytes"]))
        pops[p.name] = {"neurons": p.size, "synapses_in": int(synapses), "synaptic_memory_bytes": int(mem),
                        "max_fan_in": fan_in, "cores": cores,
                        "neurons_per_core": math.ceil(p.size / cores),
                        "synaptic_memory_per_core_bytes": math.ceil(mem / cores)}
    total = {"neurons": sum(v["neurons"] for v in pops.values()),
             "synapses": sum(v["synapses_in"] for v in pops.values()),
             "synaptic_memory_bytes": sum(v["synaptic_memory_bytes"] for v in pops.values()),
             "cores": sum(v["cores"] for v in pops.values())}
    return {"populations": pops, "total": total, "limits": LIMITS,
            "utilisation": {"cores": total["cores"] / L["cores_per_chip"],
                            "neurons": total["neurons"] / L["neurons_per_chip"],
                            "synapses": total["synapses"] / L["synapses_per_chip"]}}


def check(network: Network, report: dict | None = None, limits: dict | None = None) -> dict:
    """The resource report, or a RankorderError naming the population (or projection) and the limit it breaks."""
    report = report or resources(network)
    L = {k: v["value"] for k, v in LIMITS.items()}
    L.update(limits or {})
    for pr in network.projections:
        if pr.delay > L["max_delay_steps"]:
            raise RankorderError(f"projection {pr.name!r}: delay {pr.delay} steps exceeds Loihi 2's limit "
                                 f"max_delay_steps = {L['max_delay_steps']}")
    for name, r in report["populations"].items():
        if r["max_fan_in"] > L["fan_in_per_neuron"]:
            raise RankorderError(f"population {name!r}: fan-in {r['max_fan_in']} exceeds Loihi 2's limit "
                                 f"fan_in_per_neuron = {L['fan_in_per_neuron']}")
        if r["neurons_per_core"] > L["neurons_per_core"]:
            raise RankorderError(f"population {name!r}: {r['neurons_per_core']} neurons on one core exceed "
                                 f"neurons_per_core = {L['neurons_per_core']}")
    t = report["total"]
    if t["cores"] > L["cores_per_chip"]:
        worst = max(report["populations"], key=lambda n: report["populations"][n]["cores"])
        raise RankorderError(f"network needs {t['cores']} cores, more than cores_per_chip = {L['cores_per_chip']} "
                             f"(largest: population {worst!r} with {report['populations'][worst]['cores']})")
    if t["neurons"] > L["neurons_per_chip"]:
        raise RankorderError(f"network has {t['neurons']} neurons, more than neurons_per_chip = "
                             f"{L['neurons_per_chip']}")
    if t["synapses"] > L["synapses_per_chip"]:
        raise RankorderError(f"network has {t['synapses']} synapses, more than synapses_per_chip = "
                             f"{L['synapses_per_chip']}")
    return report
