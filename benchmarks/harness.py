"""Which backends the benchmarks run, with which compile settings, and a counting wrapper.

Backends are whatever ``rankorder.backends.names()`` lists when the benchmark
runs; ``SETTINGS`` names the compile settings to use where a backend has a
faster configuration than its default (tried first; the default if refused).
"""

from __future__ import annotations

import json
import logging
import os
import resource
import time

import common  # (also puts src/ on the path)

#: backend name -> compile settings tried first (the backend's defaults if it refuses them)
SETTINGS = {
    "brian2": {"target": "cpp_standalone"},
    "pynn": {"simulator": "nest"},
}

#: backend name -> at most this many test trials per scale point (drawn at random, recorded as ``test_trials``).
#: None now: PyNN on NEST runs all 154 test trials at C = 77, F = 64 (675,601 steps of 159,578 neurons, about
#: 6,500 s of CPU at the 60 ns per neuron-step measured at C = 10, F = 32; docs/performance.md)
TEST_LIMIT: dict[str, int] = {}

if os.environ.get("RANKORDER_PROGRESS"):  # a long point's progress on stderr (the PyNN backend logs each trial)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")

#: The stock-process Lava graph measured at C = 77, F = 64 by ``benchmarks/lava_fit.py`` (processes, PSS of the
#: process tree, seconds per learning and per test step): the figures that decide whether a scale point is attempted
LAVA_FIT = common.HERE / "results" / "lava_fit-77x64.json"
#: a Lava point is attempted only if its measured rate finishes the workload within this (scale.py's --timeout)
LAVA_BUDGET_S = 7200


def not_attempted(name: str, parts: int) -> str | None:
    """Why a backend cannot run a network of ``parts`` populations and projections on this machine, or None:
    for Lava, the point that ``LAVA_FIT`` measured, when its measured memory or time rules it out."""
    if name != "lava" or not LAVA_FIT.exists():
        return None
    fit = json.loads(LAVA_FIT.read_text())
    if parts != fit["populations"] + fit["projections"]:
        return None
    return lava_verdict(fit, _available_mib())


def lava_verdict(fit: dict, avail_mib: float | None) -> str | None:
    """The measured figures of a ``lava_fit.py`` run as a reason not to attempt its point (None: it fits).
    Where the learning graph was counted and run on fewer classes, its figures are those scaled by process count."""
    g, w = fit["graphs"], fit["workload"]
    test = g["test"]["memory_after"]
    counted = fit.get("learning_graph_counted")
    learn_procs = counted["processes"] if counted else g["learning"]["processes"]
    learn_rate = counted["s_per_step_scaled"] if counted else g["learning"]["s_per_step"]
    tree = test["host_pss_mib"] + test["workers_pss_mib"] + (counted["pss_mib_scaled"] if counted else 0.0)
    seconds = sum(fit["estimate_s"].values())
    fits_memory = avail_mib is None or tree <= 0.8 * avail_mib
    if seconds <= LAVA_BUDGET_S and fits_memory:
        return None
    memory = f"{tree / 1024:.1f} GiB for both graphs" + (
        "" if fits_memory else f", over 0.8 of the {avail_mib / 1024:.1f} GiB available")
    scaled = (f" (run with {g['learning'].get('classes')} class: {g['learning']['processes']} processes, "
              f"{g['learning']['s_per_step'] * 1e3:.0f} ms per step, its LearningDense worker "
              f"{g['learning']['memory_after']['worker_pss_mib_max']:.0f} MiB; scaled by process count)"
              if counted else "")
    return (f"not attempted: the stock graph, measured (benchmarks/lava_fit.py, load average "
            f"{test['load_average'][0]:.0f}): the learning graph has {learn_procs} Lava processes{scaled}, the "
            f"merged test graph {g['test']['processes']} ({fit['copies']} copy; {test['workers']} workers, "
            f"{(test['host_pss_mib'] + test['workers_pss_mib']) / 1024:.1f} GiB PSS, "
            f"{g['test']['s_per_step'] * 1e3:.0f} ms per step); {memory}; {learn_rate * 1e3:.0f} ms per learning "
            f"step make the {w['learning_steps']:,} learning steps and the {w['test_trials']} test trials of "
            f"{w['test_trial_steps']:,} steps about {seconds / 3600:.0f} h"
            + ("" if seconds <= LAVA_BUDGET_S else f", over the {LAVA_BUDGET_S} s budget of a scale point"))


def _available_mib() -> float | None:
    try:
        for line in open("/proc/meminfo"):
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return None


def compile_network(name: str, network):
    """(compiled, settings used, compile seconds)."""
    from rankorder import backends
    from rankorder.errors import RankorderError

    backend = backends.get(name)
    settings = dict(SETTINGS.get(name, {}))
    t = time.perf_counter()
    try:
        compiled = backend.compile(network, **settings)
    except (RankorderError, TypeError):
        settings = {}
        t = time.perf_counter()
        compiled = backend.compile(network)
    return compiled, settings, time.perf_counter() - t


def _cpu() -> float:
    """CPU seconds of this process, of its finished children and of its live descendants (the Brian2
    standalone binary lives as long as the compiled network; Lava's graph runs in worker processes)."""
    ch = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + ch.ru_utime + ch.ru_stime + common.live_descendants_cpu()


class Counting:
    """Wraps a compiled network: times every run (wall, and CPU including child processes) and counts its steps,
    trial-steps and synaptic events."""

    def __init__(self, compiled):
        self.inner = compiled
        self.network = compiled.network
        self.runs = []

    def run(self, steps, stimulus=None, learning=False, bias=None, record_weights=False):
        w, c = time.perf_counter(), _cpu()
        r = self.inner.run(steps, stimulus, learning=learning, bias=bias, record_weights=record_weights)
        wall, cpu = time.perf_counter() - w, _cpu() - c
        self.runs.append({"steps": steps, "trials": r.trials, "learning": bool(learning), "wall_s": wall,
                          "cpu_s": cpu, "synaptic_events": common.synaptic_events(self.network, r),
                          "spikes": int(sum(len(s) for s in r.spikes.values()))})
        return r

    @property
    def weights(self):
        return self.inner.weights

    def set_weights(self, weights):
        self.inner.set_weights(weights)

    def totals(self, learning: bool | None = None) -> dict:
        runs = [r for r in self.runs if learning is None or r["learning"] == learning]
        t = {k: sum(r[k] for r in runs) for k in ("steps", "wall_s", "cpu_s", "synaptic_events", "spikes")}
        t["trial_steps"] = sum(r["steps"] * r["trials"] for r in runs)
        t["runs"] = len(runs)
        return t
