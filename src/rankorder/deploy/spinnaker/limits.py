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


#: sPyNNaker 7.4.1's IF_curr_exp step, read in its source (not measured: that needs a board), all in s16.15:
#:   exp_synapse_utils.h   after each step  I_r = I_r * decay_r, then arrivals add (weights summed) * init_r,
#:                         decay_r = exp(-dt / tau_syn_r), init_r = (tau_syn_r / dt)(1 - decay_r), r = exc, inh;
#:   neuron_model_lif_impl.h (neuron_model_state_update, lif_neuron_closed_form)
#:                         I = I_exc - I_inh + i_offset;  alpha = I * R_m + v_rest, R_m = tau_m / cm;
#:                         V = alpha - exp(-dt / tau_m) * (alpha - V).
#: The bound (a bound, not a measured value): a synapse delivers its weight at most once per step (its source
#: spikes at most once per step, its delay is fixed), so what reaches neuron j on receptor r in one step is at
#: most S_j = sum of |w| over j's incoming synapses on r, and I_r <= S_j init_r (1 + decay_r + decay_r^2 ...)
#: = S_j tau_syn_r / dt, plus rounding (at most 2^-14 nA per step, decaying alike: 2^-14 / (1 - decay_r)).
#: So I lies in [i_offset - I_inh, i_offset + I_exc]; V before a step lies in [min(alpha_lo, v_reset, 0),
#: max(v_thresh, v_reset, 0)] (0: the script's initial and reset voltage), since a step moves V towards alpha and
#: a V above v_thresh is reset. Every one of I_r, I, alpha and alpha - V must be below 2^16 in magnitude.
ROUNDING_NA = 2.0 ** -14


def _column(v, n: int) -> np.ndarray:
    return np.broadcast_to(np.asarray(v, float), (n,))


def alpha_bounds(data: dict) -> list[dict]:
    """Per population and receptor, the bound on the current and on sPyNNaker's alpha (see above).

    Each row: the current's bound (``current_nA``, signed: the receptor's extreme of I), the summed |w| and
    tau_syn / dt it comes from, ``tau_m_over_cm`` (R_m), ``alpha_mV`` and ``alpha_minus_v_mV`` at the worst
    neuron, and the population's voltage scale s with its cost, ``v_step_of_threshold`` (2^-15 mV / the
    smallest |v_thresh|, V's s16.15 step relative to the threshold).
    """
    dt = data["dt_ms"]
    sizes = {p["name"]: p["size"] for p in data["populations"]}
    summed: dict[tuple[str, str], np.ndarray] = {}
    for pr in data["projections"]:
        if pr["connections"] and pr["post"] in sizes:
            c = np.asarray(pr["connections"], float)
            s = np.bincount(c[:, 1].astype(np.int64), weights=np.abs(c[:, 2]), minlength=sizes[pr["post"]])
            key = (pr["post"], pr["receptor"])
            summed[key] = summed.get(key, 0.0) + s
    rows = []
    for p in data["populations"]:
        n, q = p["size"], p["params"]
        col = {k: _column(q[k], n) for k in ("cm", "tau_m", "i_offset", "v_rest", "v_reset", "v_thresh")}
        r_m = col["tau_m"] / col["cm"]
        cur = {}
        for receptor, tau_key in (("excitatory", "tau_syn_E"), ("inhibitory", "tau_syn_I")):
            tau_syn = _column(q[tau_key], n)
            decay = np.exp(-dt / tau_syn)
            s = np.asarray(summed.get((p["name"], receptor), np.zeros(n)))
            cur[receptor] = (s, tau_syn / dt, s * tau_syn / dt + ROUNDING_NA / (1.0 - decay))
        hi = col["i_offset"] + cur["excitatory"][2]
        lo = col["i_offset"] - cur["inhibitory"][2]
        a_hi, a_lo = hi * r_m + col["v_rest"], lo * r_m + col["v_rest"]
        v_lo = np.minimum(np.minimum(a_lo, col["v_reset"]), 0.0)
        v_hi = np.maximum(np.maximum(col["v_thresh"], col["v_reset"]), 0.0)
        thresholds = np.abs(col["v_thresh"][col["v_thresh"] != 0])
        step = 2.0 ** -15 / thresholds.min() if thresholds.size else None
        for receptor, current, alpha, diff in (("excitatory", hi, a_hi, a_hi - v_lo),
                                               ("inhibitory", lo, a_lo, a_lo - v_hi)):
            s, f, synaptic = cur[receptor]
            k = int(np.argmax(np.maximum(np.abs(alpha), np.abs(diff))))
            kc = int(np.argmax(np.maximum(synaptic, np.abs(current))))  # the neuron of the largest current
            rows.append({"population": p["name"], "receptor": receptor, "neuron": k,
                         "summed_w_nA": float(s[k]), "tau_syn_over_dt": float(f[k]),
                         "i_offset_nA": float(col["i_offset"][k]), "synaptic_nA": float(synaptic.max()),
                         "current_nA": float(current[k]), "current_max_abs_nA": float(np.abs(current).max()),
                         "largest_current": {"neuron": kc, "nA": float(max(synaptic[kc], abs(current[kc]))),
                                             "summed_w_nA": float(s[kc]), "tau_syn_over_dt": float(f[kc]),
                                             "i_offset_nA": float(col["i_offset"][kc])},
                         "tau_m_over_cm": float(r_m[k]), "alpha_mV": float(alpha[k]),
                         "alpha_minus_v_mV": float(diff[k]), "v_scale": float(p.get("v_scale", 1.0)),
                         "v_step_of_threshold": step})
    return rows


def _voltage_need(row: dict) -> float:
    return max(abs(row["alpha_mV"]), abs(row["alpha_minus_v_mV"]))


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
        if _voltage_need(b) >= top:
            raise RankorderError(f"{where} {b['current_nA']:g} nA (summed |w| {b['summed_w_nA']:g} nA x tau_syn/dt "
                                 f"{b['tau_syn_over_dt']:g} + i_offset {b['i_offset_nA']:g} nA) x tau_m/cm "
                                 f"{b['tau_m_over_cm']:g} gives alpha = {b['alpha_mV']:g} mV (alpha - V up to "
                                 f"{b['alpha_minus_v_mV']:g} mV), outside sPyNNaker's s16.15 range (|x| < {top:g}; "
                                 f"lif_neuron_closed_form's alpha = I R_m + V_rest)")
    return rows


def voltage_scales(data: dict) -> dict[str, float]:
    """Per population, the least power of two s for which the alpha bound of ``data`` (translated at s = 1) / s
    fits s16.15 (every voltage of the bound scales by 1 / s: translation.V_SCALE). 1 where it fits already, and
    where no s can make it fit (a current itself outside s16.15, or cm s beyond it): check_alpha then refuses
    the population with its unscaled numbers."""
    top = SPYNNAKER_RANGES["max_abs_parameter"]
    need: dict[str, float] = {}
    current: dict[str, float] = {}
    for b in alpha_bounds(data):
        name = b["population"]
        need[name] = max(need.get(name, 0.0), _voltage_need(b))
        current[name] = max(current.get(name, 0.0), b["largest_current"]["nA"])
    out = {}
    for p in data["populations"]:
        name, w = p["name"], need[p["name"]]
        s = 1.0 if w < top else 2.0 ** (math.floor(math.log2(w / top)) + 1)
        if current[name] >= top or s * float(np.max(np.abs(p["params"]["cm"]))) >= top:
            s = 1.0
        out[name] = s
    return out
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
