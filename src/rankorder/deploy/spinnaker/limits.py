"""sPyNNaker 7.4.1's number ranges (data, with sources) and the refusal, by name and value, of a translated
bundle's number outside them: parameters, weights, delays, population sizes, and the current and alpha bound
(alpha_bound.py). The bundle's script checks the same ranges (schema.py, with ``LIMITS`` written from here).
"""

from __future__ import annotations

import math

import numpy as np

from rankorder.deploy.spinnaker.alpha_bound import alpha_bounds, voltage_need
from rankorder.errors import RankorderError

#: sPyNNaker 7.4.1's number ranges, checked at export and again by the bundle's script (data/network.json).
#: - parameters and state are s16.15 fixed point (``spinn_front_end_common`` DataType.S1615): |x| < 2^16;
#: - a weight is a 16-bit integer times 2^(shift + 1 - 16), where the ring-buffer shift (sPyNNaker
#:   PopulationVertex.get_ring_buffer_shifts) is ceil(log2(W)), one more where W is a power of two, W being
#:   (_Stats.get_max_weight, every projection's delays constant, no Poisson source) the sum over a receptor's
#:   projections of their largest |w| times their most connections onto one post neuron; the shifted value must be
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
        summed[key] = summed.get(key, 0.0) + float(np.abs(w).max()) * int(np.bincount(c[:, 1].astype(np.int64)).max())
    check_alpha(data)
    return {k: 2.0 ** (ring_buffer_shift(s) + 1 - r["weight_bits"]) if s > 0 else 0.0 for k, s in summed.items()}


def ring_buffer_shift(w: float) -> int:
    """sPyNNaker 7.4.1's shift for a receptor's max weight ``w`` (PopulationVertex.get_ring_buffer_shifts)."""
    p = int(math.ceil(max(0.0, math.log2(w)))) if w > 0 else 0
    return p + 1 if 2.0 ** p <= w else p


def check_alpha(data: dict) -> list[dict]:
    """Refuse, by population, receptor and value, a current or alpha = I tau_m / cm outside s16.15."""
    top = SPYNNAKER_RANGES["max_abs_parameter"]
    rows = alpha_bounds(data)
    for b in rows:
        where = f"spinnaker export: population {b['population']!r} {b['receptor']} current"
        c = b["largest_current"]
        if c["nA"] >= top:
            raise RankorderError(f"{where} can reach {c['nA']:g} nA (summed |w| {c['summed_w_nA']:g} nA x "
                                 f"tau_syn/dt {c['tau_syn_over_dt']:g}, i_offset {c['i_offset_nA']:g} nA), outside "
                                 f"sPyNNaker's s16.15 range (|x| < {top:g}); no voltage scale can fix this")
        if voltage_need(b) >= top:
            raise RankorderError(f"{where} {b['current_nA']:g} nA (summed |w| {b['summed_w_nA']:g} nA x tau_syn/dt "
                                 f"{b['tau_syn_over_dt']:g} + i_offset {b['i_offset_nA']:g} nA) x tau_m/cm "
                                 f"{b['tau_m_over_cm']:g} gives alpha = {b['alpha_mV']:g} mV (alpha - V up to "
                                 f"{b['alpha_minus_v_mV']:g} mV), outside sPyNNaker's s16.15 range (|x| < {top:g}; "
                                 f"lif_neuron_closed_form's alpha = I R_m + V_rest)")
    return rows
