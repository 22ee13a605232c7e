"""Spike files: writing and reading the traversal test run (400 trials) as NIX, in rankorder's layout.

For scale, also writes the first ``per_neuron_trials`` trials in the layout of
one neo SpikeTrain per neuron per trial, and reports the cost per neo object.
Writes benchmarks/results/nix_spikes.json. Run: .venv/bin/python benchmarks/nix_spikes.py
"""

from __future__ import annotations

import json
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from rankorder import backends, io
from rankorder.backends.neo_io import read_runs, write_results_nix
from rankorder.synthetic import TRAVERSAL_OBJECTS, dataset
from rankorder.traversal import train_and_test, traversal_network
from rankorder.reports.counts import count_result

OUT = Path(__file__).parent / "results" / "nix_spikes.json"


def per_neuron_block(result, trials: int):
    import neo
    import quantities as pq

    dt = result.network.dt
    block = neo.Block(name="per-neuron")
    for b in range(trials):
        seg = neo.Segment(name=f"trial {b}")
        for pop, s in result.spikes.items():
            mine = s[s[:, 0] == b]
            for i in range(result.network.size(pop)):
                seg.spiketrains.append(neo.SpikeTrain(mine[mine[:, 2] == i, 1] * dt * pq.s,
                                                      t_stop=result.steps * dt * pq.s))
        block.segments.append(seg)
    return block


def main(per_neuron_trials: int = 10) -> dict:
    from neo.io import NixIO

    rng = np.random.default_rng(0)
    train_x, train_y = dataset(TRAVERSAL_OBJECTS, 0.05, 50, rng)
    test_x, _ = dataset(TRAVERSAL_OBJECTS, 0.05, 200, rng)
    compiled = backends.get("numpy").compile(traversal_network(3, 2))
    res = train_and_test(compiled, train_x, train_y, test_x)
    n_spikes = int(sum(len(s) for s in res.spikes.values()))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "spikes.nix"
        t0 = time.perf_counter()
        write_results_nix({"test": res}, path)
        t_write = time.perf_counter() - t0
        t0 = time.perf_counter()
        back = read_runs(path)["test"]
        t_read = time.perf_counter() - t0
        same = all(np.array_equal(back.spikes[p], res.spikes[p]) for p in res.spikes)
        size = path.stat().st_size
        block = per_neuron_block(res, per_neuron_trials)
        objects = sum(len(seg.spiketrains) for seg in block.segments)
        t0 = time.perf_counter()
        with NixIO(str(Path(tmp) / "per_neuron.nix"), mode="ow") as f:
            f.write_block(block)
        t_per_neuron = time.perf_counter() - t0
    t0 = time.perf_counter()
    count_result(res)
    t_count = time.perf_counter() - t0
    per_object = t_per_neuron / objects
    neurons = sum(res.network.size(p) for p in res.spikes)
    out = {"benchmark": "nix_spikes", "trials": res.trials, "steps": res.steps, "spikes": n_spikes,
           "write_s": t_write, "read_s": t_read, "file_bytes": size, "round_trip_exact": same,
           "count_s": t_count,
           "per_neuron_layout": {"trials_written": per_neuron_trials, "spiketrains": objects,
                                 "write_s": t_per_neuron, "s_per_spiketrain": per_object,
                                 "estimated_write_s_all_trials": per_object * neurons * res.trials},
           "machine": {"python": sys.version.split()[0], "platform": platform.platform(),
                       "numpy": np.__version__}}
    io.write_json(OUT, out)
    return out


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
