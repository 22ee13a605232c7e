"""A one-to-one projection between two large populations: build, save, load and run on the reference, measured.

The network: a spike input of n neurons -> one_to_one -> population ``a`` (n LIF)
-> one_to_one (delay 2, one weight per neuron) -> population ``b`` (n LIF). The
model stores one weight per synapse, so this needs O(n) memory; before it stored
a dense n x n matrix (for n = 10^7: 728 TiB of weights plus 91 TiB of mask).
Each stage's wall time and the peak resident memory are measured in a fresh
process; every stage runs with dense views refused, so a dense matrix anywhere
fails the run.

    python benchmarks/sparse_projection.py                      # n = 10^7, writes results/sparse_projection.json
    python benchmarks/sparse_projection.py --neurons 100000     # a smaller point
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402


def measure(n: int, steps: int, engine: str) -> dict:
    from rankorder import budget
    from rankorder.backends import get
    from rankorder.model import LIF, Network, Projection, SpikeInput, load, save

    def refuse(self, kind):
        raise AssertionError(f"a dense {kind} matrix of projection {self.name!r} was asked for")

    Projection._dense_view = refuse  # this process only: the benchmark proves no dense matrix is made
    common.mark_baseline()
    stages, t0 = {}, time.perf_counter()

    def stage(name):
        nonlocal t0
        now = time.perf_counter()
        stages[name] = {"wall_s": round(now - t0, 3), "rss_mib": round(common.current_rss_mib(), 1),
                        "peak_rss_mib": round(common.peak_rss_mib(), 1)}
        t0 = now

    w = np.linspace(0.0, 1.0, n)
    net = Network((LIF("a", n, du=1.0, dv=1.0, vth=0.5), LIF("b", n, du=1.0, dv=1.0, vth=0.5)),
                  (SpikeInput("in", n),),
                  (Projection("in_a", "in", "a", "one_to_one", 1.0),
                   Projection("a_b", "a", "b", "one_to_one", w, delay=2)))
    stage("build")
    with tempfile.TemporaryDirectory() as d:
        path = save(net, Path(d) / "network.json")
        size = path.stat().st_size
        stage("save")
        back = load(path)
        stage("load")
    assert back == net
    compiled = get("numpy").compile(back, engine=engine)
    stage("compile")
    stim = np.zeros((1, steps, n), dtype=bool)
    stim[0, 0, ::1000] = True
    result = compiled.run(steps, {"in": stim})
    stage("run")
    a, b = result.spikes["a"], result.spikes["b"]
    expect_b = int((w[stim[0, 0]] > 0.5).sum()) if steps > 3 else 0
    ok = len(a) == int(stim.sum()) and len(b) == expect_b
    return {"neurons_per_population": n, "steps": steps, "engine": compiled.engine, "file_bytes": size,
            "synapses": sum(p.n_synapses for p in net.projections), "spikes": {"a": len(a), "b": len(b)},
            "spikes_as_expected": ok, "stages": stages,
            "network_estimate_bytes": budget.network_bytes(3 * n, 2 * n),
            "dense_matrix_bytes_avoided": 2 * 9 * n * n, "load_average": list(os.getloadavg())}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--neurons", type=int, default=10**7)
    ap.add_argument("--steps", type=int, default=5)
    ap.add_argument("--engine", default="auto", choices=["auto", "c", "numpy"])
    ap.add_argument("--child", action="store_true", help="measure in this process and print its JSON")
    a = ap.parse_args(argv)
    if a.child:
        common.emit(measure(a.neurons, a.steps, a.engine))
        return {}
    r = common.child("sparse_projection.py", "--neurons", str(a.neurons), "--steps", str(a.steps),
                     "--engine", a.engine)
    data = {"benchmark": "sparse_projection", "machine": common.machine(),
            "command": f"python benchmarks/sparse_projection.py --neurons {a.neurons} --steps {a.steps}",
            "result": r}
    common.write("sparse_projection", data)
    print(json.dumps(r, indent=1), file=sys.stderr)
    if not r.get("ok") or not r.get("spikes_as_expected"):
        raise SystemExit(f"sparse_projection: failed: {r.get('error', r)}")
    return data


if __name__ == "__main__":
    main()
