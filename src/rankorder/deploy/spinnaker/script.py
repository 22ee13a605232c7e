"""Run a rankorder network exported by `rankorder export --target spinnaker` on SpiNNaker (sPyNNaker), or on NEST.

    python run_spinnaker.py                     # every example trial, on the board in ~/.spynnaker.cfg
    python run_spinnaker.py --trial 0           # one trial
    python run_spinnaker.py --map-only          # one run of the whole network, e.g. on a virtual board
    python run_spinnaker.py --simulator nest    # the same network and trials on pyNN.nest

Standalone: needs sPyNNaker (pip install spynnaker) or PyNN with NEST, and the data/ folder beside it, not
rankorder. Weights are frozen (the trained ones); plasticity is not run. Scheduled resets clear the voltage
of a population between runs: sPyNNaker's set_state (its initialize has no effect after a run), PyNN's
initialize on NEST. results.json holds each trial's spikes and decision, the reference's decisions carried
in data/stimulus.json and the fraction of trials where they agree.
"""

import argparse
import json
import math
import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent


def fail(msg):
    print(f"run_spinnaker: error: {msg}", file=sys.stderr)
    sys.exit(2)


def check(net):
    """Every weight, delay, size and parameter within the ranges data/network.json declares (sPyNNaker's)."""
    lim = net["limits"]
    for p in net["populations"] + net["inputs"]:
        if not 1 <= p["size"] <= lim["max_population_size"]:
            fail(f"population {p['name']!r}: size {p['size']} outside 1..{lim['max_population_size']}")
    for p in net["populations"]:
        for k, v in p["params"].items():
            for x in v if isinstance(v, list) else [v]:
                if not (math.isfinite(x) and abs(x) < lim["max_abs_parameter"]):
                    fail(f"population {p['name']!r}: {k} = {x} outside s16.15's range "
                         f"(|x| < {lim['max_abs_parameter']})")
    for pr in net["projections"]:
        for pre, post, w, d in pr["connections"]:
            if not (math.isfinite(w) and abs(w) < lim["max_abs_weight_nA"]):
                fail(f"projection {pr['name']!r}: weight {w} nA ({pre} -> {post}) outside "
                     f"|w| < {lim['max_abs_weight_nA']} nA")
            steps = d / net["dt_ms"]
            if not (abs(steps - round(steps)) < 1e-6 and 1 <= round(steps) <= lim["max_delay_steps"]):
                fail(f"projection {pr['name']!r}: delay {d} ms ({pre} -> {post}) is not 1..{lim['max_delay_steps']} "
                     f"steps of {net['dt_ms']} ms")


def check_alpha(net):
    """sPyNNaker's IF_curr_exp forms alpha = I tau_m / cm + v_rest in s16.15 (lif_neuron_closed_form): refuse a
    neuron whose largest current can overflow it. Per receptor, the current is at most the summed |w| of the
    neuron's incoming synapses times tau_syn / dt (each synapse delivers once per step at most; sPyNNaker's
    exponential synapse adds w (tau_syn / dt)(1 - decay) and decays by decay each step), plus i_offset; V before
    a step lies between min(alpha, v_reset, 0) and max(v_thresh, v_reset, 0). The bound rankorder's export checks."""
    top, dt = net["limits"]["max_abs_parameter"], net["dt_ms"]
    summed = {}
    for pr in net["projections"]:
        for pre, post, w, d in pr["connections"]:
            key = (pr["post"], pr["receptor"], int(post))
            summed[key] = summed.get(key, 0.0) + abs(w)
    for p in net["populations"]:
        q = p["params"]
        for j in range(p["size"]):
            at = {k: (v[j] if isinstance(v, list) else v) for k, v in q.items()}
            cur = {}
            for r, tau in (("excitatory", at["tau_syn_E"]), ("inhibitory", at["tau_syn_I"])):
                cur[r] = summed.get((p["name"], r, j), 0.0) * tau / dt + 2.0 ** -14 / (1.0 - math.exp(-dt / tau))
            r_m = at["tau_m"] / at["cm"]
            hi, lo = at["i_offset"] + cur["excitatory"], at["i_offset"] - cur["inhibitory"]
            a_hi, a_lo = hi * r_m + at["v_rest"], lo * r_m + at["v_rest"]
            v_lo, v_hi = min(a_lo, at["v_reset"], 0.0), max(at["v_thresh"], at["v_reset"], 0.0)
            for r, c, a, dv in (("excitatory", hi, a_hi, a_hi - v_lo), ("inhibitory", lo, a_lo, a_lo - v_hi)):
                if max(cur[r], abs(c), abs(a), abs(dv)) >= top:
                    fail(f"population {p['name']!r} neuron {j} {r}: current up to {c:g} nA x tau_m/cm {r_m:g} "
                         f"gives alpha = {a:g} mV (alpha - V up to {dv:g} mV), outside s16.15's range "
                         f"(|x| < {top})")


def build(sim, net, trial):
    pops = {}
    for p in net["populations"]:
        pop = sim.Population(p["size"], sim.IF_curr_exp(**p["params"]), label=p["name"])
        pop.initialize(v=0.0)
        pop.record("spikes")
        pops[p["name"]] = pop
    for i in net["inputs"]:
        times = trial["spike_times"].get(i["name"])
        times = times if times and any(times) else []  # a silent input: sPyNNaker refuses a list of empty lists
        pops[i["name"]] = sim.Population(i["size"], sim.SpikeSourceArray(spike_times=times), label=i["name"])
    for pr in net["projections"]:
        if pr["connections"]:
            sim.Projection(pops[pr["pre"]], pops[pr["post"]],
                           sim.FromListConnector(pr["connections"], column_names=["weight", "delay"]),
                           sim.StaticSynapse(), receptor_type=pr["receptor"], label=pr["name"])
    return pops


def reset_times(net, steps):
    """Grid steps at which a population's voltage is cleared (its reset_interval)."""
    out = {}
    for r in net["resets"]:
        start = r["offset"] or r["interval"]
        for k in range(start, steps, r["interval"]):
            out.setdefault(k + net["t0"], []).append(r["population"])
    return out


def clear_voltage(pop, simulator):
    if simulator == "spinnaker":
        try:  # sPyNNaker reads the state back from the machine and rewrites it before the next run
            pop.set_state(v=0.0)
        except Exception as e:  # a virtual board has no machine to read from (DataNotYetAvialable)
            fail(f"sPyNNaker's set_state could not reset {pop.label!r} ({type(e).__name__}: {e}); a virtual "
                 f"board cannot run the scheduled resets: use --map-only, or --simulator nest")
    else:
        pop.initialize(v=0.0)  # pyNN.nest sets V_m of the running network


def decide(spikes, readout):
    """The readout's rule on the trial's spikes (first_spike or most_spikes; ties as the readout says)."""
    if readout["rule"] == "most_spikes":
        counts = [len([s for s in st if s >= 0]) for st in spikes]
        best = max(counts, default=0)
        winners = [c for c, n in enumerate(counts) if n == best]
        if best == 0 or (readout.get("tie") == "none" and len(winners) > 1):
            return -1
        return winners[0]
    first = [min([s for s in st if s >= 0], default=None) for st in spikes]
    fired = sorted((s, c) for c, s in enumerate(first) if s is not None)
    if not fired:
        return -1
    if readout.get("tie") == "none" and len(fired) > 1 and fired[1][0] == fired[0][0]:
        return -1
    return fired[0][1]


def run_trial(sim, simulator, net, stim, trial, map_only):
    dt = net["dt_ms"]
    longest = max([c[3] for pr in net["projections"] for c in pr["connections"]] + [dt])
    if simulator == "nest":
        sim.setup(timestep=dt, min_delay=dt, max_delay=max(longest, 10 * dt), spike_precision="on_grid")
    else:
        sim.setup(timestep=dt, min_delay=dt)
    pops = build(sim, net, trial)
    steps = stim["steps"]
    t_stop = (steps + net["t0"] + 1) * dt
    if map_only:
        sim.run(t_stop)
        sim.end()
        return None
    t = 0.0
    for n, names in sorted(reset_times(net, steps).items()):
        sim.run(n * dt - t)
        t = n * dt
        for name in names:
            clear_voltage(pops[name], simulator)
    sim.run(t_stop - t)
    spikes = {}
    for p in net["populations"]:
        seg = pops[p["name"]].get_data("spikes").segments[0]
        trains = sorted(seg.spiketrains, key=lambda st: int(st.annotations.get("source_index", 0)))
        spikes[p["name"]] = [[int(round(float(s) / dt)) - net["t0"] - 1 for s in st] for st in trains]
    sim.end()
    out = {"label": trial.get("label"), "spikes": spikes}
    ro = net.get("readout")
    if ro:
        out["decision"] = decide(spikes[ro["population"]], ro)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trial", type=int, default=None, help="run only this example trial")
    ap.add_argument("--map-only", action="store_true", help="one run of the network (mapping), no results")
    ap.add_argument("--simulator", choices=("spinnaker", "nest"), default="spinnaker",
                    help="pyNN.spiNNaker (default) or pyNN.nest")
    args = ap.parse_args()
    try:
        net = json.loads((HERE / "data" / "network.json").read_text(encoding="utf-8"))
        stim = json.loads((HERE / "data" / "stimulus.json").read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        fail(f"cannot read the bundle's data/: {e}")
    check(net)
    check_alpha(net)
    if args.trial is not None and not 0 <= args.trial < len(stim["trials"]):
        fail(f"--trial must be in 0..{len(stim['trials']) - 1}, got {args.trial}")
    if args.simulator == "nest":
        import logging
        import os

        os.environ.setdefault("PYNEST_QUIET", "1")
        logging.getLogger("PyNN").setLevel(logging.ERROR)  # "NEST does not allow setting an initial value ..."
        import pyNN.nest as sim
    else:
        import pyNN.spiNNaker as sim

    index = range(len(stim["trials"])) if args.trial is None else [args.trial]
    if args.map_only:
        run_trial(sim, args.simulator, net, stim, stim["trials"][index[0]], True)
        return
    trials = [run_trial(sim, args.simulator, net, stim, stim["trials"][b], False) for b in index]
    results = {"simulator": args.simulator, "trials": trials}
    if net.get("readout"):
        ref = stim.get("reference_decisions")
        results["decisions"] = [t["decision"] for t in trials]
        if ref is not None:
            results["reference_decisions"] = [ref[b] for b in index]
            same = [a == b for a, b in zip(results["decisions"], results["reference_decisions"])]
            results["agreement"] = sum(same) / len(same)
    (HERE / "results.json").write_text(json.dumps(results, indent=1), encoding="utf-8")
    for t in trials:
        print(t.get("label"), "->", t.get("decision"))
    if "agreement" in results:
        print(f"agreement with the reference: {results['agreement']:.3f} over {len(trials)} trials")


if __name__ == "__main__":
    main()
