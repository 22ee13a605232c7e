"""Run a rankorder network exported by `rankorder export --target spinnaker` on SpiNNaker (sPyNNaker).

    python run_spinnaker.py                 # every example trial, on the board in ~/.spynnaker.cfg
    python run_spinnaker.py --trial 0       # one trial
    python run_spinnaker.py --map-only      # one run of the whole network, e.g. on a virtual board

Standalone: needs sPyNNaker (pip install spynnaker) and the data/ folder beside it, not rankorder.
Weights are frozen (the trained ones); plasticity is not run on the board.
"""

import argparse
import json
import pathlib

HERE = pathlib.Path(__file__).resolve().parent


def build(sim, net, trial):
    pops = {}
    for p in net["populations"]:
        pop = sim.Population(p["size"], sim.IF_curr_exp(**p["params"]), label=p["name"])
        pop.initialize(v=0.0)
        pop.record("spikes")
        pops[p["name"]] = pop
    for i in net["inputs"]:
        times = trial["spike_times"].get(i["name"]) or [[] for _ in range(i["size"])]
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


def run_trial(sim, net, stim, trial, map_only):
    dt = net["dt_ms"]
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
            pops[name].initialize(v=0.0)
    sim.run(t_stop - t)
    spikes = {}
    for p in net["populations"]:
        seg = pops[p["name"]].get_data("spikes").segments[0]
        spikes[p["name"]] = [[int(round(float(s) / dt)) - net["t0"] - 1 for s in st] for st in seg.spiketrains]
    sim.end()
    out = {"label": trial.get("label"), "spikes": spikes}
    ro = net.get("readout")
    if ro:
        first = [min([s for s in st if s >= 0], default=None) for st in spikes[ro["population"]]]
        fired = [(s, c) for c, s in enumerate(first) if s is not None]
        out["decision"] = min(fired)[1] if fired else -1
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trial", type=int, default=None, help="run only this example trial")
    ap.add_argument("--map-only", action="store_true", help="one run of the network (mapping), no results")
    args = ap.parse_args()
    net = json.loads((HERE / "data" / "network.json").read_text())
    stim = json.loads((HERE / "data" / "stimulus.json").read_text())
    import pyNN.spiNNaker as sim

    trials = stim["trials"] if args.trial is None else [stim["trials"][args.trial]]
    if args.map_only:
        run_trial(sim, net, stim, trials[0], True)
        return
    results = [run_trial(sim, net, stim, t, False) for t in trials]
    (HERE / "results.json").write_text(json.dumps(results, indent=1))
    for r in results:
        print(r.get("label"), "->", r.get("decision"))


if __name__ == "__main__":
    main()
