"""Does the traversal network's stock-process Lava graph fit at F features x C classes, and what does a step cost?

Builds the network, compiles it for ``lava`` (merged graph, or ``--merge none``),
then runs ``--steps`` steps of class 0's learning run on the learning graph and
of one test trial on the test graph (``--copies`` parallel copies), as the
scale benchmark's workload would. Records per graph the Lava processes, the
proportional set size (PSS: shared pages split among the processes that map
them, so forked workers are not counted many times over) of the whole process
tree and per worker, the seconds per step after the runtime started, and the
full workload's time at that rate (``--train``/``--test`` traversals per class).

    python benchmarks/lava_fit.py --features 64 --classes 77 > benchmarks/results/lava_fit-77x64.json
"""

from __future__ import annotations

import argparse
import faulthandler
import json
import os
import signal
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402,F401  (puts src/ on the path)


def _pss_mib(pid: int) -> float:
    try:
        for line in open(f"/proc/{pid}/smaps_rollup"):
            if line.startswith("Pss:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return 0.0


def _tree(root: int) -> list[int]:
    kids: dict[int, list[int]] = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                ppid = int(open(f"/proc/{d}/stat").read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            kids.setdefault(ppid, []).append(int(d))
    out, todo = [], [root]
    while todo:
        p = todo.pop()
        out.append(p)
        todo += kids.get(p, [])
    return out


def memory() -> dict:
    me = os.getpid()
    workers = [_pss_mib(p) for p in _tree(me) if p != me]
    return {"host_pss_mib": _pss_mib(me), "workers": len(workers), "workers_pss_mib": sum(workers),
            "worker_pss_mib_median": float(np.median(workers)) if workers else 0.0,
            "worker_pss_mib_max": max(workers, default=0.0),
            "available_mib": _available_mib(), "load_average": list(os.getloadavg())}


def _available_mib() -> float:
    for line in open("/proc/meminfo"):
        if line.startswith("MemAvailable:"):
            return int(line.split()[1]) / 1024
    return 0.0


def timed(g, layout, compiled, steps: int, stim: dict, bias: dict, copies: int) -> dict:
    """Run ``steps`` steps in two halves; the second half's seconds per step (the first starts the runtime)."""
    half = steps // 2
    out = {}
    for k, (lo, hi) in enumerate(((0, half), (half, steps))):
        part = {n: x[:, lo:hi] for n, x in stim.items()}
        t = time.perf_counter()
        if k == 0:
            g.run(hi - lo, part, bias)  # from rest, with the run's biases
        else:
            g._steps(hi - lo, part)  # the same run goes on
        out["first_s" if k == 0 else "second_s"] = time.perf_counter() - t
    out["s_per_step"] = out["second_s"] / (steps - half)
    return out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--features", type=int, default=64)
    ap.add_argument("--classes", type=int, default=77)
    ap.add_argument("--steps", type=int, default=512, help="steps timed per graph (two halves)")
    ap.add_argument("--copies", type=int, default=1, help="parallel copies in the test graph")
    ap.add_argument("--merge", default="kind", choices=("kind", "none"))
    ap.add_argument("--train", type=int, default=2)
    ap.add_argument("--test", type=int, default=2)
    a = ap.parse_args(argv)
    faulthandler.register(signal.SIGUSR1)  # kill -USR1 <pid>: where the host waits
    from rankorder import backends
    from rankorder.traversal import params_of, teacher_bias, test_stimulus, training_stimulus, traversal_network

    r = {"benchmark": "lava_fit", "n_features": a.features, "n_classes": a.classes, "merge": a.merge,
         "copies": a.copies, "machine": common.machine(), "start_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ",
                                                                                       time.gmtime())}
    t = time.perf_counter()
    net = traversal_network(a.features, a.classes)
    r["build_s"] = time.perf_counter() - t
    r["populations"], r["projections"] = len(net.populations), len(net.projections)
    r["neurons"] = sum(p.size for p in net.populations)
    t = time.perf_counter()
    c = backends.get("lava").compile(net, merge=a.merge, max_batch=a.copies)
    r["compile_s"] = time.perf_counter() - t
    p = params_of(net)
    rng = np.random.default_rng(0)
    x = rng.random((a.train, p.contacts, a.features))
    stim, train_steps = training_stimulus(net, x)
    steps = min(a.steps, train_steps)
    plastic = frozenset(pr.name for pr in net.plastic_projections)
    graphs = {}
    for label, copies, learning in (("learning", 1, plastic), ("test", a.copies, frozenset())):
        t = time.perf_counter()
        g, layout = c.graph(copies, learning)
        built = time.perf_counter() - t
        procs = g.processes()
        kinds: dict[str, int] = {}
        for q in procs:
            kinds[type(q).__name__] = kinds.get(type(q).__name__, 0) + 1
        if label == "learning":
            bias = teacher_bias(net, 0)
            s = {n: v[0].T[:, :steps] for n, v in stim.items()}
        else:
            tx, trial_steps = test_stimulus(net, x[:1].repeat(copies, axis=0))
            bias = {pp.name: np.broadcast_to(pp.bias, (copies, pp.size)) for pp in net.populations}
            s = {n: v.transpose(0, 2, 1).reshape(-1, v.shape[1])[:, :steps] for n, v in tx.items()}
        bs = {pp.name: c._bias(pp.name, np.broadcast_to(np.asarray(bias.get(pp.name, pp.bias), float),
                                                       (copies, pp.size))) for pp in net.populations}
        bs = {grp: tuple(layout.join(grp, {m: bs[m][j] for m, _, _ in ms}, copies) for j in (0, 1))
              for grp, ms in layout.members.items()}
        entry = {"processes": len(procs), "kinds": kinds, "graph_built_s": built}
        entry.update(timed(g, layout, c, steps, s, bs, copies))
        entry["memory_after"] = memory()
        graphs[label] = entry
        print(f"lava_fit {label}: {entry['processes']} processes, {entry['s_per_step'] * 1e3:.1f} ms/step, "
              f"workers PSS {entry['memory_after']['workers_pss_mib']:.0f} MiB", file=sys.stderr)
    r["graphs"] = graphs
    r["steps_timed"] = steps
    learn_steps = a.classes * train_steps
    test_trials = a.classes * a.test
    r["workload"] = {"learning_steps": learn_steps, "test_trials": test_trials, "test_trial_steps": trial_steps,
                     "test_rounds": -(-test_trials // a.copies)}
    r["estimate_s"] = {"learning": learn_steps * graphs["learning"]["s_per_step"],
                       "test": r["workload"]["test_rounds"] * trial_steps * graphs["test"]["s_per_step"]}
    c.close()
    r["end_utc"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    print(json.dumps(r))
    return r


if __name__ == "__main__":
    main()
