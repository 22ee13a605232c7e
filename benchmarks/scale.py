"""Scale family: the traversal network at F features x C classes, on every backend present.

F in {3, 8, 16, 32, 64}, C in {2, 10, 77} (77: the YCB object set's size). Each
point compiles the network once, trains every class (one learning run per
class, ``--train`` traversals each, teacher bias on) and runs one batched test
(``--test`` traversals per class) of random objects, in its own process.

The network's own connectivity (rankorder.traversal): per class an
all-to-all plastic order layer ``previous (F) -> detect_c (F * L)``, so
``C * F * F * L`` plastic synapses (L = 32 levels), plus ``2 C F L`` gate and
cancel synapses and ``C F L`` teacher, flush and evidence synapses each. The plot sets measured time
and memory against that count.

    python benchmarks/scale.py                    # all backends, the full grid
    python benchmarks/scale.py --backends numpy --features 3 8 --classes 2

One point on its own, compared with the reference's trained weights, then recorded in scale.json:

    python benchmarks/scale.py --child --backend numpy --features 64 --classes 77 --save-weights ref.npz
    python benchmarks/scale.py --child --backend brian2 --features 64 --classes 77 --weights-like ref.npz > p.txt
    python benchmarks/scale.py --add-point p.txt --features 64 --classes 77
"""

from __future__ import annotations

import argparse
import json
import os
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
    """The traversal network's size, from its parameters alone (the child counts the built network)."""
    from rankorder.traversal import TraversalParams

    p = TraversalParams(n_features, n_classes)
    levels, K = p.levels, p.slots
    return {"plastic_synapses_predicted": n_classes * n_features * n_features * levels, "levels": levels,
            # features, echo (3 stages), onset, tick, coinc, hold, previous, flush; teach; detect_c; accumulator
            "neurons_predicted": n_features * (2 * K + 5) + K + 2 + p.teachers
            + n_classes * n_features * levels + n_classes,
            # the 10 shared populations and one detect_c per class; 2 K + 14 shared projections (K start_d,
            # K - 1 onset_block_s) and order/gate/cancel/teacher/flush/evidence per class
            "populations_predicted": n_classes + 10, "projections_predicted": 6 * n_classes + 2 * K + 14}


def task(n_features: int, n_classes: int, train: int, test: int, seed: int) -> tuple:
    """A point's traversals: random objects of 3 contacts, ``train`` and ``test`` noisy traversals per class."""
    from rankorder.synthetic import add_noise

    rng = np.random.default_rng(seed)
    base = rng.random((n_classes, 3, n_features))
    train_x = add_noise(np.repeat(base, train, axis=0), SIGMA, "feature", rng)
    train_y = np.repeat(np.arange(n_classes), train)
    test_x = add_noise(np.repeat(base, test, axis=0), SIGMA, "feature", rng)
    return train_x, train_y, test_x, np.repeat(np.arange(n_classes), test)


def child(name: str, n_features: int, n_classes: int, train: int, test: int, seed: int,
          test_limit: int | None = None, save_weights: str | None = None, weights_like: str | None = None) -> None:
    from rankorder.traversal import train_and_test, traversal_network

    from rankorder import backends

    backends.get(name)
    common.mark_baseline()  # imports done: what follows is the network's
    t0 = time.perf_counter()
    net = traversal_network(n_features, n_classes)
    t_build = time.perf_counter() - t0
    train_x, train_y, test_x, test_y = task(n_features, n_classes, train, test, seed)
    if test_limit:  # the first test_limit trials only: a backend too slow for the whole test set
        pick = np.random.default_rng(seed + 1).permutation(len(test_y))[:test_limit]
        test_x, test_y = test_x[np.sort(pick)], test_y[np.sort(pick)]
    compiled, settings, t_compile = bk.compile_network(name, net)
    counting = bk.Counting(compiled)
    t = time.perf_counter()
    result = train_and_test(counting, train_x, train_y, test_x)
    t_sim = time.perf_counter() - t
    plastic = sum(p.n_synapses for p in net.plastic_projections)
    r = {"backend": name, "settings": settings, "n_features": n_features, "n_classes": n_classes,
         "train_per_class": train, "test_per_class": test, "test_trials": len(test_y), "build_s": t_build,
         "compile_s": t_compile,
         "simulate_s": t_sim, "train": counting.totals(True), "test": counting.totals(False),
         "plastic_synapses": plastic, "synapses": sum(p.n_synapses for p in net.projections),
         "neurons": sum(p.size for p in net.populations),
         "populations": len(net.populations), "projections": len(net.projections),
         "accuracy": float(np.mean(result.decisions() == test_y))}
    r["total_s"] = t_build + t_compile + t_sim
    r["measured_utc"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    r["load_average_at_end"] = list(os.getloadavg())
    r["simulate_cpu_s"] = r["train"]["cpu_s"] + r["test"]["cpu_s"]
    if save_weights:  # the trained weights, for another backend's point to be compared with (--weights-like)
        np.savez(save_weights, backend=name, **compiled.weights)
    if weights_like:
        r["weights_vs"] = compare_weights(compiled.weights, weights_like)
    r["synaptic_events"] = r["train"]["synaptic_events"] + r["test"]["synaptic_events"]
    r.update(predictions(net, n_features, n_classes, train, len(test_y)))
    r["steps_per_s"] = (r["train"]["steps"] + r["test"]["steps"]) / t_sim
    r["synaptic_events_per_s"] = (r["train"]["synaptic_events"] + r["test"]["synaptic_events"]) / t_sim
    common.emit(r)


def compare_weights(weights: dict, path: str) -> dict:
    """How far the trained ``weights`` are from those another point saved (``--save-weights``): the largest
    absolute difference over every plastic synapse, and whether each is equal to 1e-9 relative to the larger
    (the conformance matrix's "exact")."""
    other = np.load(path)
    diff = max(float(np.max(np.abs(weights[k] - other[k]), initial=0.0)) for k in weights)
    equal = all(np.allclose(weights[k], other[k], rtol=1e-9, atol=0.0) for k in weights)
    return {"backend": str(other["backend"]), "file": Path(path).name, "projections": len(weights),
            "values": int(sum(v.size for v in weights.values())), "max_abs_difference": diff,
            "equal_to_1e-9_relative": bool(equal and set(weights) == set(other.files) - {"backend"})}


def predictions(net, n_features: int, n_classes: int, train: int, test_trials: int) -> dict:
    """What the connectivity predicts, before measuring.

    Events: each traversal's 3 packets reach ``previous`` (3 F spikes), each
    spike crosses every class's order layer (C * F * L synapses); every
    class is trained ``train`` times and there are ``test_trials`` test
    traversals (``test`` per class): 3 (train C + test_trials) C F^2 L
    (= 3 (train + test) C^2 F^2 L), less the features the encoder leaves
    silent (value < 0.1).
    Memory: the dense weight matrices (float64) and masks (bool), once in the
    Network and once in the compiled copy, CSR arrays of sparse projections,
    and the batched test's state per neuron and trial (u, v, bias when per
    trial, one ring slot per delay, spike flag).
    """
    from rankorder.backends.numpy.delivery import SPARSE_DENSITY

    L = 32
    size = {p.name: p.shape[0] * p.shape[1] for p in net.projections}  # pre x post, without a dense view
    dense = sum(size.values())
    sparse = sum(p.n_synapses for p in net.projections if p.connector == "explicit" and p.plasticity is None
                 and p.n_synapses <= SPARSE_DENSITY * size[p.name])
    trials = test_trials
    depth = {pop.name: 1 + max((q.delay for q in net.projections if q.post == pop.name), default=0)
             for pop in net.populations}
    state = sum(trials * pop.size * (8 + 8 + 8 * depth[pop.name] + 1) for pop in net.populations)
    return {"events_predicted": 3 * (train * n_classes + test_trials) * n_classes * n_features ** 2 * L,
            "memory_predicted_mib": (dense * 2 * (8 + 1) + sparse * (8 + 8) + state) / 2**20}


def add_point(a) -> dict:
    """A point measured on its own by ``scale.py --child``, recorded like the points this script runs."""
    text = Path(a.add_point).read_text()
    try:  # a point file (one JSON object), or the child's output (its last line that is one)
        r = json.loads(text)
    except json.JSONDecodeError:
        lines = [ln for ln in text.splitlines() if ln.startswith("{")]
        if not lines:
            raise SystemExit(f"scale.py: no result line in {a.add_point}") from None
        r = json.loads(lines[-1])
    if (r.get("train_per_class"), r.get("test_per_class")) != (a.train, a.test):
        raise SystemExit(f"scale.py: {a.add_point} has train/test {r.get('train_per_class')}/"
                         f"{r.get('test_per_class')}, scale.json's workload is {a.train}/{a.test}")
    r.setdefault("ok", True)
    r.update({k: v for k, v in counts(r["n_features"], r["n_classes"]).items() if k not in r})
    data = json.loads((common.RESULTS / "scale.json").read_text())
    rows = [q for q in data["points"].get(r["backend"], [])
            if (q["n_features"], q["n_classes"]) != (r["n_features"], r["n_classes"])] + [r]
    data["points"][r["backend"]] = sorted(rows, key=lambda q: (q["n_classes"], q["n_features"]))
    data["fits"] = {name: fits(rows) for name, rows in data["points"].items()}
    common.write("scale", data)
    figure(data)
    return data


def earlier_points(a) -> dict:
    """The points of an earlier scale.json with the same workload: a run replaces only the points it measures."""
    path = common.RESULTS / "scale.json"
    if not path.exists():
        return {}
    old = json.loads(path.read_text())
    same = all(old.get(k) == v for k, v in (("train_per_class", a.train), ("test_per_class", a.test),
                                            ("seed", a.seed), ("sigma", SIGMA)))
    return old.get("points", {}) if same else {}


def fits(rows: list) -> dict:
    """Power-law exponents and ratios of one backend's completed points."""
    ok = [r for r in rows if r.get("ok")]
    if not ok:
        return {}
    big = [r for r in ok if r["plastic_synapses"] >= 1e5]  # past the per-step overheads
    return {
        "exponent_cpu_vs_plastic_synapses_at_C77": fit(
            [r["plastic_synapses"] for r in ok if r["n_classes"] == 77],
            [r["simulate_cpu_s"] for r in ok if r["n_classes"] == 77]),
        "exponent_cpu_vs_predicted_events_above_1e5_synapses": fit(
            [r["events_predicted"] for r in big], [r["simulate_cpu_s"] for r in big]),
        "exponent_wall_vs_predicted_events_above_1e5_synapses": fit(
            [r["events_predicted"] for r in big], [r["simulate_s"] for r in big]),
        "exponent_events_measured_vs_predicted": fit([r["events_predicted"] for r in ok],
                                                     [r["synaptic_events"] for r in ok]),
        "events_measured_over_predicted": [r["synaptic_events"] / r["events_predicted"] for r in ok],
        "cpu_ns_per_event_above_1e5_synapses": [1e9 * r["simulate_cpu_s"] / r["synaptic_events"] for r in big],
        "memory_measured_over_predicted": [memory(r) / r["memory_predicted_mib"] for r in ok],
        "plastic_synapses_match_prediction": all(r["plastic_synapses"] == r["plastic_synapses_predicted"]
                                                 for r in ok),
    }


def memory(r: dict) -> float:
    """Peak memory above the interpreter's baseline: of the whole process tree where it was sampled (a Lava
    graph's worker processes), else the Python process's peak plus its largest child's."""
    if "tree_peak_rss_mib" in r:
        return max(r["tree_peak_rss_mib"] - r["baseline_rss_mib"], r["peak_above_baseline_mib"])
    return r["peak_above_baseline_mib"]


def fit(xs, ys) -> float | None:
    """Slope of log y against log x (the exponent of a power law)."""
    xs, ys = np.asarray(xs, float), np.asarray(ys, float)
    ok = (xs > 0) & (ys > 0)
    if ok.sum() < 2:
        return None
    return float(np.polyfit(np.log(xs[ok]), np.log(ys[ok]), 1)[0])


def figure(data: dict) -> None:
    plt = common.pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    markers = {2: "o", 10: "s", 77: "^"}
    everything = []
    for name, rows in data["points"].items():
        ok = [r for r in rows if r.get("ok")]
        everything += ok
        for c in sorted({r["n_classes"] for r in ok}):
            sub = sorted([r for r in ok if r["n_classes"] == c], key=lambda r: r["n_features"])
            kw = dict(marker=markers.get(c, "o"), label=f"{name}, C = {c}")
            axes[0].plot([r["events_predicted"] for r in sub], [r["synaptic_events"] for r in sub], **kw)
            axes[1].plot([r["events_predicted"] for r in sub], [r["simulate_s"] for r in sub], **kw)
            axes[2].plot([r["memory_predicted_mib"] for r in sub], [memory(r) for r in sub], **kw)
    if everything:
        lo = min(r["events_predicted"] for r in everything)
        hi = max(r["events_predicted"] for r in everything)
        axes[0].plot([lo, hi], [lo, hi], "k:", lw=1, label="measured = predicted")
        lo = min(r["memory_predicted_mib"] for r in everything)
        hi = max(r["memory_predicted_mib"] for r in everything)
        axes[2].plot([lo, hi], [lo, hi], "k:", lw=1, label="measured = predicted")
        big = max(everything, key=lambda r: r["events_predicted"])
        xs = np.array([min(r["events_predicted"] for r in everything), big["events_predicted"]])
        axes[1].plot(xs, big["simulate_s"] * xs / big["events_predicted"], "k:", lw=1,
                     label="proportional (through the largest)")
    labels = (("synaptic events predicted  3 (C train + test trials) C F^2 L", "synaptic events measured",
               "events: measured vs the connectivity's count"),
              ("synaptic events predicted  3 (C train + test trials) C F^2 L", "wall seconds (training + test runs)",
               "simulation cost against the connectivity's count"),
              ("memory predicted (MiB)", "peak memory above baseline (MiB)", "memory: measured vs predicted"))
    for ax, (xl, yl, title) in zip(axes, labels):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_title(title, fontsize=10)
        ax.grid(True, which="major", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"Traversal network, F in {{3..64}} features, C in {{2, 10, 77}} classes, L = 32 levels; "
                 f"{data['train_per_class']} training + {data['test_per_class']} test traversals per class")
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
    ap.add_argument("--test-limit", type=int, default=0,
                    help="run only this many of the test trials (drawn at random; 0: all, or the backend's "
                         "harness.TEST_LIMIT); recorded per point")
    ap.add_argument("--timeout", type=float, default=7200, help="seconds per point before it is reported as such")
    ap.add_argument("--plot-only", action="store_true", help="redraw scale.png from scale.json")
    ap.add_argument("--add-point", metavar="FILE",
                    help="record in scale.json the point that `scale.py --child ...` (same --train, --test, --seed) "
                         "printed into FILE, then refit and redraw")
    ap.add_argument("--save-weights", metavar="NPZ", help="with --child: save the trained weights in NPZ")
    ap.add_argument("--weights-like", metavar="NPZ",
                    help="with --child: record how far the trained weights are from those saved in NPZ")
    a = ap.parse_args(argv)
    if a.plot_only:
        data = json.loads((common.RESULTS / "scale.json").read_text())
        figure(data)
        return data
    if a.child:
        child(a.backend, a.features[0], a.classes[0], a.train, a.test, a.seed, a.test_limit or None,
              a.save_weights, a.weights_like)
        return {}
    if a.add_point:
        return add_point(a)
    names = a.backends or common.backend_names()
    data = {"benchmark": "scale", "machine": common.machine(), "train_per_class": a.train,
            "test_per_class": a.test, "sigma": SIGMA, "seed": a.seed,
            "workload": "compile once; one learning run per class (train traversals back to back, 3 contacts 60 "
                        "steps apart, 2 hold intervals between traversals); one batched test run (test traversals "
                        "per class, 3 contacts + readout)",
            "points": earlier_points(a), "unavailable": {}, "fits": {}}
    for name in names:
        limit = a.test_limit or bk.TEST_LIMIT.get(name)
        extra = ["--test-limit", str(limit)] if limit else []
        why = common.available(name)
        if why:
            data["unavailable"][name] = why
            continue
        rows = data["points"].get(name, [])
        for c in a.classes:
            for f in a.features:
                pred = counts(f, c)
                why = bk.not_attempted(name, pred["populations_predicted"] + pred["projections_predicted"])
                if why:
                    r = {"ok": False, "error": why, "args": []}
                else:
                    r = common.child("scale.py", "--backend", name, "--features", str(f), "--classes", str(c),
                                     "--train", str(a.train), "--test", str(a.test), "--seed", str(a.seed), *extra,
                                     timeout=a.timeout)
                r.update({k: v for k, v in pred.items() if k not in r})
                r.setdefault("n_features", f)
                r.setdefault("n_classes", c)
                rows = [q for q in rows if (q["n_features"], q["n_classes"]) != (f, c)] + [r]
                rows.sort(key=lambda q: (q["n_classes"], q["n_features"]))
                msg = (f"{r['total_s']:.1f} s, {r['peak_rss_mib']:.0f} MiB" if r.get("ok") else r.get("error"))
                print(f"scale {name} F={f} C={c}: {msg}", file=sys.stderr)
                data["points"][name] = rows
                common.write("scale", data)
    for name, rows in data["points"].items():
        data["fits"][name] = fits(rows)
    common.write("scale", data)
    figure(data)
    return data


if __name__ == "__main__":
    main()
