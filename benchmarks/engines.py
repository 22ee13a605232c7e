"""The reference before and after: the literal loop, the NumPy loop and the compiled loop on the same work.

Work: the traversal experiment's simulator part at its defaults (2 objects,
50 training traversals each as one learning run per class, then 400 test
traversals in one batched run), and the STDP benchmark's 1 s. All three give
the same spikes and weights (tests/backends/test_numpy_reference.py); this
checks it again and times them. CPU seconds, best of 3.

    python benchmarks/engines.py           # writes benchmarks/results/engines.json
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402
import stdp  # noqa: E402

ENGINES = ("literal", "numpy", "c")


def compile_with(engine: str, net):
    if engine == "literal":
        from tests.backends.literal import CompiledNumpy

        return CompiledNumpy(net)
    from rankorder.backends.numpy import BACKEND

    c = BACKEND.compile(net)
    c.engine = engine
    return c


def traversal_work(engine: str):
    from rankorder.synthetic import TRAVERSAL_OBJECTS, dataset
    from rankorder.traversal import train_and_test, traversal_network

    rng = np.random.default_rng(0)
    train_x, train_y = dataset(TRAVERSAL_OBJECTS, 0.05, 50, rng, "feature")
    test_x, _ = dataset(TRAVERSAL_OBJECTS, 0.05, 200, rng, "feature")
    net = traversal_network(train_x.shape[2], 2, contacts=train_x.shape[1])
    compiled = compile_with(engine, net)
    r = train_and_test(compiled, train_x, train_y, test_x)
    return r, compiled.weights


def stdp_work(engine: str):
    raster, w0 = stdp.inputs()
    compiled = compile_with(engine, stdp.network(w0))
    r = compiled.run(stdp.STEPS, {"poisson": raster[None]}, learning=True)
    return r, compiled.weights


def measure(work, engine: str, repeats: int = 3):
    best, out = float("inf"), None
    for _ in range(repeats):
        c = time.process_time()
        out = work(engine)
        best = min(best, time.process_time() - c)
    return best, out


def same(a, b) -> bool:
    ra, wa = a
    rb, wb = b
    return (all(np.array_equal(ra.spikes[k], rb.spikes[k]) for k in ra.spikes)
            and all(np.array_equal(wa[k], wb[k]) for k in wa))


def main(argv=None) -> dict:
    from rankorder.backends.numpy import kernel

    sys.path.insert(0, str(common.ROOT))
    data = {"benchmark": "engines", "machine": common.machine(), "unit": "CPU seconds of this process, best of 3",
            "kernel": "c" if kernel.load() is not None else kernel.error(), "work": {}}
    for name, work in (("traversal_experiment", traversal_work), ("stdp_benchmark", stdp_work)):
        rows, outs = {}, {}
        for e in ENGINES:
            if e == "c" and kernel.load() is None:
                continue
            rows[e], outs[e] = measure(work, e)
        data["work"][name] = {"cpu_s": rows,
                              "identical_to_literal": {e: same(outs["literal"], outs[e]) for e in outs if e != "literal"},
                              "speedup_over_literal": {e: rows["literal"] / rows[e] for e in rows if e != "literal"}}
        print(f"engines {name}: {rows}", file=sys.stderr)
    common.write("engines", data)
    return data


if __name__ == "__main__":
    main()
