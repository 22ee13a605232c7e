"""How a network packs onto SpiNNaker: cores per population on SpiNNaker 1, processing elements (PEs) per
population on SpiNNaker 2 (data, with sources, then the packing).

Sources: SpiNNaker 1, sPyNNaker's default of 256 neurons per core for
IF_curr_exp (sPyNNaker documentation; also docs/deploy.md) and its delay
extensions; SpiNNaker 2, 152 processing elements (PEs) per chip with 128 kB
SRAM each (Mayr, Hoeppner and Furber 2019, "SpiNNaker 2: A 10 Million Core
Processor System for Brain Simulation and Machine Learning", arXiv:1911.02385).
The bytes per neuron and per synapse below are this estimate's assumptions,
not published figures: they are stated in docs/deploy.md as such.
"""

from __future__ import annotations

import math

import numpy as np

from rankorder.errors import RankorderError
from rankorder.model import Network

SPINNAKER1 = {"neurons_per_core": 256, "source": "sPyNNaker default max atoms per core for IF_curr_exp"}
#: SpiNNaker 2's chip, and the per-PE figures this estimate assumes
SPINNAKER2 = {
    "pes_per_chip": 152, "sram_per_pe_bytes": 128 * 1024,
    "source": "Mayr, Hoeppner, Furber 2019, arXiv:1911.02385",
    # assumptions of this estimate (not published figures):
    "neurons_per_pe": 250, "bytes_per_neuron": 48, "bytes_per_synapse": 4, "reserved_per_pe_bytes": 32 * 1024,
}


def spinnaker1_cores(net: Network) -> dict[str, int]:
    """Cores per population on SpiNNaker 1 (sPyNNaker splits a population over cores by itself)."""
    return {p.name: math.ceil(p.size / SPINNAKER1["neurons_per_core"]) for p in net.populations}


def spinnaker2_estimate(net: Network) -> dict:
    """PEs per population: neurons and their incoming synapses must fit a PE's SRAM; split when they do not.

    A single neuron whose incoming synapses alone exceed a PE's usable SRAM cannot be split: that raises.
    """
    s2 = SPINNAKER2
    usable = s2["sram_per_pe_bytes"] - s2["reserved_per_pe_bytes"]
    incoming = {p.name: np.zeros(p.size, dtype=np.int64) for p in net.populations}
    for pr in net.projections:
        incoming[pr.post] += pr.fan_in()
    rows, total_pes = [], 0
    for p in net.populations:
        per_neuron = s2["bytes_per_neuron"] + s2["bytes_per_synapse"] * incoming[p.name]
        worst = int(per_neuron.max())
        if worst > usable:
            raise RankorderError(f"SpiNNaker 2: a neuron of population {p.name!r} has {int(incoming[p.name].max())} "
                                 f"incoming synapses ({worst} bytes), more than one PE's usable SRAM ({usable} bytes); "
                                 f"it cannot be split further")
        # greedy packing in neuron order: a PE takes neurons until SRAM or the neuron cap is reached
        pes, used, count = 1, 0, 0
        for b in per_neuron.tolist():
            if used + b > usable or count == s2["neurons_per_pe"]:
                pes, used, count = pes + 1, 0, 0
            used, count = used + b, count + 1
        total_bytes = int(per_neuron.sum())
        rows.append({"population": p.name, "neurons": p.size, "synapses_in": int(incoming[p.name].sum()),
                     "bytes": total_bytes, "pes": pes, "split": pes > 1,
                     "sram_use_of_pes": round(total_bytes / (pes * s2["sram_per_pe_bytes"]), 4)})
        total_pes += pes
    return {"hardware": s2, "populations": rows,
            "total": {"pes": total_pes, "chips": math.ceil(total_pes / s2["pes_per_chip"]),
                      "split": [r["population"] for r in rows if r["split"]]}}
