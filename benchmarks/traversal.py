"""The traversal experiment (paper Section 6) on every backend present, and on the host algorithm.

Runs what ``rankorder experiment traversal --backend NAME`` runs (default: 50
training and 200 test traversals per object), each backend in its own
process, and times every simulator run through a counting wrapper.

    python benchmarks/traversal.py            # writes benchmarks/results/traversal.json and traversal.png
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402
import harness  # noqa: E402


def child(name: str, train: int, trials: int) -> None:
    from rankorder import backends
    from rankorder.experiments import traversal
    from rankorder.experiments.common import Options

    wrapped = []
    settings = {}
    if name != "algorithm":
        backends.get(name)
        real_get = backends.get

        class Proxy:
            def __init__(self, backend):
                self.inner, self.name = backend, backend.name

            def compile(self, network, **kw):
                t = time.perf_counter()
                c = harness.Counting(self.inner.compile(network, **kw))
                c.compile_s = time.perf_counter() - t
                wrapped.append(c)
                return c

        backends.get = lambda n: Proxy(real_get(n))
        settings = dict(harness.SETTINGS.get(name, {}))
    common.mark_baseline()
    t, c = time.perf_counter(), time.process_time()
    try:
        result = traversal.run(Options(train=train, trials=trials, backend=name, progress=False), **settings)
    except TypeError:  # the backend refuses the settings: its defaults
        settings = {}
        wrapped.clear()
        t, c = time.perf_counter(), time.process_time()
        result = traversal.run(Options(train=train, trials=trials, backend=name, progress=False))
    wall, cpu = time.perf_counter() - t, time.process_time() - c
    r = {"backend": name, "settings": settings, "train": train, "trials": trials, "wall_s": wall, "cpu_s": cpu,
         "temporal_accuracy": result["temporal_accuracy"],
         "agreement_with_algorithm": result.get("agreement_with_algorithm")}
    if wrapped:
        cnt = wrapped[0]
        sim = cnt.totals()
        r.update({"compile_s": cnt.compile_s, "learning": cnt.totals(True), "test": cnt.totals(False),
                  "simulated_steps": sim["steps"], "trial_steps": sim["trial_steps"],
                  "synaptic_events": sim["synaptic_events"], "simulate_wall_s": sim["wall_s"],
                  "steps_per_s": sim["steps"] / sim["wall_s"], "trial_steps_per_s": sim["trial_steps"] / sim["wall_s"],
                  "synaptic_events_per_s": sim["synaptic_events"] / sim["wall_s"]})
    common.emit(r)


def figure(data: dict) -> None:
    plt = common.pyplot()
    rows = [(n, r) for n, r in data["backends"].items() if r.get("ok")]
    fig, ax = plt.subplots(figsize=(6.5, 0.6 + 0.5 * max(len(rows), 1)))
    y = list(range(len(rows)))
    ax.barh(y, [r["wall_s"] for _, r in rows], color="tab:blue", label="whole experiment")
    ax.barh(y, [r.get("simulate_wall_s", 0) for _, r in rows], color="tab:orange", label="inside compiled.run")
    ax.set_yticks(y, [f"{n} {r.get('settings') or ''}" for n, r in rows])
    ax.set_xlabel("wall time (s)")
    ax.set_title(f"traversal experiment: {data['train']} training, {data['trials']} test traversals per object")
    ax.legend(fontsize=8)
    common.save_figure(fig, "traversal")


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--backend")
    ap.add_argument("--backends", nargs="*", help="default: 'algorithm' and every registered backend")
    ap.add_argument("--train", type=int, default=50)
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--timeout", type=float, default=3600)
    a = ap.parse_args(argv)
    if a.child:
        child(a.backend, a.train, a.trials)
        return {}
    names = a.backends or ["algorithm"] + common.backend_names()
    data = {"benchmark": "traversal", "machine": common.machine(), "train": a.train, "trials": a.trials,
            "backends": {}, "unavailable": {}}
    for name in names:
        why = None if name == "algorithm" else common.available(name)
        if why:
            data["unavailable"][name] = why
            continue
        data["backends"][name] = common.child("traversal.py", "--backend", name, "--train", str(a.train),
                                              "--trials", str(a.trials), timeout=a.timeout)
        r = data["backends"][name]
        print(f"traversal {name}: {r.get('wall_s', r.get('error'))}", file=sys.stderr)
        common.write("traversal", data)
    common.write("traversal", data)
    figure(data)
    return data


if __name__ == "__main__":
    main()
