"""The algorithm's full reproduction: ``rankorder reproduce`` (the paper's three experiments, host NumPy).

    python benchmarks/reproduction.py        # writes benchmarks/results/reproduction.json

Wall and CPU time per experiment and in total, and peak memory. The
algorithm is host-side NumPy, not a simulator: there are no simulated steps
or synaptic events to count.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402


def child(seed: int) -> None:
    from rankorder.experiments import reproduce

    parts = {}
    for module, _ in reproduce.SECTIONS:  # time each experiment inside the command
        def timed_run(*args, _run=module.run, _name=module.NAME, **kwargs):
            t1, c1 = time.perf_counter(), time.process_time()
            out = _run(*args, **kwargs)
            parts[_name] = {"wall_s": time.perf_counter() - t1, "cpu_s": time.process_time() - c1}
            return out
        module.run = timed_run
    common.mark_baseline()
    t, c = time.perf_counter(), time.process_time()
    with tempfile.TemporaryDirectory() as out:
        reproduce.run(out, seed=seed)
    common.emit({"experiments": parts, "wall_s": time.perf_counter() - t, "cpu_s": time.process_time() - c,
                 "seed": seed, "steps_per_s": None, "synaptic_events_per_s": None})


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    if a.child:
        child(a.seed)
        return {}
    data = {"benchmark": "reproduction", "machine": common.machine(), **common.child("reproduction.py", "--seed",
                                                                                   str(a.seed))}
    common.write("reproduction", data)
    print(f"reproduction: {data.get('wall_s', data.get('error'))}", file=sys.stderr)
    return data


if __name__ == "__main__":
    main()
