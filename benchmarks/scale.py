"""Scale family: the traversal network at F features x C classes, on every backend present.

F in {3, 8, 16, 32, 64}, C in {2, 10, 77} (77: the YCB object set's size). Each
point compiles the network once, trains every class (one learning run per
class, ``--train`` traversals each, teacher bias on) and runs one batched test
(``--test`` traversals per class) of random objects, in its own process.

The network's own connectivity (rankorder.model.traversal): per class an
all-to-all plastic order layer ``previous (F) -> detect_c (F * L)``, so
``C * F * F * L`` plastic synapses (L = 32 levels), plus ``2 C F L`` gate and
cancel synapses and ``C F L`` evidence synapses. The plot sets measured time
and memory against that count.

    python benchmarks/scale.py                    # all backends, the full grid
    python benchmarks/scale.py --backends numpy --features 3 8 --classes 2
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import harness as bk  # noqa: E402
import common  # noqa: E402

FEATURES = (3, 8, 16, 32, 64)
CLASSES = (2, 10, 77)
SIGMA = 0.05


def counts(n_features: int, n_classes: int) -> dict:
    from rankorder.model import traversal_network
    from rankorder.model.traversal import TraversalParams

    levels = TraversalParams(n_features, n_classes).levels
    return {"plastic_synapses_predicted": n_classes * n_features * n_features * levels, "levels": levels,
            "neurons_predicted": 2 * n_features + n_classes * n_features * levels + n_classes,
            "_builder": traversal_network}


def child(name: str, n_features: int, n_classes: int, train: int, test: int, seed: int) -> None:
    from rankorder.experiments.common import add_noise
    from rankorder.experiments.network import train_and_test
    from rankorder.model import traversal_network

    from rankorder import backends

    backends.get(name)
    common.mark_baseline()  # imports done: what follows is the network's
    t0 = time.perf_counter()
    net = traversal_network(n_features, n_classes)
    t_build = time.perf_counter() - t0
    rng = np.random.default_rng(seed)
    base = rng.random((n_classes, 3, n_features))
    train_x = add_noise(np.repeat(base, train, axis=0), SIGMA, "feature", rng)
    train_y = np.repeat(np.arange(n_classes), train)
    test_x = add_noise(np.repeat(base, test, axis=0), SIGMA, "feature", rng)
    test_y = np.repeat(np.arange(n_classes), test)
    compiled, settings, t_compile = bk.compile_network(name, net)
    counting = bk.Counting(compiled)
    t = time.perf_counter()
    result = train_and_test(counting, train_x, train_y, test_x)
    t_sim = time.perf_counter() - t
    plastic = sum(p.n_synapses for p in net.plastic)
    r = {"backend": name, "settings": settings, "n_features": n_features, "n_classes": n_classes,
         "train_per_class": train, "test_per_class": test, "build_s": t_build, "compile_s": t_compile,
         "simulate_s": t_sim, "train": counting.totals(True), "test": counting.totals(False),
         "plastic_synapses": plastic, "synapses": sum(p.n_synapses for p in net.projections),
         "neurons": sum(p.size for p in net.populations),
         "accuracy": float(np.mean(result.decisions() == test_y))}
    r["total_s"] = t_build + t_compile + t_sim
    r["steps_per_s"] = (r["train"]["steps"] + r["test"]["steps"]) / t_sim
    r["synaptic_events_per_s"] = (r["train"]["synaptic_events"] + r["test"]["synaptic_events"]) / t_sim
    common.emit(r)


def fit(xs, ys) -> float | None:
    """Slope of log y against log x (the exponent of a power law)."""
    xs, ys = np.asarray(xs, float), np.asarray(ys, float)
    ok = (xs > 0) & (ys > 0)
    if ok.sum() < 2:
        return None
    return float(np.polyfit(np.log(xs[ok]), np.log(ys[ok]), 1)[0])


def figure(data: dict) -> None:
    plt = common.pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    markers = {2: "o", 10: "s", 77: "^"}
    for name, rows in data["points"].items():
        ok = [r for r in rows if r.get("ok")]
        for c in sorted({r["n_classes"] for r in ok}):
            sub = sorted([r for r in ok if r["n_classes"] == c], key=lambda r: r["n_features"])
            syn = [r["plastic_synapses"] for r in sub]
            kw = dict(marker=markers.get(c, "o"), label=f"{name}, C = {c}")
            axes[0].plot(syn, [r["train"]["cpu_s"] / r["train"]["steps"] * 1e3 for r in sub], **kw)
            axes[1].plot(syn, [r["test"]["wall_s"] / max(r["test"]["trial_steps"], 1) * 1e6 for r in sub], **kw)
            axes[2].plot(syn, [r["peak_above_baseline_mib"] for r in sub], **kw)
    x = np.logspace(2, 7.2, 10)
    for ax, title, unit in ((axes[0], "training: CPU time per step", "ms"),
                            (axes[1], "batched test: wall time per trial-step", "us"),
                            (axes[2], "peak memory above the process after imports", "MiB")):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("plastic synapses  C * F * F * L")
        ax.set_ylabel(unit)
        ax.set_title(title, fontsize=10)
        ax.grid(True, which="major", alpha=0.3)
    ys = [r for rows in data["points"].values() for r in rows if r.get("ok")]
    if ys:  # a slope-1 guide through the largest point's training cost
        big = max(ys, key=lambda r: r["plastic_synapses"])
        y0 = big["train"]["cpu_s"] / big["train"]["steps"] * 1e3
        axes[0].plot(x, y0 * x / big["plastic_synapses"], "k:", lw=1, label="proportional to synapses")
    axes[0].legend(fontsize=7)
    fig.suptitle("Traversal network scale family: F in {3..64} features, C in {2, 10, 77} classes, L = 32 levels")
    fig.tight_layout()
    common.save_figure(fig, "scale")


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--backend")
    ap.add_argument("--backends", nargs="*", help="default: every registered backend")
    ap.add_argument("--features", nargs="*", type=int, default=list(FEATURES))
    ap.add_argument("--classes", nargs="*", type=int, default=list(CLASSES))
    ap.add_argument("--train", type=int, default=2, help="training traversals per class")
    ap.add_argument("--test", type=int, default=2, help="test traversals per class")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=1800, help="seconds per point before it is reported as such")
    a = ap.parse_args(argv)
    if a.child:
        child(a.backend, a.features[0], a.classes[0], a.train, a.test, a.seed)
        return {}
    names = a.backends or common.backend_names()
    data = {"benchmark": "scale", "machine": common.machine(), "train_per_class": a.train,
            "test_per_class": a.test, "sigma": SIGMA, "seed": a.seed,
            "workload": "compile once; one learning run per class (train traversals back to back, 4 contacts of "
                        "60 steps each); one batched test run (test traversals per class, 3 contacts + readout)",
            "points": {}, "unavailable": {}, "fits": {}}
    for name in names:
        why = common.available(name)
        if why:
            data["unavailable"][name] = why
            continue
        rows = []
        for c in a.classes:
            for f in a.features:
                pred = counts(f, c)
                pred.pop("_builder")
                r = common.child("scale.py", "--backend", name, "--features", str(f), "--classes", str(c),
                                 "--train", str(a.train), "--test", str(a.test), "--seed", str(a.seed),
                                 timeout=a.timeout)
                r.update({k: v for k, v in pred.items() if k not in r})
                r.setdefault("n_features", f)
                r.setdefault("n_classes", c)
                rows.append(r)
                msg = (f"{r['total_s']:.1f} s, {r['peak_rss_mib']:.0f} MiB" if r.get("ok") else r.get("error"))
                print(f"scale {name} F={f} C={c}: {msg}", file=sys.stderr)
                data["points"][name] = rows
                common.write("scale", data)
        ok = [r for r in rows if r.get("ok")]
        if ok:
            syn = [r["plastic_synapses"] for r in ok]
            data["fits"][name] = {
                "train_cpu_per_step_vs_plastic_synapses": fit(syn, [r["train"]["cpu_s"] / r["train"]["steps"]
                                                                    for r in ok]),
                "test_wall_per_trial_step_vs_plastic_synapses": fit(syn, [r["test"]["wall_s"] /
                                                                          r["test"]["trial_steps"] for r in ok]),
                "peak_memory_above_baseline_vs_plastic_synapses": fit(syn, [r["peak_above_baseline_mib"]
                                                                            for r in ok]),
                "plastic_synapses_match_prediction": all(r["plastic_synapses"] == r["plastic_synapses_predicted"]
                                                         for r in ok),
            }
        common.write("scale", data)
    figure(data)
    return data


if __name__ == "__main__":
    main()
