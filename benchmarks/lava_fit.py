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


def timed(g, steps: int, stim: dict, bias: dict) -> dict:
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


def measure(c, net, copies: int, learning: frozenset, stim: dict, bias: dict, steps: int) -> dict:
    """Build the graph of ``copies`` copies with ``learning`` on and time ``steps`` steps of ``stim``."""
    t = time.perf_counter()
    g, layout = c.graph(copies, learning)
    built = time.perf_counter() - t
    kinds: dict[str, int] = {}
    for q in g.processes():
        kinds[type(q).__name__] = kinds.get(type(q).__name__, 0) + 1
    bs = {pp.name: c._bias(pp.name, np.broadcast_to(np.asarray(bias.get(pp.name, pp.bias), float),
                                                   (copies, pp.size))) for pp in net.populations}
    bs = {grp: tuple(layout.join(grp, {m: bs[m][j] for m, _, _ in ms}, copies) for j in (0, 1))
          for grp, ms in layout.members.items()}
    entry = {"processes": sum(kinds.values()), "kinds": kinds, "graph_built_s": built}
    entry.update(timed(g, steps, stim, bs))
    entry["memory_after"] = memory()
    return entry


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--features", type=int, default=64)
    ap.add_argument("--classes", type=int, default=77)
    ap.add_argument("--steps", type=int, default=512, help="steps timed per graph (two halves)")
    ap.add_argument("--copies", type=int, default=1, help="parallel copies in the test graph")
    ap.add_argument("--merge", default="kind", choices=("kind", "none"))
    ap.add_argument("--learning-classes", type=int, default=0,
                    help="run the learning graph of a network with this many classes (0: --classes) and count the "
                         "full network's learning graph without running it")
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
    small = a.learning_classes and a.learning_classes != a.classes
    if small:  # the full learning graph, counted only: its processes per kind
        from rankorder.backends.lava import merge as M

        spec, _, learns = M.plan(c.spec, plastic, carried=plastic)
        procs = {"Injector": len(spec["inputs"]), "LIF": len(spec["populations"]),
                 "Extractor": len(spec["populations"])}
        for e in spec["projections"]:
            kind = "LearningDense" if e["name"] in learns else e["process"]
            procs[kind] = procs.get(kind, 0) + 1
        r["learning_graph_counted"] = {"processes": sum(procs.values()), "kinds": procs}
    for label, copies, learning in (("learning", 1, plastic), ("test", a.copies, frozenset())):
        cc, nn = c, net
        if label == "learning" and small:  # measured on a network with fewer classes
            nn = traversal_network(a.features, a.learning_classes)
            cc = backends.get("lava").compile(nn, merge=a.merge)
            learning = frozenset(pr.name for pr in nn.plastic_projections)
        if label == "learning":
            bias = teacher_bias(nn, 0)
            s = {n: v[0].T[:, :steps] for n, v in stim.items()}
        else:
            tx, trial_steps = test_stimulus(net, x[:1].repeat(copies, axis=0))
            bias = {}
            s = {n: v.transpose(0, 2, 1).reshape(-1, v.shape[1])[:, :steps] for n, v in tx.items()}
        graphs[label] = measure(cc, nn, copies, learning, s, bias, steps)
        if cc is not c:
            graphs[label]["classes"] = a.learning_classes
            cc.close()
        print(f"lava_fit {label}: {graphs[label]['processes']} processes, "
              f"{graphs[label]['s_per_step'] * 1e3:.1f} ms/step, "
              f"workers PSS {graphs[label]['memory_after']['workers_pss_mib']:.0f} MiB", file=sys.stderr)
    r["graphs"] = graphs
    r["steps_timed"] = steps
    learn_steps = a.classes * train_steps
    test_trials = a.classes * a.test
    r["workload"] = {"learning_steps": learn_steps, "test_trials": test_trials, "test_trial_steps": trial_steps,
                     "test_rounds": -(-test_trials // a.copies)}
    learn_rate = graphs["learning"]["s_per_step"]
    if small:  # a Lava step costs about as many times more as the graph has processes (2 cores)
        counted = r["learning_graph_counted"]
        mem = graphs["learning"]["memory_after"]
        counted["s_per_step_scaled"] = learn_rate = learn_rate * counted["processes"] / graphs["learning"]["processes"]
        n_learn = counted["kinds"].get("LearningDense", 0)
        counted["pss_mib_scaled"] = (n_learn * mem["worker_pss_mib_max"]
                                     + (counted["processes"] - n_learn) * mem["worker_pss_mib_median"])
    r["estimate_s"] = {"learning": learn_steps * learn_rate,
                       "test": r["workload"]["test_rounds"] * trial_steps * graphs["test"]["s_per_step"]}
    c.close()
    r["end_utc"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    print(json.dumps(r))
    return r


if __name__ == "__main__":
    main()
