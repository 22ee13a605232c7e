"""Batched test trials on the reference, on one thread and on two (the numpy backend's setting ``threads``).

Two workloads, each trained once (learning runs have one trial and run on one thread), then the same test
batch, on the same compiled network and weights, run with ``threads=1`` and ``threads=2`` alternately
``--repeats`` times each, then ``--repeats`` times as one block on one thread (``one_block``: how a batch ran
before it was split). The first ``threads=1`` run is the compiled network's first test run: it touches its
memory for the first time (``first_test_run_s``); the others reuse its workspace (backends/numpy/workspace.py).

- ``traversals_400``: the traversal network (3 features, 2 objects), 400 test traversals;
- ``scale_77x64``: the traversal network at 77 classes x 64 features, 2 training and 2 test traversals per
  class, drawn as benchmarks/scale.py draws them (154 test trials).

Records wall and CPU seconds of every repeat, the best of each, ``speedup`` (the median over repeats of
``threads=1`` wall over the ``threads=2`` wall of the run right after it: the two alternate, so each pair sees
the same machine), ``speedup_best`` (best ``threads=1`` wall over best ``threads=2`` wall: on this shared
machine it moved between 1.09 and 1.94 over six runs of the same code, where the paired median stayed within
1.69-1.86), ``speedup_over_one_block``, whether decisions and every population's spikes are identical
in all three, the load average before and after, and then, in separate runs on the C loop, the CPU
milliseconds of each part of a run on one thread and on two (``cpu_ms_per_part``: benchmarks/run_parts.py). Writes benchmarks/results/reference_batch.json (a part run alone replaces only its key).

    .venv/bin/python benchmarks/reference_batch.py                  # both workloads
    .venv/bin/python benchmarks/reference_batch.py --only traversals_400 [--engine numpy]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402
import run_parts  # noqa: E402

from rankorder import backends, io  # noqa: E402
from rankorder.backends.numpy import parallel_trials  # noqa: E402
from rankorder.synthetic import TRAVERSAL_OBJECTS, add_noise  # noqa: E402
from rankorder.traversal import test_stimulus, train_and_test, traversal_network  # noqa: E402

OUT = common.RESULTS / "reference_batch.json"
C_BLOCKS = parallel_trials.c_blocks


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


#: what is timed: (threads, blocks or None for the C loop's own parallel_trials.c_blocks); "one_block" is a one-thread run
#: as before runs were split
VARIANTS = {"threads_1": (1, None), "threads_2": (2, None), "one_block": (1, 1)}


def measure(name: str, repeats: int, engine: str = "auto", classes: int = 77) -> dict:
    load_before = list(os.getloadavg())
    net, train_x, train_y, test_x = WORKLOADS[name](n_classes=classes) if name == "scale_77x64" else WORKLOADS[name]()
    compiled = backends.get("numpy").compile(net, threads=1, engine=engine)  # one network (77 x 64 is large)
    train_s = _train(compiled, train_x, train_y)
    stim, steps = test_stimulus(net, test_x)
    runs = {v: [] for v in VARIANTS}
    want = None  # the first run's spikes and decisions; every other run is compared with them, then dropped
    same_spikes = same_decisions = True
    # threads 1 and 2 alternate (they run the same blocks, so each reuses the other's workspace); one_block's
    # single block needs buffers of other sizes, so its runs come after theirs
    order = [v for _ in range(repeats) for v in ("threads_1", "threads_2")] + ["one_block"] * repeats
    for v in order:
        threads, n_blocks = VARIANTS[v]
        compiled.threads = threads
        parallel_trials.c_blocks = (lambda t: n_blocks) if n_blocks else C_BLOCKS
        w0, c0, u0 = time.perf_counter(), time.process_time(), resource.getrusage(resource.RUSAGE_SELF)
        try:
            r = compiled.run(steps, stim)
        finally:
            parallel_trials.c_blocks = C_BLOCKS
        u1 = resource.getrusage(resource.RUSAGE_SELF)
        # user and system CPU apart: the system's share is the kernel's work on first-touched memory
        runs[v].append({"wall_s": time.perf_counter() - w0, "cpu_s": time.process_time() - c0,
                        "user_s": u1.ru_utime - u0.ru_utime, "system_s": u1.ru_stime - u0.ru_stime,
                        "minor_page_faults": u1.ru_minflt - u0.ru_minflt})
        got = (r.spikes, r.decisions())
        del r
        if want is None:
            want = got
        same_spikes &= got[0].keys() == want[0].keys() and all(np.array_equal(want[0][k], got[0][k])
                                                               for k in want[0])
        same_decisions &= bool(np.array_equal(want[1], got[1]))
        del got
    best = {v: min(x["wall_s"] for x in runs[v]) for v in VARIANTS}
    parts = {f"threads_{t}": run_parts.cpu_ms_per_part(compiled, steps, stim, t, max(repeats, 3))
             for t in (1, 2)} if compiled.engine == "c" else None
    return {"test_trials": int(test_x.shape[0]), "steps_per_trial": steps,
            "neurons": sum(p.size for p in net.populations), "engine": compiled.engine,
            "blocks": {"threads_1": C_BLOCKS(1), "threads_2": C_BLOCKS(2), "one_block": 1},
            "first_test_run_s": runs["threads_1"][0]["wall_s"], "train_s": train_s, "repeats": repeats,
            **{v: {"best_wall_s": best[v], "runs": runs[v]} for v in VARIANTS},
            "speedup": statistics.median(a["wall_s"] / b["wall_s"]
                                         for a, b in zip(runs["threads_1"], runs["threads_2"])),
            "speedup_best": best["threads_1"] / best["threads_2"],
            "speedup_over_one_block": best["one_block"] / best["threads_2"],
            "identical_decisions": same_decisions, "identical_spikes": same_spikes,
            "decided": int(np.sum(want[1] >= 0)), "spikes": int(sum(len(s) for s in want[0].values())),
            "cpu_ms_per_part": parts,
            "load_average_before": load_before, "load_average_after": list(os.getloadavg())}


def _train(compiled, train_x, train_y) -> float:
    """train_and_test's learning runs (one per class, one trial each) and a one-trial test; seconds."""
    t0 = time.perf_counter()
    train_and_test(compiled, train_x, train_y, train_x[:1])
    return time.perf_counter() - t0


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=sorted(WORKLOADS), help="one workload (the file keeps the other's entry)")
    ap.add_argument("--engine", choices=["auto", "c", "numpy"], default="auto",
                    help="the reference's engine (numpy: recorded under <workload>_numpy)")
    ap.add_argument("--classes", type=int, default=77,
                    help="classes of the scale workload (recorded as scale_<classes>x64; 77 is the target)")
    ap.add_argument("--no-hugepage", action="store_true",
                    help="turn off NumPy's transparent-huge-page advice for its arrays (recorded under "
                         "<workload>_no_hugepage): what the kernel's work on fresh memory costs")
    ap.add_argument("--repeats", type=int, default=None,
                    help="test runs per thread count, alternating (default: 5 for traversals_400, 2 for scale_77x64)")
    a = ap.parse_args(argv)
    if a.no_hugepage:
        np.core.multiarray._set_madvise_hugepage(False)
    old = json.loads(OUT.read_text()) if (a.only or a.engine == "numpy" or a.no_hugepage) and OUT.exists() else {}
    command = " ".join(["python benchmarks/reference_batch.py"] + list(sys.argv[1:] if argv is None else argv))
    out = {"benchmark": "reference_batch", "machine": common.machine(), "workloads": dict(old.get("workloads", {}))}
    for name in [a.only] if a.only else list(WORKLOADS):
        key = (name if name == "traversals_400" else f"scale_{a.classes}x64") + ("_numpy" if a.engine == "numpy" else "") + (
            "_no_hugepage" if a.no_hugepage else "")
        out["workloads"][key] = {"command": command, "measured_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                                 **measure(name, a.repeats or (5 if name == "traversals_400" else 2), a.engine,
                                           a.classes)}
        print(key, json.dumps({k: v for k, v in out["workloads"][key].items()
                                if k not in VARIANTS}), flush=True)
    io.write_json(OUT, out)
    return out


if __name__ == "__main__":
    main()
