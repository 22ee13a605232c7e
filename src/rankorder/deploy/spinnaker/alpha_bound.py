"""The bound on each neuron's synaptic current and on sPyNNaker's alpha = I tau_m / cm + v_rest, per population
and receptor, from a translated bundle's data (limits.check_alpha refuses what it does not fit, voltage_scale.py
scales the voltages to make it fit).
"""

from __future__ import annotations

import numpy as np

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


def voltage_need(row: dict) -> float:
    """The larger of |alpha| and |alpha - V| at a bound row's worst neuron (mV): what must fit s16.15."""
    return max(abs(row["alpha_mV"]), abs(row["alpha_minus_v_mV"]))
