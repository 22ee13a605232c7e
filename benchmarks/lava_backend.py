"""Lava backend speed: ms per step of a learning run (one copy) and of a batched test run, per precision and graph.

    PYTHONPATH=src python benchmarks/lava_backend.py [--batch 10] [--out benchmarks/results/lava_backend.json]

``graph`` ``stock`` (the default graph of stock Lava processes) and
``cpu-custom`` (the custom Python-only processes the backend used before) run
on the same machine at the same time, one after the other. The output also
carries ``before``: the same benchmark run on the code before the stock graph
(benchmarks/results/lava_backend_before.json), when that file is there.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

from rankorder import backends
from rankorder.synthetic import TRAVERSAL_OBJECTS, add_noise
from rankorder.io import write_json
from rankorder.traversal import traversal_network
from rankorder.traversal import teacher_bias, test_stimulus, training_stimulus


def measure(precision: str, batch: int, graph: str = "stock") -> dict:
    rng = np.random.default_rng(0)
    net = traversal_network(3, 2)
    lava = backends.get("lava").compile(net, precision=precision, max_batch=batch, graph=graph)
    x = add_noise(np.broadcast_to(TRAVERSAL_OBJECTS[0].features(), (3, 3, 3)), 0.05, "feature", rng)
    stim, steps = training_stimulus(net, x)
    t = time.perf_counter()
    lava.run(steps, stim, learning=True, bias=teacher_bias(net, 0))  # first run: includes building the graph
    first = time.perf_counter() - t
    t = time.perf_counter()
    lava.run(steps, stim, learning=True, bias=teacher_bias(net, 0))
    learn = time.perf_counter() - t
    xt = add_noise(np.broadcast_to(TRAVERSAL_OBJECTS[1].features(), (batch, 3, 3)), 0.05, "feature", rng)
    tstim, tsteps = test_stimulus(net, xt)
    lava.run(tsteps, tstim)
    t = time.perf_counter()
    lava.run(tsteps, tstim)
    test = time.perf_counter() - t
    lava.close()
    return {"precision": precision, "graph": graph, "learning_steps": steps, "learning_first_run_s": first,
            "learning_ms_per_step": 1e3 * learn / steps, "test_trials": batch, "test_steps": tsteps,
            "test_ms_per_step": 1e3 * test / tsteps, "test_ms_per_trial": 1e3 * test / batch}


def var_get_cost(n: int = 20000) -> dict:
    """Seconds for one Var.get / Var.set of an n-element array on Loihi2SimCfg (why nothing large is read per step)."""
    from lava.magma.core.run_conditions import RunSteps
    from lava.magma.core.run_configs import Loihi2SimCfg
    from lava.proc.lif.process import LIF

    p = LIF(shape=(n,), du=1.0, dv=1.0, vth=1.0)
    p.run(condition=RunSteps(num_steps=1), run_cfg=Loihi2SimCfg(select_tag="floating_pt"))
    t = time.perf_counter()
    p.v.get()
    get = time.perf_counter() - t
    t = time.perf_counter()
    p.v.set(np.zeros(n))
    put = time.perf_counter() - t
    p.stop()
    return {"elements": n, "get_s": get, "set_s": put, "get_us_per_element": 1e6 * get / n}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="benchmarks/results/lava_backend.json")
    ap.add_argument("--batch", type=int, default=64)
    a = ap.parse_args()
    rows = [measure(p, a.batch, g) for g in ("stock", "cpu-custom") for p in ("floating", "fixed")]
    out = {"benchmark": "lava_backend", "machine": platform.processor() or platform.machine(),
           "python": platform.python_version(), "batch": a.batch, "rows": rows, "var_access": var_get_cost()}
    before = Path(__file__).with_name("results") / "lava_backend_before.json"
    if before.exists():
        out["before"] = json.loads(before.read_text())
    print(write_json(a.out, out))
    for r in rows:
        print(r)
    print(out["var_access"])


if __name__ == "__main__":
    main()
