"""The PyNN backend's departure on the trained traversal network's test, predicted by the reference.

Each PyNN neuron answers one step after the reference's (docs/backends.md). On the path that replays the previous
packet (features -> onset -> tick -> hold -> previous -> detect_c) there are four neurons before the detectors, on
the gate's (features -> echo 1 -> echo 2 -> echo 3 -> detect_c) three: so on PyNN a previous-packet spike reaches
the detectors one step later, relative to the gate, than in the reference. The reference run of the same trained
network with every ``order_c`` projection one step longer (``order_one_step_later``) is that timing: this script
runs it on scale.py's data and workload (seed 0, two training and ``--test`` test traversals per class) and, with
``--nest``, runs the PyNN backend on NEST too and compares the two spike by spike (each population's spikes equal
up to one constant shift of steps, the reported lag).

``--stand-ins`` also runs that prediction with the PyNN stand-ins for ``d = 0`` and ``d = 1`` as the reference's
``du``, ``dv`` (``with_stand_ins``) and lists the spikes in which it departs; ``--trials`` runs a subset of the test
trials (each starts from rest, on both sides); ``--cells`` compares a PyNN row's conformance cells under two
synapse stand-ins.

    python benchmarks/pynn_lag.py --features 64 --classes 77          # the prediction at 77 x 64 (~2 min, 8 GB)
    python benchmarks/pynn_lag.py --features 32 --classes 10 --nest   # and NEST's test, compared (~1 min)
    python benchmarks/pynn_lag.py --features 64 --classes 77 --stand-ins --nest --trials 0,4 --out pynn_lag_64x77_nest

Output: benchmarks/results/pynn_lag.json (or ``--out``), one entry per size (``FxC``, with the trials and NEST's
stand-in when given), kept across runs.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
import types
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402


def one_step_later(net, which):
    """``net`` with every projection ``p`` for which ``which(p)`` holds one step longer."""
    return dataclasses.replace(net, projections=tuple(
        dataclasses.replace(p, delay=p.delay + 1) if which(p) else p for p in net.projections))


def order_one_step_later(net):
    """``net`` with every order projection (previous -> detect_c) one step longer: the reference's form of the
    timing the PyNN backend gives the trained traversal network."""
    return one_step_later(net, lambda p: p.name.startswith("order_"))


def with_stand_ins(net, which=("du", "dv"), only=None, **profile):
    """``net`` with the PyNN backend's stand-ins for ``d = 1`` and ``d = 0`` as the reference's ``du``, ``dv``: a
    current or voltage that should forget at once keeps ``exp(-dt / tau_fast)`` of itself per step (synapse
    ``exp(-100)``, which leaves ``du`` 1.0 exactly, ``exp(-16)`` ~ 1.1e-7 before; membrane ``exp(-17)``), one that
    should keep everything loses ``-expm1(-dt / tau_slow)`` (~1e-8) per step (translation.py,
    ``PROFILES["simulator"]``). IF_curr_exp on the grid is then the reference's
    update with these ``du``, ``dv`` (docs/backends.md), so that, with ``order_one_step_later``, the reference gives
    NEST's spikes up to rounding. ``which``: the stand-ins modelled (``du``: the synapses', ``dv``: the
    membranes'); ``only``: the populations whose names start with one of these (all when None); ``profile``:
    other stand-in time constants (in steps: ``fast_syn``, ``fast_mem``, ``slow_syn``, ``slow_mem``). The
    readout's ``lam`` follows its population's ``dv``."""
    import math

    from rankorder.backends.pynn import translation as tr

    f = {**tr.PROFILES["simulator"], **profile}

    def stand_in(d, kind):
        return -math.expm1(-1.0 / f[f"fast_{kind}"]) if d >= 1.0 else -math.expm1(-1.0 / f[f"slow_{kind}"])

    pops = []
    for p in net.populations:
        if p.reset_interval > 0 and p.dv >= 1.0:
            raise ValueError(f"with_stand_ins: {p.name!r} is run swapped on PyNN; not modelled")
        if only is None or p.name.startswith(tuple(only)):
            du = stand_in(p.du, "syn") if "du" in which and p.du in (0.0, 1.0) else p.du
            dv = stand_in(p.dv, "mem") if "dv" in which and p.dv in (0.0, 1.0) else p.dv
            p = dataclasses.replace(p, du=du, dv=dv)
        pops.append(p)
    readout = net.readout
    if readout is not None:
        keep = 1.0 - next(p.dv for p in pops if p.name == readout.population)
        readout = dataclasses.replace(readout, lam=keep ** (readout.contact_period / net.dt))  # checked to 1e-15
    return dataclasses.replace(net, populations=tuple(pops), readout=readout)


def every_projection_one_step_later(net):
    """``net`` with every projection out of a population (not an input) one step longer: each PyNN neuron answering
    one step after the reference's, in the reference's terms, on every path. On ``traversal_small`` this is PyNN's
    timing spike for spike (tests/backends/test_pynn.py)."""
    inputs = {i.name for i in net.inputs}
    return one_step_later(net, lambda p: p.pre not in inputs)


def total(result) -> int:
    return int(sum(len(s) for s in result.spikes.values()))


def compare(late, got) -> dict:
    """Population -> [spikes of the predicted run, of the PyNN run, the shifts in steps (PyNN minus predicted) of its
    neurons, or None when they are not equal up to one constant shift per neuron (the reported lag: one per
    population, one per stage of ``echo``)]."""
    out = {}
    for pop in late.spikes:
        a, b = late.spikes[pop], got.spikes[pop]  # rows (trial, step, neuron), sorted
        shifts = None
        if len(a) == len(b):
            ka, kb = np.lexsort((a[:, 1], a[:, 0], a[:, 2])), np.lexsort((b[:, 1], b[:, 0], b[:, 2]))
            a, b = a[ka], b[kb]  # by neuron, trial, step
            d = b[:, 1] - a[:, 1]
            one = [len(set(d[a[:, 2] == n].tolist())) == 1 for n in np.unique(a[:, 2])]
            if np.array_equal(a[:, [0, 2]], b[:, [0, 2]]) and all(one):
                shifts = sorted(set(d.tolist()))
        out[pop] = [len(late.spikes[pop]), len(got.spikes[pop]), shifts]
    return out


def _keys(rows: np.ndarray, steps: int, size: int) -> np.ndarray:
    return (rows[:, 0] * steps + rows[:, 1]) * size + rows[:, 2]


def only_in(a, b, steps: int) -> dict:
    """Population -> (rows (trial, step, neuron) of ``a`` not in ``b``, rows of ``b`` not in ``a``), for the
    populations where two results on one clock differ."""
    out = {}
    for pop in a.spikes:
        x, y = a.spikes[pop], b.spikes[pop]
        if x.shape == y.shape and np.array_equal(x, y):
            continue
        size = int(max(x[:, 2].max(initial=0), y[:, 2].max(initial=0))) + 1
        kx, ky = _keys(x, steps, size), _keys(y, steps, size)
        out[pop] = (x[~np.isin(kx, ky)], y[~np.isin(ky, kx)])
    return out


def first_difference(ref, late, steps: int) -> dict | None:
    """The first spike, in (trial, step) order, in one of the reference's and the predicted run's results only (the
    two are on the same clock: lengthening order_c moves no spike that reaches the detectors through the gate)."""
    best = None
    for pop, sides in only_in(ref, late, steps).items():
        for side, rows in zip(("reference only", "predicted only"), sides):
            if len(rows):
                first = min(map(tuple, rows.tolist()))
                if best is None or first[:2] < (best["trial"], best["step"]):
                    best = {"population": pop, "trial": int(first[0]), "step": int(first[1]),
                            "neuron": int(first[2]), "in": side}
    return best


def departures(late, si, steps: int) -> dict:
    """The spikes in which the reference with the stand-ins (``si``) departs from the prediction (``late``): per
    population, the rows (trial, step, neuron) in one only, and the count per trial (more minus fewer)."""
    rows, by_trial = {}, {}
    for pop, (fewer, more) in only_in(late, si, steps).items():
        rows[pop] = {"only_with_stand_ins": more.tolist(), "only_predicted": fewer.tolist()}
        for t in more[:, 0].tolist():
            by_trial[t] = by_trial.get(t, 0) + 1
        for t in fewer[:, 0].tolist():
            by_trial[t] = by_trial.get(t, 0) - 1
    return {"by_population": rows, "net_by_trial": {str(t): n for t, n in sorted(by_trial.items())}}


def nest_departures(late, got, steps: int) -> dict:
    """Population -> the rows (trial, step, neuron) that the PyNN run has and the prediction lacks, and those it
    lacks, on the prediction's clock (the PyNN steps less the population's lag, the shift of its neurons' first
    spikes), for the populations where the two differ in count."""
    out = {}
    for pop in late.spikes:
        a, b = late.spikes[pop], got.spikes[pop]
        if len(a) == len(b) or not len(a) or not len(b):
            continue
        lags = [int(b[b[:, 2] == n, 1][0] - a[a[:, 2] == n, 1][0]) for n in np.unique(a[:, 2])[:20]
                if (b[:, 2] == n).any()]
        lag = max(set(lags), key=lags.count)
        later = a.copy()
        later[:, 1] += lag
        fewer, more = only_in(types.SimpleNamespace(spikes={pop: later}), types.SimpleNamespace(spikes={pop: b}),
                              steps + lag)[pop]
        more[:, 1] -= lag
        fewer[:, 1] -= lag
        out[pop] = {"lag": lag, "only_pynn": more.tolist(), "only_predicted": fewer.tolist()}
    return out


def nest_run(trained, run, fast_syn=None):
    """The PyNN backend's run on NEST; ``fast_syn``: with this synapse stand-in (steps) for du = 1 in place of
    translation.py's (``PROFILES["simulator"]["fast_syn"]``, restored after)."""
    from rankorder import backends
    from rankorder.backends.pynn import translation as tr

    profile = tr.PROFILES["simulator"]
    saved = profile["fast_syn"]
    if fast_syn is not None:
        profile["fast_syn"] = fast_syn
    try:
        return backends.get("pynn").compile(trained, simulator="nest", threads=1).run(**run)
    finally:
        profile["fast_syn"] = saved


def point(features: int, classes: int, test: int, nest: bool, stand_ins=None, trials=None, nest_fast_syn=None) -> dict:
    """``stand_ins``: None, or the keyword arguments of ``with_stand_ins`` for the prediction with stand-ins;
    ``nest_fast_syn``: the NEST run with this synapse stand-in (steps) in place of translation.py's."""
    from rankorder import backends

    from rankorder.conformance.scenarios import traversal_trained

    t0 = time.perf_counter()
    numpy = backends.get("numpy")
    trained, (run,) = traversal_trained(features, classes, test)
    steps = run["steps"]
    labels = np.repeat(np.arange(classes), test)
    if trials is not None:  # the test trials are independent (each starts from rest): these ones alone, renumbered
        run = dict(steps=steps, stimulus={k: v[list(trials)] for k, v in run["stimulus"].items()})
        labels = labels[list(trials)]
    ref = numpy.compile(trained).run(**run)
    late_net = order_one_step_later(trained)
    late = numpy.compile(late_net).run(**run)
    r = {"features": features, "classes": classes, "test_trials": len(labels), "trials": trials,
         "reference": {"test_spikes": total(ref), "accuracy": float(np.mean(ref.decisions() == labels))},
         "order_one_step_later": {"test_spikes": total(late), "accuracy": float(np.mean(late.decisions() == labels))},
         "first_difference": first_difference(ref, late, steps)}
    del ref
    predictions = {"order_one_step_later": late}
    if stand_ins:
        from rankorder.backends.pynn import translation as tr

        stand_ins = {"fast_syn": tr.PROFILES["simulator"]["fast_syn"], **stand_ins}  # recorded as used
        si = numpy.compile(with_stand_ins(late_net, **stand_ins)).run(**run)
        predictions["with_stand_ins"] = si
        r["with_stand_ins"] = {"modelled": stand_ins, "test_spikes": total(si), "accuracy": float(np.mean(si.decisions() == labels)),
                               **departures(late, si, steps)}
    r["reference_s"] = time.perf_counter() - t0
    if nest:
        t = time.perf_counter()
        from rankorder.backends.pynn import translation as tr

        nest_fast_syn = tr.PROFILES["simulator"]["fast_syn"] if nest_fast_syn is None else nest_fast_syn
        got = nest_run(trained, run, nest_fast_syn)
        r["pynn_nest"] = {"fast_syn": nest_fast_syn, "test_spikes": total(got), "accuracy": float(np.mean(got.decisions() == labels)),
                          "seconds": time.perf_counter() - t}
        for name, pred in predictions.items():
            by_pop = compare(pred, got)
            r["pynn_nest"]["against_" + name] = {
                "test_spikes": total(pred), "by_population": by_pop,
                "equal_up_to_shift": all(v[2] is not None for v in by_pop.values())}
        r["pynn_nest"]["departures_from_order_one_step_later"] = nest_departures(late, got, steps)
    r["measured_utc"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    return r


def cells(fast_syn_values, row: str = "pynn-nest") -> dict:
    """A PyNN row's cells of the conformance matrix with each synapse stand-in of ``fast_syn_values`` (None:
    translation.py's): grade and errors per cell, to see what another stand-in changes elsewhere. pynn-nest: every
    scenario but the sized ones, and the random networks of the matrix's seeds; pynn-brian2 (slow): the small
    scenarios (``make test``'s)."""
    from rankorder.backends.pynn import translation as tr
    from rankorder.conformance import matrix, scenarios

    (name, cfg), = [(n, c) for n, c in matrix.configurations(["pynn"]) if c.id == row]
    seeds = matrix.RANDOM_SEEDS if row == "pynn-nest" else ()
    built = {f"random(seed={s}, plastic={p})": scenarios.random_network(s, p) for s in seeds for p in (False, True)}
    names = [s for s in scenarios.ALL if s not in scenarios.SIZED] if row == "pynn-nest" else list(scenarios.SMALL)
    profile = tr.PROFILES["simulator"]
    saved = profile["fast_syn"]
    out = {}
    for fast_syn in fast_syn_values:
        profile["fast_syn"] = saved if fast_syn is None else fast_syn
        try:
            row_cells = {}
            for scen in names + list(built):
                cell = matrix.run_cell(name, cfg, "random" if scen in built else scen, built.get(scen))
                row_cells[scen] = {"grade": cell.grade, "declared": cell.declared,
                             "errors": {k: v for k, v in cell.errors.items() if k != "spikes_by_population"}}
        finally:
            profile["fast_syn"] = saved
        out[str(profile["fast_syn"] if fast_syn is None else fast_syn)] = row_cells
    return out


def _trials(text: str) -> list[int]:
    try:
        out = [int(t) for t in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"--trials must be test trial numbers separated by commas, got {text!r}")
    if not out or min(out) < 0 or len(set(out)) != len(out):
        raise argparse.ArgumentTypeError(f"--trials must be distinct test trial numbers >= 0, got {text!r}")
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--features", type=int, default=64)
    ap.add_argument("--classes", type=int, default=77)
    ap.add_argument("--test", type=int, default=2, help="test traversals per class (scale.py's workload: 2)")
    ap.add_argument("--nest", action="store_true", help="also run the PyNN backend on NEST and compare")
    ap.add_argument("--stand-ins", action="store_true",
                    help="also run the prediction with PyNN's stand-ins for d = 0 and d = 1 (with_stand_ins)")
    ap.add_argument("--stand-ins-of", default="du,dv", help="with --stand-ins: du (synapses), dv (membranes) or both")
    ap.add_argument("--stand-ins-for", default=None,
                    help="with --stand-ins: only the populations whose names start with these (e.g. detect_)")
    ap.add_argument("--fast-syn", type=float, default=None,
                    help="with --stand-ins: the synapse's fast stand-in in steps (translation.py's: 1/100; 1/16 before)")
    ap.add_argument("--nest-fast-syn", type=float, default=None,
                    help="with --nest: NEST's synapse stand-in for du = 1 in steps (translation.py's: 1/100; 1/16 before)")
    ap.add_argument("--trials", type=_trials, default=None,
                    help="run only these test trials (e.g. 43,53; numbered 0.. in this order in the output)")
    ap.add_argument("--out", default="pynn_lag", help="results file under benchmarks/results/ (default pynn_lag)")
    ap.add_argument("--cells", type=float, nargs="*", default=None, metavar="FAST_SYN",
                    help="instead: the pynn-nest row's conformance cells with translation.py's synapse stand-in and "
                         "with each of these (steps), written to benchmarks/results/OUT.json under 'cells'")
    ap.add_argument("--row", default="pynn-nest", choices=("pynn-nest", "pynn-brian2"), help="with --cells: the row")
    a = ap.parse_args(argv)
    if a.cells is not None:
        r = {"row": a.row, "cells": cells([None] + a.cells, a.row), "measured_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
             "command": "python benchmarks/pynn_lag.py " + " ".join(argv if argv is not None else sys.argv[1:])}
        common.write(a.out, r)
        for value, row in r["cells"].items():
            print(value, {k: (v["grade"], v["errors"].get("spikes_differ")) for k, v in row.items()})
        return
    if a.trials is not None and max(a.trials) >= a.classes * a.test:
        ap.error(f"--trials: the test has {a.classes * a.test} trials (0..{a.classes * a.test - 1}), got {max(a.trials)}")
    which = tuple(a.stand_ins_of.split(","))
    if not set(which) <= {"du", "dv"}:
        ap.error(f"--stand-ins-of must be du, dv or du,dv, got {a.stand_ins_of!r}")
    for name, v in (("--fast-syn", a.fast_syn), ("--nest-fast-syn", a.nest_fast_syn)):
        if v is not None and not 0 < v:
            ap.error(f"{name} must be > 0 steps, got {v}")
    stand_ins = None
    if a.stand_ins:
        stand_ins = {"which": list(which), "only": None if a.stand_ins_for is None else a.stand_ins_for.split(",")}
        if a.fast_syn is not None:
            stand_ins["fast_syn"] = a.fast_syn
    r = point(a.features, a.classes, a.test, a.nest, stand_ins, a.trials, a.nest_fast_syn)
    r["command"] = "python benchmarks/pynn_lag.py " + " ".join(argv if argv is not None else sys.argv[1:])
    path = common.RESULTS / f"{a.out}.json"
    data = json.loads(path.read_text()) if path.exists() else {}
    key = f"{a.features}x{a.classes}" + ("" if a.trials is None else "_trials_" + ",".join(map(str, a.trials))) + (
        "" if a.nest_fast_syn is None else f"_nest_fast_syn_{a.nest_fast_syn:g}")
    data[key] = r
    common.write(a.out, data)
    brief = {k: v for k, v in r.items() if k not in ("pynn_nest", "with_stand_ins")}
    if "with_stand_ins" in r:
        brief["with_stand_ins"] = {k: v for k, v in r["with_stand_ins"].items() if k != "by_population"}
    if a.nest:
        brief["pynn_nest"] = {k: (v if not k.startswith("against_") else v["equal_up_to_shift"])
                              for k, v in r["pynn_nest"].items()}
    print(json.dumps(brief))


if __name__ == "__main__":
    main()
