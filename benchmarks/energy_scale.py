"""Energy proxies per inference at scale: the traversal network against the dense baselines, at matched
accounting and accuracy.

The scale family of ``scale.py`` (F in {3, 8, 16, 32, 64} features, C in
{2, 10, 77} classes, random objects of 3 contacts, sigma 0.05) on the NumPy
reference. Each point trains every class (``--train`` traversals), runs a
batched test of ``--test-trials`` traversals and counts that run's operations
from its spikes (``rankorder.reports.counts``); every energy profile prices
them per inference. The dense baselines (``dense``, ``ordered``,
``transition``) are counted from their arithmetic and their word reads
(``reports.energy``) and priced on the CPU profile, the only one that prices
multiply-accumulates and memory reads; so is the network simulated on a CPU.

Accuracy: the baselines are trained and tested on the point's own
traversals; the network's accuracy is that of the point's largest committed
test, this run's or scale.json's (the same family, training and seed, 2 test
traversals per class), with the baselines rerun on that test's traversals. A
baseline and the network are *matched* where their accuracies on the same
test differ by at most 1 point; every ratio says whether it is.

    python benchmarks/energy_scale.py                         # the whole grid
    python benchmarks/energy_scale.py --features 3 8 --classes 2
    python benchmarks/energy_scale.py --reprice               # committed counts: memory, accuracies, ratios again
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402

FEATURES = (3, 8, 16, 32, 64)
CLASSES = (2, 10, 77)
CONTACTS = 3
SIGMA = 0.05
BASELINES = ("dense", "ordered", "transition")
MATCH = 0.01  # accuracies within 1 point are matched


def task(n_features: int, n_classes: int, train: int, test_trials: int, seed: int) -> tuple:
    """This benchmark's traversals of a point: ``train`` per class, ``test_trials`` of random classes."""
    from rankorder.synthetic import add_noise

    rng = np.random.default_rng(seed)
    base = rng.random((n_classes, CONTACTS, n_features))
    train_x = add_noise(np.repeat(base, train, axis=0), SIGMA, "feature", rng)
    train_y = np.repeat(np.arange(n_classes), train)
    test_y = np.sort(rng.integers(0, n_classes, test_trials))
    test_x = add_noise(base[test_y], SIGMA, "feature", rng)
    return train_x, train_y, test_x, test_y


def baseline_accuracy(train_x, train_y, test_x, test_y) -> dict:
    """Each dense baseline trained and tested on these traversals (``rankorder.algorithm``'s classifiers)."""
    from rankorder.algorithm import DenseBaseline, OrderedDenseBaseline, TransitionBaseline

    out = {}
    for name, cls in zip(BASELINES, (DenseBaseline, OrderedDenseBaseline, TransitionBaseline)):
        out[name] = float(np.mean(cls().fit(train_x, train_y).predict(test_x) == test_y))
    return out


def child(n_features: int, n_classes: int, train: int, test_trials: int, seed: int) -> None:
    from rankorder import backends
    from rankorder.traversal import train_and_test, traversal_network
    from rankorder.reports import counts, energy

    train_x, train_y, test_x, test_y = task(n_features, n_classes, train, test_trials, seed)
    net = traversal_network(n_features, n_classes, contacts=CONTACTS)
    t = time.perf_counter()
    compiled = backends.get("numpy").compile(net)
    result = train_and_test(compiled, train_x, train_y, test_x)
    sim_s = time.perf_counter() - t
    c = counts.count_result(result)
    common.emit({"n_features": n_features, "n_classes": n_classes, "train_per_class": train,
                 "test_trials": test_trials, "simulate_s": sim_s, "steps_per_trial": result.steps,
                 "accuracy": float(np.mean(result.decisions() == test_y)),
                 "baseline_accuracy": baseline_accuracy(train_x, train_y, test_x, test_y),
                 "operations_per_inference": {"network": energy.network_operations(c["totals"])},
                 "synapses": sum(p.n_synapses for p in net.projections),
                 "neurons": sum(p.size for p in net.populations)})


def price(point: dict) -> None:
    """Operations, word reads and energies per inference of a point, with and without memory, from its counts."""
    from rankorder.reports import energy

    F, C = point["n_features"], point["n_classes"]
    profiles = energy.builtin_profiles()
    ops = {"network": point["operations_per_inference"]["network"]}
    ops.update({b: energy.BASELINE_OPERATIONS[b](CONTACTS, F, C) for b in BASELINES})
    reads = {"network": energy.network_memory(ops["network"], point["synapses"], point["neurons"])}
    reads.update({b: energy.baseline_memory(b, CONTACTS, F, C) for b in BASELINES})
    point["operations_per_inference"] = ops
    point["word_reads_per_inference"] = reads
    point["word_bytes"] = energy.WORD_BYTES
    for key, with_reads in (("pj_per_inference", False), ("pj_per_inference_with_memory", True)):
        point[key] = {}
        for m in ops:
            use = {**ops[m], **reads[m]} if with_reads else ops[m]
            priced = {p.name: energy.price(use, p) for p in profiles}
            point[key][m] = {p: v["pj"] if v["priced"] else None for p, v in priced.items()}
            if not with_reads:
                point.setdefault("unpriced", {})[m] = {p: v["unpriced"] for p, v in priced.items()}


def scale_test(point: dict, scale: dict) -> dict | None:
    """scale.json's numpy test of this point, if it ran the same family, training and seed."""
    if not scale or (scale.get("train_per_class"), scale.get("seed"), scale.get("sigma")) != (
            point["train_per_class"], point.get("seed", 0), SIGMA):
        return None
    for q in scale.get("points", {}).get("numpy", []):
        if (q["n_features"], q["n_classes"]) == (point["n_features"], point["n_classes"]) and q.get("ok") \
                and q.get("accuracy") is not None:
            return q
    return None


def match(point: dict, scale: dict) -> None:
    """Accuracies on the point's largest committed test, whether each baseline matches the network, and the ratios."""
    import scale as scale_bench

    F, C = point["n_features"], point["n_classes"]
    if "baseline_accuracy" not in point:  # a point recorded before baselines were tested: same traversals again
        point["baseline_accuracy"] = baseline_accuracy(*task(F, C, point["train_per_class"], point["test_trials"],
                                                             point.get("seed", 0)))
    test = {"source": "this run", "n": point["test_trials"], "network": point["accuracy"],
            **point["baseline_accuracy"]}
    other = scale_test(point, scale)
    if other is not None and other["test_trials"] > test["n"]:
        data = scale_bench.task(F, C, other["train_per_class"], other["test_per_class"], point.get("seed", 0))
        test = {"source": f"scale.json (numpy, {other['test_per_class']} test traversals per class, "
                          f"measured {other.get('measured_utc', '?')})", "n": other["test_trials"],
                "network": other["accuracy"], **baseline_accuracy(*data)}
    point["accuracy_matched_test"] = test
    if test["network"] is None:  # no committed accuracy of the network here: nothing to match against
        test["unmatched_because"] = "no committed network accuracy for this point"
        point["matched"] = {b: False for b in BASELINES}
    else:
        point["matched"] = {b: bool(abs(test["network"] - test[b]) <= MATCH + 1e-12) for b in BASELINES}
    ratios = {}
    for prof, net in point["pj_per_inference"]["network"].items():
        if net is None:
            continue
        net_mem = point["pj_per_inference_with_memory"]["network"][prof]
        ratios[prof] = {b: {"without_memory": net / point["pj_per_inference"][b]["cpu_dense"],
                            "with_memory": net_mem / point["pj_per_inference_with_memory"][b]["cpu_dense"],
                            "matched": point["matched"][b]}
                        for b in BASELINES}
    point["ratio_network_over_baseline"] = ratios


def finish(data: dict) -> dict:
    scale_path = common.RESULTS / "scale.json"
    scale = json.loads(scale_path.read_text()) if scale_path.exists() else {}
    for r in data["points"]:
        r.setdefault("seed", data["seed"])
        price(r)
        match(r, scale)
    data["points"].sort(key=lambda r: (r["n_classes"], r["n_features"]))
    data["memory_model"] = MEMORY_MODEL
    data["cheaper"] = cheaper(data["points"])
    data["matched_points"] = {b: [[r["n_features"], r["n_classes"]] for r in data["points"] if r["matched"][b]]
                              for b in BASELINES}
    return data


MEMORY_MODEL = ("32-bit words; each array an inference reads (its input, a baseline's centroids, the network's "
                "weights, and u and v of every neuron) is read once per use at the smallest memory that holds the "
                "whole array: 8 KB, 32 KB, 1 MB SRAM or DRAM, 5 / 10 / 50 / 650 pJ a word (Horowitz 2014, ISSCC, "
                "Fig. 1.1.9, 45 nm: 10 / 20 / 100 pJ per 64-bit access and DRAM 1.3-2.6 nJ, its low end, halved "
                "per 32-bit word). Intermediates (sums, outer products, distances) stay in registers; writes are "
                "not charged. The neuromorphic profiles' figures already include their on-chip memory.")


def cheaper(points: list[dict]) -> dict:
    """Per network profile, without and with memory: the points where the network's proxy is below each dense
    baseline's CPU proxy."""
    out = {}
    for key, label in (("pj_per_inference", "without_memory"), ("pj_per_inference_with_memory", "with_memory")):
        out[label] = {}
        profiles = sorted({p for r in points for p in r[key]["network"]})
        for prof in profiles:
            out[label][prof] = {b: [[r["n_features"], r["n_classes"]] for r in points
                                    if r[key]["network"][prof] is not None
                                    and r[key]["network"][prof] < r[key][b]["cpu_dense"]] for b in BASELINES}
    return out


def _sig3(x: float) -> str:
    """Three significant figures, thousands apart by a space: 29 200, 563, 84.5, 2.56."""
    r = float(f"{x:.3g}")
    return f"{int(r):,}".replace(",", " ") if r >= 1000 else f"{r:g}"


def _acc(x: float) -> str:
    return "100" if x == 1.0 else f"{100 * x:.1f}"


def table(data: dict) -> str:
    """docs/energy.md's table at scale: tests, accuracies, matches, the transition baseline's CPU energy and the
    network's ratios to it, arithmetic only / with memory."""
    from rankorder.reports import document as D

    head = ("| C x F | test (n) | network | dense / ordered / transition | matched | transition on CPU: arithmetic / "
            "with memory | `truenorth` / transition | `loihi` / transition | network on `cpu_dense` / transition |")
    lines = [head, "|" + "---|" * 9]
    for r in sorted(data["points"], key=lambda r: (r["n_classes"], r["n_features"])):
        t, ratio, m = r["accuracy_matched_test"], r["ratio_network_over_baseline"], r["matched"]
        matched = "all three" if all(m.values()) else ", ".join(b for b in BASELINES if m[b]) or "none"
        cells = [f"{r['n_classes']} x {r['n_features']}",
                 f"{'this run' if t['source'] == 'this run' else 'scale.json'} ({t['n']})", f"{_acc(t['network'])} %",
                 " / ".join(_acc(t[b]) for b in BASELINES) + " %", matched,
                 f"{D.pj(r['pj_per_inference']['transition']['cpu_dense'])} / "
                 f"{D.pj(r['pj_per_inference_with_memory']['transition']['cpu_dense'])}"]
        cells += [f"{_sig3(ratio[p]['transition']['without_memory'])} / {_sig3(ratio[p]['transition']['with_memory'])}"
                  for p in ("truenorth", "loihi", "cpu_dense")]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def figure(data: dict) -> None:
    """Left: energy proxy per inference against C x F, the CPU side with memory (solid) and arithmetic only (dotted);
    right: the network over the transition baseline, with and without memory, filled where accuracies match."""
    plt = common.pyplot()
    pts = sorted(data["points"], key=lambda r: (r["n_classes"] * r["n_features"], r["n_classes"]))
    fig, (ax, rx) = plt.subplots(1, 2, figsize=(13.5, 7.4))
    styles = {"spinnaker1_system": "C2", "spinnaker1_incremental": "C4", "loihi": "C0", "cpu_dense": "C3",
              "truenorth": "C1"}
    markers = {2: "o", 10: "s", 77: "^"}
    first_c = min(r["n_classes"] for r in pts)
    for C in sorted({r["n_classes"] for r in pts}):
        sub = [r for r in pts if r["n_classes"] == C]
        xs = np.array([r["n_classes"] * r["n_features"] for r in sub], dtype=float)
        mk = markers.get(C, "o")
        first = C == first_c
        for prof, col in styles.items():
            with_mem = [r["pj_per_inference_with_memory"]["network"].get(prof) for r in sub]
            if any(y is None for y in with_mem):
                continue
            ax.plot(xs, np.asarray(with_mem) * 1e-12, "-", color=col, marker=mk, ms=4,
                    label=f"network on {prof}" if first else None)
            if prof == "cpu_dense":
                ax.plot(xs, [r["pj_per_inference"]["network"][prof] * 1e-12 for r in sub], ":", color=col, lw=1)
            if prof not in ("truenorth", "loihi", "cpu_dense"):
                continue
            for key, ls, lab in (("without_memory", ":", "arithmetic only"), ("with_memory", "-", "with memory")):
                ys = [r["ratio_network_over_baseline"][prof]["transition"][key] for r in sub]
                rx.plot(xs, ys, ls, color=col, lw=1.2 if key == "with_memory" else 0.9,
                        label=f"{prof} / transition, {lab}" if first else None)
                for x, y, r in zip(xs, ys, sub):
                    ok = r["matched"]["transition"]
                    rx.plot([x], [y], mk, ms=6, color=col, mfc=col if ok else "white")
        for base, ls in (("dense", (0, (1, 1))), ("ordered", "-."), ("transition", "--")):
            ax.plot(xs, [r["pj_per_inference_with_memory"][base]["cpu_dense"] * 1e-12 for r in sub], linestyle=ls,
                    color="k", marker=mk, ms=4, alpha=0.8, label=f"{base} on cpu_dense, with memory" if first else None)
            ax.plot(xs, [r["pj_per_inference"][base]["cpu_dense"] * 1e-12 for r in sub], linestyle=ls, color="grey",
                    lw=0.8, alpha=0.6, label=f"{base}, arithmetic only" if first else None)
    for C, mk in markers.items():
        ax.plot([], [], mk, color="grey", label=f"C = {C}")
    rx.plot([], [], "o", color="grey", label="accuracies matched (within 1 point)")
    rx.plot([], [], "o", color="grey", mfc="white", label="unmatched")
    rx.axhline(1.0, color="k", ls=":", lw=1, label="equal cost")
    for a in (ax, rx):
        a.set_xscale("log")
        a.set_yscale("log")
        a.set_xlabel("classes x features (C F), C in {2, 10, 77}, F in {3 ... 64}")
        a.grid(True, which="major", alpha=0.3)
    ax.set_ylabel("energy proxy per inference (J)")
    ax.set_title("Energy proxy per inference (dotted: CPU arithmetic only)", fontsize=10)
    rx.set_ylabel("network on profile / transition baseline on cpu_dense")
    rx.set_title("Network over the transition baseline, with and without memory reads", fontsize=10)
    ax.legend(fontsize=6.5, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3)
    rx.legend(fontsize=6.5, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2)
    fig.suptitle("Traversal network vs dense baselines, 3 contacts; network counted from its spikes on the NumPy "
                 f"reference ({data['test_trials']} test traversals, {data['train_per_class']} training per class); "
                 "memory: Horowitz 2014, 45 nm", fontsize=9.5)
    fig.tight_layout()
    common.save_figure(fig, "energy_scale")


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--features", nargs="*", type=int, default=list(FEATURES))
    ap.add_argument("--classes", nargs="*", type=int, default=list(CLASSES))
    ap.add_argument("--train", type=int, default=2, help="training traversals per class")
    ap.add_argument("--test-trials", type=int, default=8, help="test traversals per point (random classes)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=1800, help="seconds per point")
    ap.add_argument("--plot-only", action="store_true")
    ap.add_argument("--table", action="store_true", help="print docs/energy.md's table from the committed results")
    ap.add_argument("--reprice", action="store_true",
                    help="recompute memory, accuracies, matches and ratios of the committed points (no network run)")
    a = ap.parse_args(argv)
    path = common.RESULTS / "energy_scale.json"
    if a.plot_only or a.table:
        data = json.loads(path.read_text())
        figure(data) if a.plot_only else print(table(data), end="")
        return data
    if a.child:
        child(a.features[0], a.classes[0], a.train, a.test_trials, a.seed)
        return {}
    old = json.loads(path.read_text()) if path.exists() else {}
    if a.reprice:
        if not old.get("points"):
            raise SystemExit(f"energy_scale.py: --reprice needs committed points in {path}")
        data = finish(old)
        common.write("energy_scale", data)
        figure(data)
        return data
    same = all(old.get(k) == v for k, v in (("train_per_class", a.train), ("test_trials", a.test_trials),
                                            ("seed", a.seed)))
    points = old.get("points", []) if same else []
    data = {"benchmark": "energy_scale", "machine": common.machine(), "train_per_class": a.train,
            "test_trials": a.test_trials, "seed": a.seed, "contacts": CONTACTS, "sigma": SIGMA,
            "backend": "numpy", "points": points, "failed": []}
    for c in a.classes:
        for f in a.features:
            r = common.child("energy_scale.py", "--features", str(f), "--classes", str(c), "--train", str(a.train),
                             "--test-trials", str(a.test_trials), "--seed", str(a.seed), timeout=a.timeout)
            if not r.get("ok"):
                data["failed"].append({"n_features": f, "n_classes": c, "error": r.get("error")})
                print(f"energy_scale F={f} C={c}: {r.get('error')}", file=sys.stderr)
                continue
            r["measured_utc"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
            data["points"] = [q for q in data["points"] if (q["n_features"], q["n_classes"]) != (f, c)] + [r]
            print(f"energy_scale F={f} C={c}: {r['simulate_s']:.1f} s", file=sys.stderr)
            common.write("energy_scale", finish(data))
    data = finish(data)
    common.write("energy_scale", data)
    figure(data)
    return data


if __name__ == "__main__":
    main()
