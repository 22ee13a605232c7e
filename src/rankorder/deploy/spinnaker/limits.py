"""SpiNNaker resource figures (data, with sources) and the per-core / per-PE checks of a network.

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

#: sPyNNaker 7.4.1's number ranges, checked at export and again by the bundle's script (data/network.json).
#: - parameters and state are s16.15 fixed point (``spinn_front_end_common`` DataType.S1615): |x| < 2^16;
#: - a weight is a 16-bit integer times 2^(shift + 1 - 16), where the ring-buffer shift (sPyNNaker
#:   PopulationVertex.get_ring_buffer_shifts) is ceil(log2(largest summed weight)); the shifted value must be
#:   an s16.15 input, so a weight must be below 2^16 nA, and its resolution is 2^(shift + 1 - 16) nA;
#: - delays are whole steps, 1 .. 144 (``pyNN.spiNNaker.get_max_delay``'s "most likely value is timestep *
#:   144": a post core's delay slots times sPyNNaker's delay extension, DelayExtensionVertex.MAX_SLOTS = 8);
#: - a population is split over cores of 256 neurons; a SpiNNaker 1 board (version 5) has 48 chips of 18
#:   cores, 16 of them for applications here (one monitor, one for sPyNNaker's system), so at most
#:   48 * 16 * 256 neurons.
SPYNNAKER_RANGES = {"max_abs_parameter": 65536.0, "max_abs_weight_nA": 65536.0, "weight_bits": 16,
                    "max_delay_steps": 144, "max_population_size": 48 * 16 * 256,
                    "source": "sPyNNaker 7.4.1 (PopulationVertex.get_ring_buffer_shifts, DataType.S1615, "
                              "pyNN.spiNNaker.get_max_delay, DelayExtensionVertex.MAX_SLOTS)"}


def check_spynnaker_ranges(data: dict) -> dict[str, float]:
    """Refuse, by name and value, any number of the translated bundle data outside sPyNNaker's ranges.

    Returns the weight resolution (nA) of every post population's receptor ("pop/receptor" -> step).
    """
    r = SPYNNAKER_RANGES
    for p in data["populations"] + data["inputs"]:
        if not 1 <= p["size"] <= r["max_population_size"]:
            raise RankorderError(f"spinnaker export: population {p['name']!r} has {p['size']} neurons, outside "
                                 f"sPyNNaker's 1..{r['max_population_size']} (a 48-chip board)")
    for p in data["populations"]:
        for k, v in p["params"].items():
            x = np.asarray(v, float)
            bad = ~np.isfinite(x) | (np.abs(x) >= r["max_abs_parameter"])
            if bad.any():
                raise RankorderError(f"spinnaker export: population {p['name']!r} {k} = {x[bad].flat[0]:g} is "
                                     f"outside sPyNNaker's s16.15 range (|x| < {r['max_abs_parameter']:g})")
    dt = data["dt_ms"]
    summed: dict[str, float] = {}
    for pr in data["projections"]:
        if not pr["connections"]:
            continue
        c = np.asarray(pr["connections"], float)
        w, d = c[:, 2], c[:, 3] / dt
        bad = ~np.isfinite(w) | (np.abs(w) >= r["max_abs_weight_nA"])
        if bad.any():
            k = int(np.argmax(bad))
            model = f"{w[k] / pr['nA_per_weight']:g} = " if pr.get("nA_per_weight") else ""
            raise RankorderError(f"spinnaker export: projection {pr['name']!r} weight {model}{w[k]:g} nA (synapse "
                                 f"{int(c[k, 0])} -> {int(c[k, 1])}) is outside sPyNNaker's 16-bit weight range "
                                 f"(|w| < {r['max_abs_weight_nA']:g} nA)")
        steps = np.rint(d)
        bad = (np.abs(d - steps) > 1e-6) | (steps < 1) | (steps > r["max_delay_steps"])
        if bad.any():
            k = int(np.argmax(bad))
            raise RankorderError(f"spinnaker export: projection {pr['name']!r} delay {d[k]:g} steps is outside "
                                 f"sPyNNaker's 1..{r['max_delay_steps']} whole steps")
        key = f"{pr['post']}/{pr['receptor']}"
        summed[key] = summed.get(key, 0.0) + float(np.abs(w).max())
    # the shift is chosen from the largest summed weight (a bound: sPyNNaker's statistics are at most this)
    return {k: 2.0 ** (math.ceil(math.log2(s)) + 1 - r["weight_bits"]) if s > 0 else 0.0 for k, s in summed.items()}
SPINNAKER2 = {
    "pes_per_chip": 152, "sram_per_pe_bytes": 128 * 1024,
    "source": "Mayr, Hoeppner, Furber 2019, arXiv:1911.02385",
    # assumptions of this estimate (not published figures):
    "neurons_per_pe": 250, "bytes_per_neuron": 48, "bytes_per_synapse": 4, "reserved_per_pe_bytes": 32 * 1024,
}


def check_spinnaker1(net: Network) -> dict[str, int]:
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
