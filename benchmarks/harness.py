"""Which backends the benchmarks run, with which compile settings, and a counting wrapper.

Backends are whatever ``rankorder.backends.names()`` lists when the benchmark
runs; ``SETTINGS`` names the compile settings to use where a backend has a
faster configuration than its default (tried first; the default if refused).
"""

from __future__ import annotations

import logging
import os
import resource
import time

import common  # noqa: F401  (puts src/ on the path)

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

#: Lava runs each process of a graph (a LIF per population, a Dense per projection, a source, a recorder) in a
#: Python process of its own: 46 MiB each, measured (scale.json, lava at C = 2, F = 3: 1,952 MiB over 42 processes)
LAVA_MIB_PER_PROCESS = 46


def not_attempted(name: str, parts: int) -> str | None:
    """Why a backend cannot run a network of ``parts`` populations and projections on this machine, or None."""
    if name != "lava":
        return None
    # the learning graph and the batched test graph, both alive at the peak, and Lava's own processes:
    # 2 (16 + 2) + 6 = 42 at C = 2, F = 3, as measured
    processes = 2 * (parts + 2) + 6
    need = processes * LAVA_MIB_PER_PROCESS
    avail = _available_mib()
    if avail is not None and need > 0.8 * avail:
        return (f"not attempted: its Lava graphs (learning, batched test) take about {processes} processes, "
                f"{need / 1024:.1f} GiB "
                f"({LAVA_MIB_PER_PROCESS} MiB each), {avail / 1024:.1f} GiB available")
    return None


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
    """CPU seconds of this process and of its finished children (a Brian2 standalone binary runs as one)."""
    ch = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + ch.ru_utime + ch.ru_stime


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
