"""Where the traversal network's neurons and steps per inference come from, and leaner forms of it.

For each candidate form (``levels`` L: thresholds per detector; ``ramp`` r:
weight of each readout ramp spike; ``shared_teacher``: one teach relay per
feature for all classes, or one per class and feature), at the traversal
experiment's size (3 features, 2 classes, 3 contacts) and at 77 classes x 64
features:

- neurons by population and steps per test trial by part (the contacts, the
  last packet's processing, the readout ramp), from the network's parameters;
- at the experiment's size on the numpy backend, for seeds 0 .. N-1: the
  agreement of the network's decisions with the algorithm's, the network's
  accuracy, and the energy proxies per inference (spikes, synaptic events,
  neuron updates; rankorder.reports.counts, docs/energy.md). The data, the
  algorithm and the training are those of
  ``rankorder experiment traversal --backend numpy --seed S`` (sigma 0.05, 50
  training and 200 test traversals per object); the first candidate is the
  earlier network (L = 32, r = 1, a teacher per class), and the candidate
  with the current defaults is checked against the command's own agreement
  at every seed;
- the shared-teacher network built at 77 x 64 in a fresh process: build time,
  peak memory, synapses and dense mask entries;
- at 16 features x 10 classes (random objects drawn as benchmarks/scale.py
  draws them, sigma 0.05, 10 training and 20 test traversals per class,
  seeds 0 .. M-1), the agreement again: quantisation that is harmless with 3
  features need not be with more.

Writes benchmarks/results/network_size.json.

    python benchmarks/network_size.py --seeds 5 --mid-seeds 3
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402

#: (levels, ramp, shared_teacher); the first is the earlier default network
CANDIDATES = ((32, 1, False), (32, 1, True), (64, 1, True), (24, 1, True), (16, 1, True), (12, 1, True),
              (8, 1, True), (4, 1, True), (32, 2, True), (32, 4, True), (32, 8, True), (16, 2, True))
#: the candidates also run at MID (features, classes): every ramp and level count the sweep keeps close
MID_CANDIDATES = ((32, 1, False), (32, 1, True), (64, 1, True), (24, 1, True), (16, 1, True), (32, 2, True),
                  (32, 4, True))
SIGMA = 0.05
LARGE = (64, 77)  # features, classes: the YCB object set's size
MID = (16, 10)
MID_TRAIN, MID_TEST = 10, 20


def size(n_features: int, n_classes: int, levels: int, ramp: int, shared: bool) -> dict:
    """Neurons by population and steps per regular test trial by part, from the parameters alone."""
    from rankorder.traversal import TraversalParams, population_sizes

    p = TraversalParams(n_features, n_classes, levels=levels, ramp=ramp, shared_teacher=shared)
    pops = population_sizes(p)
    detectors = sum(v for k, v in pops.items() if k.startswith("detect_"))
    steps = {"contacts": (p.contacts - 1) * p.period_steps, "settle": p.settle_steps, "readout": p.readout_steps}
    return {"features": n_features, "classes": n_classes, "neurons": sum(pops.values()), "detectors": detectors,
            "populations": {k: v for k, v in pops.items() if not k.startswith("detect_")} | {"detect_c (all)": detectors},
            "trial_steps": p.trial_steps, "steps": steps, "max_evidence": p.max_evidence,
            # the teacher_c projections' (pre, post) matrices, all classes: what a dense mask stores
            "teacher_mask_entries": n_classes * p.teachers * n_features * levels,
            "teacher_synapses": n_classes * n_features * levels}


def seed_data(seed: int):
    """The traversal experiment's data and algorithm decisions at ``seed`` (as traversal.evaluate draws them)."""
    from rankorder.algorithm import TemporalClassifier
    from rankorder.experiments.common import Options
    from rankorder.synthetic import TRAVERSAL_OBJECTS, dataset, onsets

    o = Options(backend="numpy", seed=seed)
    rng = np.random.default_rng(seed)
    train_x, train_y = dataset(TRAVERSAL_OBJECTS, SIGMA, o.train, rng, o.noise_model)
    test_x, test_y = dataset(TRAVERSAL_OBJECTS, SIGMA, o.trials, rng, o.noise_model)
    on = onsets(train_x.shape[1])
    algo = TemporalClassifier(timing=o.timing).fit(train_x, train_y, on)
    return train_x, train_y, test_x, test_y, algo.predict(test_x, on)


def mid_data(seed: int):
    """Random objects at MID, drawn as benchmarks/scale.py draws them, and the algorithm's decisions."""
    from rankorder.algorithm import TemporalClassifier
    from rankorder.synthetic import add_noise, onsets

    n_features, n_classes = MID
    rng = np.random.default_rng(seed)
    base = rng.random((n_classes, 3, n_features))
    train_x = add_noise(np.repeat(base, MID_TRAIN, axis=0), SIGMA, "feature", rng)
    test_x = add_noise(np.repeat(base, MID_TEST, axis=0), SIGMA, "feature", rng)
    train_y, test_y = np.repeat(np.arange(n_classes), MID_TRAIN), np.repeat(np.arange(n_classes), MID_TEST)
    on = onsets(3)
    return train_x, train_y, test_x, test_y, TemporalClassifier().fit(train_x, train_y, on).predict(test_x, on)


def measure(levels: int, ramp: int, shared: bool, data) -> dict:
    from rankorder import backends
    from rankorder.experiments.network import class_weights
    from rankorder.reports.counts import count_result
    from rankorder.traversal import train_and_test, traversal_network

    train_x, train_y, test_x, test_y, algo_pred = data
    net = traversal_network(train_x.shape[2], int(train_y.max()) + 1, contacts=train_x.shape[1], levels=levels,
                            ramp=ramp, shared_teacher=shared)
    training: list = []
    t = time.perf_counter()
    compiled = backends.get("numpy").compile(net)
    result = train_and_test(compiled, train_x, train_y, test_x, training)
    wall = time.perf_counter() - t
    pred = result.decisions()
    totals = count_result(result)["totals"]
    train_events = sum(count_result(r, learning=True)["totals"]["synaptic_events"]["total"] for r in training)
    return {"agreement": float(np.mean(pred == algo_pred)), "accuracy": float(np.mean(pred == test_y)),
            "pred": pred, **{k: totals[k]["per_inference"] for k in ENERGY},
            "training_synaptic_events_per_traversal": train_events / len(train_y), "wall_s": wall,
            # where the learned weights lie in [w_min, w_max]: the levels must resolve their differences
            "weight_quantiles_0_10_50_90_100": np.quantile(class_weights(net, compiled.weights),
                                                           [0, 0.1, 0.5, 0.9, 1]).tolist()}


ENERGY = ("spikes", "lif_spikes", "synaptic_events", "neuron_updates")


def sweep(cands, seeds, data_of, label: str) -> list[dict]:
    """Every candidate at every seed: agreement, accuracy, energy proxies; decisions compared to the first's."""
    rows = {c: {"levels": c[0], "ramp": c[1], "shared_teacher": c[2], "runs": []} for c in cands}
    for s in seeds:
        data = data_of(s)
        first = None
        for c in cands:
            m = measure(*c, data)
            pred = m.pop("pred")
            first = pred if first is None else first
            m.update(seed=s, decisions_equal_first_candidate=float(np.mean(pred == first)))
            rows[c]["runs"].append(m)
            print(f"{label} seed {s} L={c[0]} r={c[1]} shared={c[2]}: agreement {m['agreement']:.4f} "
                  f"accuracy {m['accuracy']:.4f} ({m['wall_s']:.1f} s)", file=sys.stderr)
    for row in rows.values():
        for k in ("agreement", "accuracy", "decisions_equal_first_candidate", *ENERGY,
                  "training_synaptic_events_per_traversal"):
            v = [r[k] for r in row["runs"]]
            row[f"{k}_mean"] = float(np.mean(v))
            if k in ("agreement", "accuracy", "decisions_equal_first_candidate"):
                row[f"{k}_min"] = float(np.min(v))
    return list(rows.values())


def parse(text: str | None, default):
    """``--candidates L:r:shared|per_class,...``."""
    if text is None:
        return default
    out = []
    for c in text.split(","):
        parts = c.split(":")
        if len(parts) != 3 or not (parts[0].isdigit() and parts[1].isdigit()) or parts[2] not in ("shared", "per_class"):
            print(f"network_size.py: error: --candidates: {c!r} is not levels:ramp:shared|per_class", file=sys.stderr)
            raise SystemExit(2)
        out.append((int(parts[0]), int(parts[1]), parts[2] == "shared"))
    return tuple(out)


def build_child(n_features: int, n_classes: int, shared: bool) -> None:
    """Build the network once in this (fresh) process; print its size, build time and peak memory."""
    from rankorder.traversal import traversal_network

    t = time.perf_counter()
    net = traversal_network(n_features, n_classes, shared_teacher=shared)
    common.emit({"features": n_features, "classes": n_classes, "shared_teacher": shared,
                 "build_s": time.perf_counter() - t, "neurons": sum(p.size for p in net.populations),
                 "synapses": sum(p.n_synapses for p in net.projections),
                 "mask_entries": sum(p.mask.size for p in net.projections)})


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--child", nargs=3, metavar=("FEATURES", "CLASSES", "SHARED"), help=argparse.SUPPRESS)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--mid-seeds", type=int, default=3)
    ap.add_argument("--candidates", default=None, help="levels:ramp:shared|per_class,... (default: the built-in list)")
    a = ap.parse_args(argv)
    if a.child:
        return build_child(int(a.child[0]), int(a.child[1]), a.child[2] == "shared")
    from rankorder.experiments import traversal
    from rankorder.experiments.common import Options
    from rankorder.traversal import TraversalParams

    cands, mids = parse(a.candidates, CANDIDATES), parse(a.candidates, MID_CANDIDATES)
    d = TraversalParams(3, 2)
    default = (d.levels, d.ramp, d.shared_teacher)
    out = {"benchmark": "network_size", "machine": common.machine(),
           "command": f"python benchmarks/network_size.py --seeds {a.seeds} --mid-seeds {a.mid_seeds}",
           "experiment": "rankorder experiment traversal --backend numpy --seed S (sigma 0.05, 50 training and "
                         "200 test traversals per object), the network built as each candidate says",
           "seeds": list(range(a.seeds)), "earlier_default": dict(zip(("levels", "ramp", "shared_teacher"), cands[0])),
           "default": dict(zip(("levels", "ramp", "shared_teacher"), default))}
    out["rows"] = sweep(cands, range(a.seeds), seed_data, "traversal")
    for row in out["rows"]:
        c = (row["levels"], row["ramp"], row["shared_teacher"])
        row["experiment_size"], row["large"] = size(3, 2, *c), size(*LARGE, *c)
        if c == default:  # the command itself, at every seed: its agreement is this candidate's
            row["experiment_command_agreement"] = [
                traversal.run(Options(backend="numpy", seed=s))["agreement_with_algorithm"] for s in range(a.seeds)]
    out["mid"] = {"features": MID[0], "classes": MID[1], "train_per_class": MID_TRAIN, "test_per_class": MID_TEST,
                  "seeds": list(range(a.mid_seeds)), "rows": sweep(mids, range(a.mid_seeds), mid_data, "mid")}
    # the earlier per-class teacher's dense masks at 77 x 64 (~7 GiB more) are not built here: predicted in "large"
    out["build_large"] = common.child("network_size.py", str(LARGE[0]), str(LARGE[1]), "shared", timeout=900)
    out["load_average_at_end"] = list(os.getloadavg())
    common.write("network_size", out)
    return out


if __name__ == "__main__":
    main()
