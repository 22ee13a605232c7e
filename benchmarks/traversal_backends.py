"""Benchmark: the traversal experiment's spiking network on the reference and on Brian2, per target.

The experiment of ``rankorder experiment traversal --backend B`` with 50 training
traversals per object (100 in all) and 200 test traversals per object (400):
one learning run per class, then one batched test run. For every backend
configuration: wall time of compile, of the runs, and of both; simulated
steps (steps x trials, summed over runs) per second of run time; and whether
the decisions and learned weights equal the reference's.

cpp_standalone is measured twice: ``cold`` (empty cache: code generation and
the C++ build) and ``warm`` (the cached binary of the same network).

    python benchmarks/traversal_backends.py [--targets numpy,cython,cpp_standalone] [--out FILE]

Writes benchmarks/results/traversal_backends.json (atomically).
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from rankorder import backends  # noqa: E402
from rankorder.synthetic import TRAVERSAL_OBJECTS, dataset  # noqa: E402
from rankorder.io import write_json  # noqa: E402
from rankorder.traversal import train_and_test, traversal_network  # noqa: E402

from common import live_descendants_cpu  # noqa: E402  (benchmarks/common.py)


def experiment_data(seed: int, sigma: float, train: int, trials: int):
    rng = np.random.default_rng(seed)  # as rankorder.experiments.traversal.evaluate draws them
    train_x, train_y = dataset(TRAVERSAL_OBJECTS, sigma, train, rng)
    test_x, test_y = dataset(TRAVERSAL_OBJECTS, sigma, trials, rng)
    return train_x, train_y, test_x, test_y


def measure(name: str, settings: dict, data) -> dict:
    train_x, train_y, test_x, test_y = data
    net = traversal_network(train_x.shape[2], 2, contacts=train_x.shape[1])
    t0 = time.perf_counter()
    c0 = time.process_time()
    k0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    compiled = backends.get(name).compile(net, **settings)
    t1 = time.perf_counter()
    k1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    steps = {"n": 0}
    run = compiled.run

    def counting_run(n, stimulus=None, **kw):
        trials = next(iter(stimulus.values())).shape[0] if stimulus else 1
        steps["n"] += n * trials
        return run(n, stimulus, **kw)

    compiled.run = counting_run
    live = live_descendants_cpu()
    result = train_and_test(compiled, train_x, train_y, test_x)
    t2 = time.perf_counter()
    k2 = resource.getrusage(resource.RUSAGE_CHILDREN)
    live = live_descendants_cpu() - live  # a child still running (Brian2's standalone binary)
    pred = result.decisions()
    return {"backend": name, "settings": {k: str(v) for k, v in settings.items()},
            "compile_s": t1 - t0, "run_s": t2 - t1, "total_s": t2 - t0,
            "cpu_s_this_process": time.process_time() - c0,
            "cpu_s_child_processes_compile": (k1.ru_utime + k1.ru_stime) - (k0.ru_utime + k0.ru_stime),
            "cpu_s_child_processes_run": (k2.ru_utime + k2.ru_stime) - (k1.ru_utime + k1.ru_stime) + live,
            "simulated_steps": steps["n"], "steps_per_s": steps["n"] / (t2 - t1),
            "accuracy": float(np.mean(pred == test_y)), "_pred": pred, "_weights": compiled.weights}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--targets", default="cython,cpp_standalone",
                    help="Brian2 targets, comma-separated (numpy is slow: minutes)")
    ap.add_argument("--train", type=int, default=50, help="training traversals per object")
    ap.add_argument("--trials", type=int, default=200, help="test traversals per object")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sigma", type=float, default=0.05)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "traversal_backends.json"))
    a = ap.parse_args(argv)
    data = experiment_data(a.seed, a.sigma, a.train, a.trials)
    rows = [measure("numpy", {}, data)]
    ref = rows[0]
    for target in [t for t in a.targets.split(",") if t]:
        if target == "cpp_standalone":
            cold = Path(tempfile.mkdtemp(prefix="bench-cold-", dir=ROOT / ".cache"))
            try:
                r = measure("brian2", {"target": target, "cache_dir": str(cold)}, data)
                r["cache"] = "cold"
                rows.append(r)
                r = measure("brian2", {"target": target, "cache_dir": str(cold)}, data)
                r["cache"] = "warm"
                rows.append(r)
            finally:
                shutil.rmtree(cold, ignore_errors=True)
        else:
            rows.append(measure("brian2", {"target": target}, data))
    for r in rows:
        r["decisions_equal_reference"] = bool(np.array_equal(r["_pred"], ref["_pred"]))
        r["max_weight_rel_diff"] = max(float(np.max(np.abs(r["_weights"][k] - ref["_weights"][k])
                                                    / np.maximum(np.abs(ref["_weights"][k]), 1e-12)))
                                       for k in ref["_weights"])
    for r in rows:
        r.pop("_pred")
        r.pop("_weights")
        if r["settings"].get("cache_dir"):
            r["settings"]["cache_dir"] = "<temporary>"
    out = {"benchmark": "traversal_backends", "train_traversals": 2 * a.train, "test_traversals": 2 * a.trials,
           "seed": a.seed, "sigma": a.sigma, "cpus": os.cpu_count(),
           "load_average_at_end": list(os.getloadavg()), "rows": rows}
    write_json(a.out, out)
    for r in rows:
        tag = r["settings"].get("target", "reference") + (f" ({r['cache']})" if "cache" in r else "")
        print(f"{r['backend']:>6} {tag:<22} compile {r['compile_s']:7.2f} s  run {r['run_s']:7.2f} s  "
              f"total {r['total_s']:7.2f} s  {r['steps_per_s']:9.0f} steps/s  acc {r['accuracy']:.3f}  "
              f"same decisions: {r['decisions_equal_reference']}")
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
