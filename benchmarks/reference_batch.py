"""Batched test trials on the reference, on one thread and on two (the numpy backend's setting ``threads``).

Two workloads, each trained once (learning runs have one trial and run on one thread), then the same test
batch run on a network compiled with ``threads=1`` and one with ``threads=2`` (same weights, same stimulus),
alternately ``--repeats`` times:

- ``traversals_400``: the traversal network (3 features, 2 objects), 400 test traversals;
- ``scale_77x64``: the traversal network at 77 classes x 64 features, 2 training and 2 test traversals per
  class, drawn as benchmarks/scale.py draws them (154 test trials).

Records wall and CPU seconds of every repeat, the best of each, ``speedup`` (best one-thread wall over best
two-thread wall), whether decisions and every population's spikes are identical, and the load average
before and after. Writes benchmarks/results/reference_batch.json (a part run alone replaces only its key).

    .venv/bin/python benchmarks/reference_batch.py                  # both workloads
    .venv/bin/python benchmarks/reference_batch.py --only traversals_400
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402

from rankorder import backends, io  # noqa: E402
from rankorder.experiments.common import add_noise  # noqa: E402
from rankorder.experiments.network import train_and_test  # noqa: E402
from rankorder.experiments.objects import TRAVERSAL_OBJECTS  # noqa: E402
from rankorder.traversal import test_stimulus, traversal_network  # noqa: E402

OUT = common.RESULTS / "reference_batch.json"
THREADS = (1, 2)


def traversals_400(trials_per_object: int = 200, train: int = 50):
    """(network, training set, test traversals): the traversal experiment's two objects."""
    rng = np.random.default_rng(0)
    data = lambda n: np.concatenate([add_noise(np.broadcast_to(o.features(), (n, 3, 3)), 0.05, "feature", rng)
                                     for o in TRAVERSAL_OBJECTS])
    return traversal_network(3, 2), data(train), np.repeat([0, 1], train), data(trials_per_object)


def scale_77x64(n_features: int = 64, n_classes: int = 77, train: int = 2, test: int = 2, seed: int = 0,
                sigma: float = 0.05):
    """(network, training set, test traversals) as benchmarks/scale.py's child draws them."""
    rng = np.random.default_rng(seed)
    base = rng.random((n_classes, 3, n_features))
    train_x = add_noise(np.repeat(base, train, axis=0), sigma, "feature", rng)
    test_x = add_noise(np.repeat(base, test, axis=0), sigma, "feature", rng)
    return traversal_network(n_features, n_classes), train_x, np.repeat(np.arange(n_classes), train), test_x


WORKLOADS = {"traversals_400": traversals_400, "scale_77x64": scale_77x64}


def measure(name: str, repeats: int) -> dict:
    load_before = list(os.getloadavg())
    net, train_x, train_y, test_x = WORKLOADS[name]()
    numpy_backend = backends.get("numpy")
    compiled = {t: numpy_backend.compile(net, threads=t) for t in THREADS}
    train_s = _train(compiled[1], train_x, train_y)
    compiled[2].set_weights(compiled[1].weights)
    stim, steps = test_stimulus(net, test_x)
    runs = {t: [] for t in THREADS}
    results = {}
    for _ in range(repeats):
        for t in THREADS:
            w0, c0 = time.perf_counter(), time.process_time()
            r = compiled[t].run(steps, stim)
            runs[t].append({"wall_s": time.perf_counter() - w0, "cpu_s": time.process_time() - c0})
            results[t] = r
            del r
    one, two = results[1], results[2]
    best = {t: min(x["wall_s"] for x in runs[t]) for t in THREADS}
    return {"test_trials": int(test_x.shape[0]), "steps_per_trial": steps,
            "neurons": sum(p.size for p in net.populations), "engine": compiled[1].engine,
            "train_s": train_s, "repeats": repeats,
            "threads_1": {"best_wall_s": best[1], "runs": runs[1]},
            "threads_2": {"best_wall_s": best[2], "runs": runs[2]},
            "speedup": best[1] / best[2],
            "identical_decisions": bool(np.array_equal(one.decisions(), two.decisions())),
            "identical_spikes": one.spikes.keys() == two.spikes.keys()
            and all(np.array_equal(one.spikes[k], two.spikes[k]) for k in one.spikes),
            "decided": int(np.sum(one.decisions() >= 0)),
            "spikes": int(sum(len(s) for s in one.spikes.values())),
            "load_average_before": load_before, "load_average_after": list(os.getloadavg())}


def _train(compiled, train_x, train_y) -> float:
    """train_and_test's learning runs (one per class, one trial each) and a one-trial test; seconds."""
    t0 = time.perf_counter()
    train_and_test(compiled, train_x, train_y, train_x[:1])
    return time.perf_counter() - t0


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=sorted(WORKLOADS), help="one workload (the file keeps the other's entry)")
    ap.add_argument("--repeats", type=int, default=None,
                    help="test runs per thread count, alternating (default: 5 for traversals_400, 2 for scale_77x64)")
    a = ap.parse_args(argv)
    old = json.loads(OUT.read_text()) if a.only and OUT.exists() else {}
    out = {"benchmark": "reference_batch", "command": "python benchmarks/reference_batch.py " + " ".join(argv or sys.argv[1:]),
           "machine": common.machine(), "workloads": dict(old.get("workloads", {}))}
    for name in [a.only] if a.only else list(WORKLOADS):
        out["workloads"][name] = measure(name, a.repeats or (5 if name == "traversals_400" else 2))
        print(name, json.dumps({k: v for k, v in out["workloads"][name].items()
                                if k not in ("threads_1", "threads_2")}), flush=True)
    io.write_json(OUT, out)
    return out


if __name__ == "__main__":
    main()
