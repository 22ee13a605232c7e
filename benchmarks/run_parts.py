"""CPU seconds per part of a batched test run on the reference's C loop, by thread count.

Each part is timed with ``time.thread_time`` on whichever thread runs it and summed over threads, so the
figures are CPU, not wall, and hold on a loaded machine too: what each part costs, and which of them run on
every thread (the kernel, the blocks' set-up, the filling of the spike arrays) or on one alone while the
others wait (the checks of the run's arguments, the spike arrays' layout between the two phases, the rest
of the run outside both). Used by benchmarks/reference_batch.py after its timed runs (the timing wrappers
are installed only here, and removed after), and alone, for the 400 test traversals only:

    .venv/bin/python benchmarks/run_parts.py --repeats 40     # writes benchmarks/results/run_parts.json
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
import time
from collections import defaultdict
from contextlib import ExitStack, contextmanager

from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402

from rankorder import io  # noqa: E402
from rankorder.backends import base  # noqa: E402
from rankorder.backends.numpy import c_loop, kernel  # noqa: E402

#: part -> (owner, attribute) whose calls are timed
PARTS = {
    "checks of the run's arguments (prepare_run: stimulus, learning, biases)": (base, "prepare_run"),
    "blocks (c_loop.record: a block's set-up, the kernel, its records)": (c_loop, "record"),
    "blocks' set-up (c_arguments.Block, within the blocks)": (c_loop, "Block"),
    "spike arrays' layout (c_loop.SpikeArrays: offsets, one lent array)": (c_loop.SpikeArrays, "__init__"),
    "spike arrays' filling (SpikeArrays.fill, a block per job)": (c_loop.SpikeArrays, "fill"),
}
KERNEL = {"kernel's step loop (ro_run)": "ro_run", "kernel's scatter of records (ro_scatter)": "ro_scatter"}


@contextmanager
def _timed(owner, attribute, label, acc, lock):
    real = getattr(owner, attribute)

    def timed(*a, **k):
        c0 = time.thread_time()
        try:
            return real(*a, **k)
        finally:
            with lock:
                acc[label] += time.thread_time() - c0

    setattr(owner, attribute, timed)
    try:
        yield
    finally:
        setattr(owner, attribute, real)


def cpu_ms_per_part(compiled, steps, stimulus, threads: int, repeats: int) -> dict[str, float]:
    """Milliseconds of CPU per run in each part, the mean of ``repeats`` runs on ``threads`` threads after one
    untimed run; with the whole run's process CPU and what of it is outside the kernel."""
    acc, lock = defaultdict(float), threading.Lock()
    lib = kernel.load()
    old_threads, compiled.threads = compiled.threads, threads
    try:
        with _all_timed(lib, acc, lock):
            compiled.run(steps, stimulus)
            acc.clear()
            c0 = time.process_time()
            for _ in range(repeats):
                compiled.run(steps, stimulus)
            total = time.process_time() - c0
    finally:
        compiled.threads = old_threads
    out = {label: 1e3 * acc[label] / repeats for label in list(PARTS) + list(KERNEL)}
    out["whole run (process CPU of compiled.run)"] = 1e3 * total / repeats
    out["outside the kernel"] = out["whole run (process CPU of compiled.run)"] - sum(out[k] for k in KERNEL)
    return {k: round(v, 3) for k, v in out.items()}


@contextmanager
def _all_timed(lib, acc, lock):
    with ExitStack() as stack:
        for label, (owner, attribute) in PARTS.items():
            stack.enter_context(_timed(owner, attribute, label, acc, lock))
        for label, name in KERNEL.items():  # the kernel's calls, below their checked wrappers
            stack.enter_context(_timed(getattr(lib, name), "function", label, acc, lock))
        yield


def main(argv=None) -> dict:
    import reference_batch
    from rankorder import backends
    from rankorder.traversal import test_stimulus

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=40, help="timed runs per thread count (default 40)")
    a = ap.parse_args(argv)
    load_before = list(os.getloadavg())
    net, train_x, train_y, test_x = reference_batch.traversals_400()
    compiled = backends.get("numpy").compile(net, threads=1)
    if compiled.engine != "c":
        raise SystemExit("run_parts: error: the C loop is not available here")
    reference_batch._train(compiled, train_x, train_y)
    stim, steps = test_stimulus(net, test_x)
    command = " ".join(["python benchmarks/run_parts.py"] + list(sys.argv[1:] if argv is None else argv))
    out = {"benchmark": "run_parts", "command": command, "machine": common.machine(),
           "workload": "traversals_400 (benchmarks/reference_batch.py)", "repeats": a.repeats,
           "cpu_ms_per_part": {f"threads_{t}": cpu_ms_per_part(compiled, steps, stim, t, a.repeats) for t in (1, 2)},
           "load_average_before": load_before, "load_average_after": list(os.getloadavg())}
    io.write_json(common.RESULTS / "run_parts.json", out)
    return out


if __name__ == "__main__":
    main()
