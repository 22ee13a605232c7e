"""The one parameter mapping (model -> Brian2 variables) and the Brian2 code generated from it, in the order of
docs/semantics.md (see the schedule below)."""

from __future__ import annotations

NO_RESET = 2**30  # reset interval standing for "no periodic reset" (kk never reaches it)

#: The one parameter mapping: Brian2 variable -> (declaration, value from the model for an input,
#: value for a LIF population ``p``). ``None``: state, set by the run. All neurons share one NeuronGroup.
MAPPING = {
    "neurons": {
        "u": ("u : 1", None, None),
        "v": ("v : 1", None, None),
        "ref_end": ("ref_end : integer", None, None),
        "bias": ("bias : 1", lambda i: 0.0, lambda p: p.bias),  # replaced per run by the run's bias
        "cu": ("cu : 1", lambda i: 1.0, lambda p: 1.0 - p.du),
        "cv": ("cv : 1", lambda i: 1.0, lambda p: 1.0 - p.dv),
        "vth": ("vth : 1", lambda i: 0.0, lambda p: p.vth),
        "refr": ("refr : integer", lambda i: 0, lambda p: p.refractory),
        "rint": ("rint : integer", lambda i: NO_RESET, lambda p: p.reset_interval or NO_RESET),
        "roff": ("roff : integer", lambda i: -1, lambda p: p.reset_offset if p.reset_interval else -1),
        "isin": ("isin : integer", lambda i: 1, lambda p: 0),
        "col": ("col : integer", None, None),  # an input neuron's column in the stimulus TimedArray
        "koff": ("koff : integer (shared)", None, None),  # (timestep + koff) % L = step within the trial
        "L": ("L : integer (shared)", None, None),  # steps per trial
        "t0": ("t0 : second (shared)", None, None),  # time of the chunk's first step
        "sk": ("sk : integer", None, None),  # time step of the neuron's last spike (set before the synapses)
        "n_run": ("n_run : integer (shared)", None, None),  # cpp_standalone: steps this execution simulates
        "halt": ("halt : integer (shared)", None, None),
        "lrn": ("lrn : integer (shared)", None, None),  # 1: the run learns on some projection (traces matter)
        "awake": ("awake : boolean", lambda i: True, lambda p: p.vth < 0),  # never skipped (set by the layout too)
        "act": ("act : boolean", None, None),  # the neuron is updated this step (else its update changes nothing)
        "spk": ("spk : boolean", None, None),  # the neuron spikes this step (set by its update)
        # b1 ... bD : the delay line, D = the largest delay; x<r>, y<r> : the STDP traces of rule r (below)
    },
    #: per STDP rule r (projections with equal STDP share one): neuron variables, trace decays shared
    "traces": {
        "x": ("x{r} : 1", None),  # pre trace (tau_plus) of every neuron
        "y": ("y{r} : 1", None),  # post trace (tau_minus)
        "dx": ("dx{r} : 1 (shared, constant)", lambda st, dt: st.trace_decay(dt)[0]),  # exp(-dt / tau_plus)
        "dy": ("dy{r} : 1 (shared, constant)", lambda st, dt: st.trace_decay(dt)[1]),  # exp(-dt / tau_minus)
    },
    #: projections: (declaration, value from the projection ``pr`` or from the group's STDP ``st``)
    "synapses": {
        # per synapse, in pr.synapses() order; signed for static, magnitude for plastic
        "w": ("w : 1", lambda pr: pr.synapses(signed=True)[2]),
        "learn": ("learn : boolean", None),  # per synapse: the run has learning on for its projection
        "Ap": ("Ap : 1 (shared, constant)", lambda st: st.A_plus),
        "Am": ("Am : 1 (shared, constant)", lambda st: st.A_minus),
        "wlo": ("wlo : 1 (shared, constant)", lambda st: st.w_min),
        "whi": ("whi : 1 (shared, constant)", lambda st: st.w_max),
    },
}

# Schedule inside one Brian2 time step (= one step k of docs/semantics.md):
#   groups           the neurons with ``act`` set (every neuron in a run's first step): delay line -> a_in
#                    (slots 1, 2; deeper slots per population), periodic reset, u, v (refractory holds v), STDP
#                    traces decay (cleared at kk == 0), the spike test (spk), and ``act`` again: left unset only
#                    where the state is one the updates of this trial and the next map to itself (u = v = 0,
#                    nothing in the delay line, no bias, not refractory (ref_end = -1 then), traces zero or
#                    not learning in this run, no spike), so skipping such a neuron changes nothing
#   thresholds       spk
#   after_thresholds spiking neurons: v = 0, ref_end = kk + refractory; x<r> += 1, y<r> += 1, sk = this step
#                    (the traces include this step's spikes)
#   synapses         pre spikes: b<d>_post += w (the weight before this step's learning) and act_post set; then,
#                    unless the post neuron spiked too, w = clip(w - A_minus y_post)
#   after_synapses   post spikes: w = clip(w + (A_plus x_pre - A_minus y_post [pre spiked too]))
# Weights change only at the synapses of this step's spikes, each once, as in the reference.

PRE_LEARN = "\n".join(["la = int(learn) * int(sk_post != timestep(t, dt))",
                        "wn = clip(w - Am * y{r}_post, wlo, whi)", "w = wn * la + w * (1 - la)"])
POST_LEARN = "\n".join(["la = int(learn)",
                         "dwq = Ap * x{r}_pre - Am * y{r}_post * int(sk_pre == timestep(t, dt))",
                         "wn = clip(w + dwq, wlo, whi)", "w = wn * la + w * (1 - la)"])


def neuron_code(slots: int, rules: int, standalone: bool) -> tuple[str, str, str, str]:
    """(scalar code of the step, update code of the neurons with ``act`` set, threshold, reset) of the one
    NeuronGroup; slots 3.. shift in ``shift_code`` (populations that have them are awake)."""
    step = "halt = rankorder_stop(timestep(t, dt), n_run - 1)" if standalone else ""
    lines = ["kk = (timestep(t, dt) + koff) % L", "first = int(kk == 0)",
             "clr = int(first == 1 or kk % rint == roff)", "ain = b1 * (1 - first)",
             "b1 = b2 * (1 - first)" if slots > 1 else "b1 = 0"]
    lines += ["b2 = 0"] if slots > 1 else []
    lines += ["u0 = u * (1 - clr)", "v0 = v * (1 - clr)", "u = u0 * cu + ain",
              "vt = v0 * cv + u", "vn = vt + bias", "refe = ref_end * (1 - first) - first", "free = int(refe < kk)",
              "v = vn * free + v0 * (1 - free)"]
    for r in range(1, rules + 1):
        lines += [f"x{r} = x{r} * dx{r} * (1 - first)", f"y{r} = y{r} * dy{r} * (1 - first)"]
    lines += ["spk = (isin == 1 and stim(t - t0, col) > 0.5) or (isin == 0 and v > vth)"]
    # at rest (act unset): the state an update maps to itself, in this trial and, with ref_end = -1, the next
    busy = ["awake", "spk", "u != 0", "v != 0", "b1 != 0", "bias != 0", "refe >= kk"]
    if rules:
        traces = " or ".join(f"x{r} != 0 or y{r} != 0" for r in range(1, rules + 1))
        busy.append(f"(lrn == 1 and ({traces}))")
    lines += ["act = " + " or ".join(busy), "ref_end = refe * int(act) - (1 - int(act))"]
    reset = "v = 0\nref_end = (timestep(t, dt) + koff) % L + refr"
    return step, "\n".join(lines), "spk", reset


def shift_code(depth: int) -> str:
    """Slots 2 .. depth of the delay line of a population whose longest incoming delay is ``depth`` >= 3 (the
    update has moved slot 2 to slot 1 and cleared slot 2)."""
    lines = ["first = int((timestep(t, dt) + koff) % L == 0)"]
    lines += [f"b{j} = b{j + 1} * (1 - first)" for j in range(2, depth)]
    return "\n".join(lines + [f"b{depth} = 0"])
