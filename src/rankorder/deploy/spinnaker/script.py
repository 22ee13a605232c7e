"""Run a rankorder network exported by `rankorder export --target spinnaker` on SpiNNaker (sPyNNaker), or on NEST.

    python run_spinnaker.py                     # every example trial, on the board in ~/.spynnaker.cfg
    python run_spinnaker.py --trial 0           # one trial
    python run_spinnaker.py --map-only          # one run of the whole network, e.g. on a virtual board
    python run_spinnaker.py --simulator nest    # the same network and trials on pyNN.nest

Standalone: needs sPyNNaker (pip install spynnaker) or PyNN with NEST, and the data/ folder beside it, not
rankorder. Before anything is built, data/network.json and data/stimulus.json are checked against the schema and
sPyNNaker's ranges below (a malformed file: one line naming the file, the field and the value, exit 2), and the
run's cost against its budget (--max-steps). Weights are frozen (the trained ones); plasticity is not run.
Scheduled resets clear the voltage of a population between runs: sPyNNaker's set_state (its initialize has no
effect after a run), PyNN's initialize on NEST. results-SIMULATOR.json (each simulator its own; --out to
choose, inside the bundle or the working directory) holds each trial's spikes and decision, the reference's
decisions carried in data/stimulus.json and the fraction of trials where they agree (none when no spike was
recorded, as on a virtual board).
"""

import argparse
import json
import logging
import os
import pathlib
import stat
import sys
import tempfile

HERE = pathlib.Path(__file__).resolve().parent
log = logging.getLogger("run_spinnaker")


def fail(msg):
    print(f"run_spinnaker: error: {msg}", file=sys.stderr)
    sys.exit(2)


#@SCHEMA@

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
        counts = [len([s for s in train if s >= 0]) for train in spikes]
        best = max(counts, default=0)
        winners = [c for c, n in enumerate(counts) if n == best]
        if best == 0 or (readout.get("tie") == "none" and len(winners) > 1):
            return -1
        return winners[0]
    first = [min([s for s in train if s >= 0], default=None) for train in spikes]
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
        trains = sorted(seg.spiketrains, key=lambda train: int(train.annotations.get("source_index", 0)))
        spikes[p["name"]] = [[int(round(float(s) / dt)) - net["t0"] - 1 for s in train] for train in trains]
    sim.end()
    out = {"label": trial.get("label"), "spikes": spikes}
    ro = net.get("readout")
    if ro:
        out["decision"] = decide(spikes[ro["population"]], ro)
    return out


def positive(text):
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}")
    return n


def output_path(arg, simulator):
    """Where the results go: ``--out`` or the bundle's results-SIMULATOR.json; refused unless its folder is (after
    symlinks) the bundle, the working directory or inside one of them, and unless it is a regular file or new."""
    path = pathlib.Path(arg) if arg else HERE / f"results-{simulator}.json"
    if not path.is_absolute():
        path = pathlib.Path.cwd() / path
    folder = path.parent.resolve()
    inside = [r for r in (HERE, pathlib.Path.cwd().resolve()) if folder == r or r in folder.parents]
    if not inside:
        fail(f"--out {str(path)!r}: the results are written only inside the bundle ({HERE}) or the working "
             f"directory ({pathlib.Path.cwd()})")
    if not folder.is_dir():
        fail(f"--out {str(path)!r}: no folder {str(folder)!r}")
    path = folder / path.name
    if path == HERE / pathlib.Path(__file__).name or folder == HERE / "data" or HERE / "data" in folder.parents:
        fail(f"--out {str(path)!r} is one of the bundle's own files (the script, data/)")
    try:
        file_stat = os.lstat(path)
    except FileNotFoundError:
        return path
    if stat.S_ISLNK(file_stat.st_mode):
        fail(f"--out {str(path)!r} is a symlink (to {os.readlink(path)!r}); the results are written only as a "
             f"regular file, never through a link")
    if not stat.S_ISREG(file_stat.st_mode):
        fail(f"--out {str(path)!r} exists and is not a regular file")
    return path


def write_results(path, results):
    """A temporary file beside ``path``, renamed onto it: nothing half-written, and never through a link."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(json.dumps(results, indent=1))
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def spynnaker_config():
    """The user's sPyNNaker config, where sPyNNaker looks for it; without one, sPyNNaker writes a template to the
    home directory and stops, so the script refuses first."""
    places = [os.path.join(os.path.expanduser("~"), ".spynnaker.cfg")]
    try:
        import appdirs  # sPyNNaker's own dependency, which it asks for the two other places
        places = [os.path.join(appdirs.site_config_dir(), ".spynnaker.cfg"),
                  os.path.join(appdirs.user_config_dir(), ".spynnaker.cfg")] + places
    except ImportError:
        pass
    found = [f for f in places if os.path.isfile(f)]
    if not found:
        fail(f"no sPyNNaker config ({', '.join(places)}): write ~/.spynnaker.cfg for your board (or "
             f"[Machine] virtual_board = True, version = 5), or run --simulator nest")
    return found


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trial", type=int, default=None, help="run only this example trial")
    ap.add_argument("--map-only", action="store_true", help="one run of the network (mapping), no results")
    ap.add_argument("--simulator", choices=("spinnaker", "nest"), default="spinnaker",
                    help="pyNN.spiNNaker (default) or pyNN.nest")
    ap.add_argument("--max-steps", type=positive, default=DEFAULT_MAX_STEPS,
                    help=f"refuse a trial of more steps than this (default {DEFAULT_MAX_STEPS})")
    ap.add_argument("--out", default=None, help="the results file (default: the bundle's results-SIMULATOR.json); "
                                                "inside the bundle or the working directory")
    args = ap.parse_args()
    try:
        net, stim, size = load(str(HERE), LIMITS)
        if args.trial is not None and not 0 <= args.trial < len(stim["trials"]):
            fail(f"--trial must be in 0..{len(stim['trials']) - 1}, got {args.trial}")
        runs = 1 if args.map_only or args.trial is not None else len(stim["trials"])
        check_cost(estimate(net, stim, runs, size), args.max_steps)
    except DataError as e:
        fail(str(e))
    out = None if args.map_only else output_path(args.out, args.simulator)
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("run_spinnaker: %(levelname)s: %(message)s"))
    log.addHandler(handler)
    log.propagate = False
    if args.simulator == "nest":
        os.environ.setdefault("PYNEST_QUIET", "1")
        logging.getLogger("PyNN").setLevel(logging.ERROR)  # "NEST does not allow setting an initial value ..."
        import pyNN.nest as sim
    else:
        spynnaker_config()
        import pyNN.spiNNaker as sim

    index = range(len(stim["trials"])) if args.trial is None else [args.trial]
    if args.map_only:
        run_trial(sim, args.simulator, net, stim, stim["trials"][index[0]], True)
        return
    trials = [run_trial(sim, args.simulator, net, stim, stim["trials"][b], False) for b in index]
    spikes = sum(len(train) for t in trials for trains in t["spikes"].values() for train in trains)
    results = {"simulator": args.simulator, "spikes_recorded": spikes, "trials": trials}
    if net.get("readout"):
        ref = stim.get("reference_decisions")
        results["decisions"] = [t["decision"] for t in trials]
        if ref is not None:
            results["reference_decisions"] = [ref[b] for b in index]
            results["agreement"] = None
            if spikes:
                same = [a == b for a, b in zip(results["decisions"], results["reference_decisions"])]
                results["agreement"] = sum(same) / len(same)
    if not spikes:
        log.warning(f"no spike was recorded in {len(trials)} trial(s) on {args.simulator} (a virtual board "
                    f"returns none): no agreement figure; {out.name} holds empty spike trains")
    write_results(out, results)
    for t in trials:
        print(t.get("label"), "->", t.get("decision"))
    if results.get("agreement") is not None:
        print(f"agreement with the reference: {results['agreement']:.3f} over {len(trials)} trials")
    print(f"results: {out}")


if __name__ == "__main__":
    main()
