"""Network/algorithm agreement against the interval between contacts, fixed and irregular, 10 ms to 2 s.

Each run is ``rankorder experiment traversal --backend numpy`` (sigma 0.05,
50 training and 200 test traversals per object, seed S) with the contacts'
onsets drawn as the row says, training and test alike:

- ``fixed``: every interval the same (``--contact-interval T``);
- ``lognormal``: every interval 60 ms times exp(N(0, J)), at least 25 ms
  (``--onset-jitter J``);
- ``uniform``: every interval uniform in [lo, hi].

``--network now`` is the network as built (latches that do not leak);
``--network before`` the same with the latches leaking over ``hold`` = 150 ms
and no ``forget`` input (``rankorder.traversal.with_leaking_latches``), the
form it had before. An interval the network refuses is recorded with the
one-line refusal. Rows are merged into benchmarks/results/jitter_agreement.json
by (network, kind, parameter), so the rows can be run in parts; the figure
benchmarks/results/jitter_agreement.png is drawn from every row recorded.

    python benchmarks/jitter_agreement.py --network now --kinds fixed
    python benchmarks/jitter_agreement.py --network now --kinds lognormal,uniform
    python benchmarks/jitter_agreement.py --network before --kinds fixed
    python benchmarks/jitter_agreement.py --network before --kinds lognormal,uniform
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402

FIXED = (0.010, 0.015, 0.020, 0.021, 0.025, 0.030, 0.040, 0.060, 0.100, 0.150, 0.160, 0.200, 0.300, 0.500,
         0.700, 1.0, 1.5, 2.0)
LOGNORMAL = (0.5, 1.0, 2.0)
UNIFORM = ((0.025, 0.100), (0.100, 0.300), (0.025, 1.0), (0.300, 2.0))
FLOOR = 0.025   # the experiment's floor of a jittered draw (rankorder.experiments.traversal.MIN_INTERVAL)
MEDIAN = 0.060  # the network's contact period: the median of a jittered draw


def draw(kind: str, param, n: int, rng: np.random.Generator) -> np.ndarray:
    """Onsets (n, 3) in seconds, drawn as ``rankorder experiment traversal`` draws them for fixed and lognormal."""
    from rankorder.traversal import jittered_onsets

    if kind == "fixed":
        return jittered_onsets((n, 3), param, 0.0, rng)
    if kind == "lognormal":
        return jittered_onsets((n, 3), MEDIAN, param, rng, FLOOR)
    gaps = rng.uniform(param[0], param[1], (n, 2))
    return np.concatenate([np.zeros((n, 1)), np.cumsum(gaps, axis=1)], axis=1)


def one_run(network: str, kind: str, param, seed: int) -> dict:
    from rankorder import backends
    from rankorder.algorithm import TemporalClassifier
    from rankorder.errors import RankorderError
    from rankorder.synthetic import TRAVERSAL_OBJECTS, dataset
    from rankorder.traversal import train_and_test, traversal_network, with_leaking_latches

    rng = np.random.default_rng(seed)  # the experiment's order of draws: training set, test set, their onsets
    train_x, train_y = dataset(TRAVERSAL_OBJECTS, 0.05, 50, rng, "feature")
    test_x, test_y = dataset(TRAVERSAL_OBJECTS, 0.05, 200, rng, "feature")
    train_on, test_on = draw(kind, param, len(train_y), rng), draw(kind, param, len(test_y), rng)
    algo = TemporalClassifier(timing="relative").fit(train_x, train_y, train_on).predict(test_x, test_on)
    net = traversal_network(3, 2)
    net = with_leaking_latches(net) if network == "before" else net
    try:
        pred = train_and_test(backends.get("numpy").compile(net), train_x, train_y, test_x, None, train_on,
                              test_on).decisions()
    except RankorderError as e:
        return {"refused": str(e)}
    gaps = np.diff(test_on, axis=1)
    return {"agreement": float(np.mean(pred == algo)), "network_accuracy": float(np.mean(pred == test_y)),
            "test_intervals_s": [float(gaps.min()), float(gaps.max())]}


def rows_for(network: str, kinds, seeds: int) -> list[dict]:
    cases = {"fixed": FIXED, "lognormal": LOGNORMAL, "uniform": UNIFORM}
    out = []
    for kind in kinds:
        for param in cases[kind]:
            runs = [one_run(network, kind, param, s) for s in range(seeds)]
            row = {"network": network, "kind": kind, "param": list(param) if kind == "uniform" else param}
            if any("refused" in r for r in runs):
                row["refused"] = next(r["refused"] for r in runs if "refused" in r)
            else:
                a = [r["agreement"] for r in runs]
                row.update(agreement_runs=a, agreement_mean=float(np.mean(a)), agreement_min=float(np.min(a)),
                           network_accuracy_runs=[r["network_accuracy"] for r in runs],
                           test_intervals_s=[min(r["test_intervals_s"][0] for r in runs),
                                             max(r["test_intervals_s"][1] for r in runs)])
            out.append(row)
            print(network, kind, param, row.get("agreement_mean", "refused"), file=sys.stderr, flush=True)
    return out


def figure(rows: list[dict]) -> None:
    plt = common.pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 3.8), gridspec_kw={"width_ratios": [3, 2]})
    style = {"before": ("C3", "s", "latches leaking over 150 ms (before)"),
             "now": ("C0", "o", "latches that do not leak (now)")}  # now drawn last, on top
    for net, (color, marker, label) in style.items():
        fx = sorted((r for r in rows if r["network"] == net and r["kind"] == "fixed" and "refused" not in r),
                    key=lambda r: r["param"])
        if fx:
            a.plot([r["param"] * 1e3 for r in fx], [r["agreement_mean"] for r in fx], marker=marker, color=color,
                   label=label, markersize=8 if net == "before" else 5)
            a.scatter([r["param"] * 1e3 for r in fx], [r["agreement_min"] for r in fx], marker="_", color=color)
    refused = [r["param"] * 1e3 for r in rows if r["kind"] == "fixed" and "refused" in r]
    if refused:
        a.axvspan(min(refused) * 0.9, 21, color="grey", alpha=0.2, label="refused (< 21 ms)")
    a.axhline(0.95, color="grey", ls="--", lw=0.8)
    a.axhline(0.5, color="grey", ls=":", lw=0.8)
    a.set_xscale("log")
    a.set_xlabel("interval between contacts (ms), fixed")
    a.set_ylabel("agreement with the algorithm")
    a.set_ylim(0.4, 1.02)
    a.set_title("fixed intervals: mean over seeds (bar: min)")
    a.legend(fontsize=7, loc="lower left")
    irr = [(r["kind"], r["param"]) for r in rows if r["kind"] != "fixed" and r["network"] == "now"]
    names = [f"J = {p}" if k == "lognormal" else f"U({p[0] * 1e3:g}-{p[1] * 1e3:g} ms)" for k, p in irr]
    x = np.arange(len(irr))
    for j, (net, (color, _, label)) in enumerate(style.items()):
        vals = []
        for kind, param in irr:
            r = next((r for r in rows if r["network"] == net and r["kind"] == kind and r["param"] == param), None)
            vals.append(np.nan if r is None or "refused" in r else r["agreement_mean"])
        b.bar(x + (j - 0.5) * 0.38, vals, 0.38, color=color, label=label)
    b.axhline(0.95, color="grey", ls="--", lw=0.8)
    b.axhline(0.5, color="grey", ls=":", lw=0.8)
    b.set_xticks(x, names, rotation=30, ha="right", fontsize=8)
    b.set_ylim(0.4, 1.02)
    b.set_title("irregular intervals (lognormal: median 60 ms)")
    fig.tight_layout()
    common.save_figure(fig, "jitter_agreement")
    plt.close(fig)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--network", choices=("now", "before"), default="now")
    ap.add_argument("--kinds", default="fixed,lognormal,uniform")
    ap.add_argument("--figure-only", action="store_true", help="redraw the figure from the recorded rows")
    a = ap.parse_args(argv)
    if a.figure_only:
        out = json.loads((common.RESULTS / "jitter_agreement.json").read_text())
        figure(out["rows"])
        return out
    kinds = [k for k in a.kinds.split(",") if k]
    path = common.RESULTS / "jitter_agreement.json"
    old = json.loads(path.read_text()) if path.exists() else {}
    new = rows_for(a.network, kinds, a.seeds)
    keys = {(r["network"], r["kind"], json.dumps(r["param"])) for r in new}
    kept = [r for r in old.get("rows", []) if "network" in r and (r["network"], r["kind"], json.dumps(r["param"]))
            not in keys]
    order = {"fixed": 0, "lognormal": 1, "uniform": 2}
    rows = sorted(kept + new, key=lambda r: (r["network"] != "now", order[r["kind"]], json.dumps(r["param"])))
    out = {"benchmark": "jitter_agreement", "machine": common.machine(), "seeds": a.seeds,
           "command": "rankorder experiment traversal --backend numpy --seed S with --contact-interval T (fixed) "
                      "or --onset-jitter J (lognormal); uniform: the same run with uniform intervals",
           "runs": {**old.get("runs", {}), a.network + ":" + a.kinds: " ".join(["python benchmarks/jitter_agreement.py"]
                                                                             + (argv or sys.argv[1:]))},
           "rows": rows}
    common.write("jitter_agreement", out)
    figure(rows)
    return out


if __name__ == "__main__":
    main()
