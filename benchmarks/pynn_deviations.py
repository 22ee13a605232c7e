"""Measured deviations of the PyNN backend (NEST, Brian2) from the reference, and NEST vs Brian2.

    PYTHONPATH=src:. python benchmarks/pynn_deviations.py [OUT.json] [--random N]

For each conformance scenario (and N random networks): the largest per-neuron spike-count difference,
the largest first-spike difference in steps (per population), the largest weight difference relative
to the weight range, and decision agreement where the network has a readout. Writes JSON.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from rankorder import backends
from rankorder.backends.numpy import BACKEND as REFERENCE
from tests.conformance import scenarios
from tests.conformance.compare import run_all


def _first(raster):
    return np.where(raster.any(axis=1), raster.argmax(axis=1), -1)


def deviation(refs, gots) -> dict:
    count = first = weight = 0.0
    agree = []
    per_pop: dict[str, dict] = {}
    for r, g in zip(refs, gots):
        for pop in r.spikes:
            c = int(np.abs(r.counts(pop) - g.counts(pop)).max(initial=0))
            fr, fg = _first(r.raster(pop)), _first(g.raster(pop))
            both = (fr >= 0) & (fg >= 0)
            f = int(np.abs(fr[both] - fg[both]).max()) if both.any() else 0
            d = per_pop.setdefault(pop, {"count": 0, "first_step": 0})
            d["count"], d["first_step"] = max(d["count"], c), max(d["first_step"], f)
            count, first = max(count, c), max(first, f)
        for name in r.weights:
            span = max(np.ptp(r.weights[name]), 1e-12)
            weight = max(weight, float(np.abs(g.weights[name] - r.weights[name]).max() / span))
        if r.network.readout is not None:
            agree.append(float(np.mean(r.decisions() == g.decisions())))
    return {"count": count, "first_step": first, "weight_rel": round(weight, 4), "per_population": per_pop,
            "decision_agreement": agree}


def main() -> None:
    args = sys.argv[1:]
    n_random = 0
    if "--random" in args:
        i = args.index("--random")
        n_random = int(args[i + 1])
        del args[i:i + 2]
    out = Path(args[0] if args else "benchmarks/results/pynn_deviations.json")
    pynn = backends.get("pynn")
    cases = [(name, fn) for name, fn in scenarios.ALL.items()]
    cases += [(f"random_{s}_{'plastic' if p else 'static'}", (lambda s=s, p=p: scenarios.random_network(s, p)))
              for s in range(n_random) for p in (False, True)]
    rows = []
    for name, fn in cases:
        net, runs = fn()
        refs = run_all(REFERENCE, {}, net, runs)
        row = {"scenario": name}
        got = {}
        for sim in ("nest", "brian2"):
            t = time.time()
            try:
                got[sim] = run_all(pynn, {"simulator": sim}, net, runs)
                row[sim] = deviation(refs, got[sim])
            except ValueError as e:  # RankorderError: a construct this simulator refuses
                row[sim] = {"refused": str(e)}
            row[sim]["seconds"] = round(time.time() - t, 2)
        if "nest" in got and "brian2" in got:
            row["nest_vs_brian2"] = deviation(got["nest"], got["brian2"])
        rows.append(row)
        print(json.dumps(row), flush=True)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"rows": rows}, indent=1) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
