"""Loihi 2 hardware limits as data, each with its source (docs/deploy.md), and the resource report.

The number formats are ``rankorder.fixed_point.formats.FIELDS`` (one table: bits, signed, range,
message); the limits below that concern a synapse's bits (``weight_bits``, ``delay_bits``) and the
delay range (``max_delay_steps``) are read from it, so the resource estimate, the checks and the
bundle's loader (which gets the table written into it) cannot disagree.

The mapping is an estimate of what Lava's Loihi 2 compiler would need, not its
output: each population gets cores of its own, as few as hold its neurons and
the synaptic memory of its incoming synapses. One neuron's incoming synapses
must fit one core's synaptic memory, at the same bits per synapse as the
estimate (``synapse_bits``).
"""

from __future__ import annotations

import math

import numpy as np

from rankorder.errors import RankorderError
from rankorder.fixed_point.formats import FIELDS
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
    "weight_bits": {"value": FIELDS["weights"].bits, "source": "lava-nc 0.10 PyDenseModelBitAcc (8-bit weights, "
                    "clip_weights) and magma/core/learning/constants.py W_WEIGHTS_U = 8"},
    "delay_bits": {"value": FIELDS["delay"].bits, "source": "lava-nc 0.10 PyDelayDenseModelBitAcc: 6-bit delays"},
    "max_delay_steps": {"value": FIELDS["delay"].hi, "source": "lava-nc 0.10 PyDelayDenseModelBitAcc: DelayDense "
                        "delays 0..63, a projection delay d being DelayDense delays d - 1"},
    "index_bits": {"value": 16, "source": "estimate: a sparse (explicit-mask) synapse carries a presynaptic index"},
}


def values(overrides: dict | None = None) -> dict:
    """The limits' values, with ``overrides`` (name -> positive integer) in place of the table's."""
    limit = {k: v["value"] for k, v in LIMITS.items()}
    for k, v in (overrides or {}).items():
        if k not in limit:
            raise RankorderError(f"unknown Loihi 2 limit {k!r}; known: {sorted(limit)}")
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise RankorderError(f"Loihi 2 limit {k} = {v!r}: must be a positive integer")
        limit[k] = v
    return limit


def synapse_bits(proj, limit: dict | None = None) -> int:
    """Estimated bits per synapse: weight, a delay field when delayed, an index when sparse."""
    limit = limit or values()
    bits = limit["weight_bits"]
    if proj.delay > 1:
        bits += limit["delay_bits"]
    if proj.connector == "explicit":
        bits += limit["index_bits"]
    return bits


def resources(network: Network, limits: dict | None = None) -> dict:
    """Per population: neurons, incoming synapses, synaptic memory (in all and of its most-connected neuron),
    cores; totals against a chip's limits. ``limits``: overrides, as for ``check``."""
    limit = values(limits)
    pops = {}
    for p in network.populations:
        incoming = [pr for pr in network.projections if pr.post == p.name]
        synapses = sum(pr.n_synapses for pr in incoming)
        mem = sum(math.ceil(pr.n_synapses * synapse_bits(pr, limit) / 8) for pr in incoming)
        fan_in = sum((pr.fan_in() for pr in incoming), np.zeros(p.size, dtype=np.int64))
        fan_in_bits = sum((pr.fan_in() * synapse_bits(pr, limit) for pr in incoming), np.zeros(p.size, dtype=np.int64))
        cores = max(1, math.ceil(p.size / limit["neurons_per_core"]),
                    math.ceil(mem / limit["synaptic_memory_per_core_bytes"]))
        pops[p.name] = {"neurons": p.size, "synapses_in": int(synapses), "synaptic_memory_bytes": int(mem),
                        "max_fan_in": int(fan_in.max()), "max_fan_in_bytes": math.ceil(int(fan_in_bits.max()) / 8),
                        "cores": cores, "neurons_per_core": math.ceil(p.size / cores),
                        "synaptic_memory_per_core_bytes": math.ceil(mem / cores)}
    total = {"neurons": sum(v["neurons"] for v in pops.values()),
             "synapses": sum(v["synapses_in"] for v in pops.values()),
             "synaptic_memory_bytes": sum(v["synaptic_memory_bytes"] for v in pops.values()),
             "cores": sum(v["cores"] for v in pops.values())}
    return {"populations": pops, "total": total,
            "limits": {k: {"value": limit[k], "source": v["source"]} for k, v in LIMITS.items()},
            "utilisation": {"cores": total["cores"] / limit["cores_per_chip"],
                            "neurons": total["neurons"] / limit["neurons_per_chip"],
                            "synapses": total["synapses"] / limit["synapses_per_chip"]}}


def check_report(report: dict, limit: dict) -> dict:
    """A resource report against the limits ``limit`` (values): the report, or a RankorderError naming the population
    and the limit. The mapping of ``resources`` never puts more on a core than a core holds; a report from
    elsewhere (a bundle's resources.json) may."""
    mem = limit["synaptic_memory_per_core_bytes"]
    for name, r in report["populations"].items():
        if r["max_fan_in_bytes"] > mem:
            raise RankorderError(f"population {name!r}: fan-in {r['max_fan_in']} of one neuron needs "
                                 f"{r['max_fan_in_bytes']} B of synaptic memory on its core, more than Loihi 2's "
                                 f"synaptic_memory_per_core_bytes = {mem}")
        if r["neurons_per_core"] > limit["neurons_per_core"]:
            raise RankorderError(f"population {name!r}: {r['neurons_per_core']} neurons on one core exceed "
                                 f"neurons_per_core = {limit['neurons_per_core']}")
        if r["synaptic_memory_per_core_bytes"] > mem:
            raise RankorderError(f"population {name!r}: {r['synaptic_memory_per_core_bytes']} B of synaptic memory "
                                 f"on one core exceed synaptic_memory_per_core_bytes = {mem}")
    t = report["total"]
    if t["cores"] > limit["cores_per_chip"]:
        worst = max(report["populations"], key=lambda n: report["populations"][n]["cores"])
        raise RankorderError(f"network needs {t['cores']} cores, more than cores_per_chip = {limit['cores_per_chip']} "
                             f"(largest: population {worst!r} with {report['populations'][worst]['cores']})")
    if t["neurons"] > limit["neurons_per_chip"]:
        raise RankorderError(f"network has {t['neurons']} neurons, more than neurons_per_chip = "
                             f"{limit['neurons_per_chip']}")
    if t["synapses"] > limit["synapses_per_chip"]:
        raise RankorderError(f"network has {t['synapses']} synapses, more than synapses_per_chip = "
                             f"{limit['synapses_per_chip']}")
    return report


def check(network: Network, report: dict | None = None, limits: dict | None = None, q=None) -> dict:
    """The resource report (``resources(network, limits)`` unless given), or a RankorderError naming the population
    or projection and the limit it breaks. ``limits``: overrides (name -> value) of ``LIMITS``, which reach the
    estimate and every check; ``q``: the network's ``Quantised`` form, whose mantissas must fit ``weight_bits``."""
    limit = values(limits)
    report = report or resources(network, limits)
    for pr in network.projections:
        if pr.delay > limit["max_delay_steps"]:
            raise RankorderError(f"projection {pr.name!r}: delay {pr.delay} steps exceeds Loihi 2's limit "
                                 f"max_delay_steps = {limit['max_delay_steps']}")
    for name, qp in (q.projs.items() if q is not None else ()):
        if int(np.abs(qp.weights).max(initial=0)) >= 1 << limit["weight_bits"]:
            raise RankorderError(f"projection {name!r}: a weight mantissa of {int(np.abs(qp.weights).max())} needs "
                                 f"more than weight_bits = {limit['weight_bits']}")
    return check_report(report, limit)
