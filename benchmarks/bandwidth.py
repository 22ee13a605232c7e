"""This machine's memory bandwidth, STREAM-style, one core: the bound a synaptic event's bytes are set against.

Triad ``c = a + s * b`` in float64, in NumPy two passes (``t = 3 b``: 16
bytes per element; ``c = a + t``: 24), moves 40 bytes per element, and copy
``c = a`` 16 (write-allocate traffic not counted). Measured
for a working set that stays in the L2 cache (the STDP benchmark's 0.8 MB
weight matrix does) and for one far beyond every cache (DRAM). Best of
several repeats.

    python benchmarks/bandwidth.py            # writes benchmarks/results/bandwidth.json
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402

SIZES = {"l2_resident_0.8MB": 100_000, "dram_800MB": 100_000_000}


def measure(n: int, repeats: int) -> dict:
    a, b, c = np.ones(n), np.full(n, 2.0), np.zeros(n)
    tmp = np.empty(n)
    inner = max(1, 20_000_000 // n)  # enough work per timing for a small array
    best_triad = best_copy = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(inner):
            np.multiply(b, 3.0, out=tmp)
            np.add(a, tmp, out=c)  # two passes: 16 + 24 bytes per element
        best_triad = min(best_triad, (time.perf_counter() - t) / inner)
        t = time.perf_counter()
        for _ in range(inner):
            np.copyto(c, a)
        best_copy = min(best_copy, (time.perf_counter() - t) / inner)
    return {"elements": n, "bytes_per_array": 8 * n, "triad_gb_per_s": 40 * n / best_triad / 1e9,
            "copy_gb_per_s": 16 * n / best_copy / 1e9}


def main(argv=None) -> dict:
    data = {"benchmark": "bandwidth", "machine": common.machine(),
            "method": "NumPy, one thread; triad as multiply + add (40 bytes/element over two passes), copy 16 "
                      "bytes/element; best of 5",
            "results": {k: measure(n, 5) for k, n in SIZES.items()}}
    common.write("bandwidth", data)
    for k, r in data["results"].items():
        print(f"bandwidth {k}: triad {r['triad_gb_per_s']:.1f} GB/s, copy {r['copy_gb_per_s']:.1f} GB/s",
              file=sys.stderr)
    return data


if __name__ == "__main__":
    main()
