"""Every benchmark, one command: ``make benchmarks`` (or ``python benchmarks/run_all.py``).

Writes benchmarks/results/{bandwidth,engines,reproduction,stdp,traversal,scale,summary}.json and
stdp.png, traversal.png, scale.png. docs/performance.md reads its numbers
from these files. ``--quick`` runs a small grid (a smoke run, minutes).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bandwidth  # noqa: E402
import common  # noqa: E402
import engines  # noqa: E402
import reproduction  # noqa: E402
import scale  # noqa: E402
import stdp  # noqa: E402
import traversal  # noqa: E402


def summary(parts: dict) -> dict:
    s = {"machine": common.machine(), "seconds": parts.pop("_seconds")}
    st = parts.get("stdp", {})
    s["stdp"] = {k: v for k, v in st.items() if k.startswith("ratio_")}
    for v, r in st.get("variants", {}).items():
        s["stdp"][v] = {k: r.get(k) for k in ("run_s", "total_s", "synaptic_events_per_s", "peak_rss_mib",
                                              "same_output_spikes", "max_weight_difference", "error") if k in r}
    s["traversal"] = {n: {k: r.get(k) for k in ("wall_s", "simulate_wall_s", "steps_per_s", "synaptic_events_per_s",
                                                 "peak_rss_mib", "temporal_accuracy", "error") if k in r}
                      for n, r in parts.get("traversal", {}).get("backends", {}).items()}
    sc = parts.get("scale", {})
    s["scale"] = {"fits": sc.get("fits", {}), "unavailable": sc.get("unavailable", {}), "largest": {}}
    for n, rows in sc.get("points", {}).items():
        ok = [r for r in rows if r.get("ok")]
        failed = [r for r in rows if not r.get("ok")]
        if ok:
            big = max(ok, key=lambda r: r["plastic_synapses"])
            s["scale"]["largest"][n] = {k: big.get(k) for k in ("n_features", "n_classes", "plastic_synapses",
                                                                "total_s", "peak_rss_mib", "accuracy")}
        if failed:
            s["scale"].setdefault("failed", {})[n] = [(r["n_features"], r["n_classes"], r.get("error")) for r in failed]
    s["bandwidth"] = parts.get("bandwidth", {}).get("results")
    s["engines"] = {k: v for k, v in parts.get("engines", {}).get("work", {}).items()}
    reps = parts.get("reproduction", {})
    s["reproduction"] = {k: reps.get(k) for k in ("wall_s", "cpu_s", "peak_rss_mib", "experiments", "error")
                         if k in reps}
    return s


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes: F in {3, 8}, C = 2; 10/40 traversals")
    ap.add_argument("--skip", nargs="*", default=[], choices=["bandwidth", "engines", "reproduction", "stdp", "traversal", "scale"])
    a = ap.parse_args(argv)
    parts, seconds = {}, {}
    jobs = [("bandwidth", lambda: bandwidth.main([])),
            ("engines", lambda: engines.main([])),
            ("reproduction", lambda: reproduction.main([])),
            ("stdp", lambda: stdp.main(["--repeats", "2" if a.quick else "5"])),
            ("traversal", lambda: traversal.main(["--train", "10", "--trials", "40"] if a.quick else [])),
            ("scale", lambda: scale.main(["--features", "3", "8", "--classes", "2"] if a.quick else []))]
    for name, job in jobs:
        if name in a.skip:
            continue
        t = time.perf_counter()
        parts[name] = job()
        seconds[name] = time.perf_counter() - t
        print(f"{name}: {seconds[name]:.0f} s", file=sys.stderr)
    for name, _ in jobs:  # a part not run this time: its last results file
        f = common.RESULTS / f"{name}.json"
        if name not in parts and f.exists():
            parts[name] = json.loads(f.read_text())
    parts["_seconds"] = seconds
    common.write("summary", summary(parts))
    print(f"wrote {common.RESULTS}/", file=sys.stderr)


if __name__ == "__main__":
    main()
