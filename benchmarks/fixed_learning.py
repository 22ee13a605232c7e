"""Fixed-point learning on stock Lava against the reference's fixed-point mode, on the trained traversal network.

The traversal experiment's network (``traversal_network(3, 2)``: 288 plastic weights per class) is trained class by
class (``rankorder.traversal.train_and_test``'s training runs: ``--train`` noisy traversals per object,
feature noise 0.05) on the ``lava`` backend with ``precision=fixed`` and on the reference with ``precision=fixed``,
both with the same ``seed`` (the learning rule's ``rng_seed``). After each training run the script records, per
plastic projection, in mantissa steps: the mean signed weight difference (Lava minus reference), the mean absolute
difference, how many weights differ, each side's mean weight change in that run, and whether the spikes are equal;
and the conformance grader's errors over the training runs (``weight_bias_steps``, ``weight_mean``, ...) with the
grade under the ``lava-fixed`` row's declaration.

    PYTHONPATH=src python benchmarks/fixed_learning.py [--train 1] [--seed 0]
    # writes benchmarks/results/fixed_learning.json
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402

from rankorder import backends  # noqa: E402
from rankorder.conformance import grading  # noqa: E402
from rankorder.conformance.matrix import declaration  # noqa: E402
from rankorder.synthetic import TRAVERSAL_OBJECTS, dataset  # noqa: E402
from rankorder.traversal import params_of, teacher_bias, training_stimulus, traversal_network  # noqa: E402


def _steps(q, name, w) -> np.ndarray:
    return q.weights_to_lava(name, w)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--train", type=int, default=1, help="noisy traversals per object in each training run")
    ap.add_argument("--seed", type=int, default=0, help="the learning rule's rng_seed on both sides")
    ap.add_argument("--data-seed", type=int, default=0, help="the traversals' noise")
    ap.add_argument("--out", default="fixed_learning")
    a = ap.parse_args(argv)
    net = traversal_network(3, 2)
    x, y = dataset(TRAVERSAL_OBJECTS, 0.05, a.train, np.random.default_rng(a.data_seed), "feature")
    ref = backends.get("numpy").compile(net, precision="fixed", seed=a.seed)
    lava = backends.get("lava").compile(net, precision="fixed", seed=a.seed)
    q = ref.quantised
    runs, refs, gots = [], [], []
    try:
        for c in range(params_of(net).n_classes):
            stim, steps = training_stimulus(net, x[y == c])
            run = dict(steps=steps, stimulus=stim, learning=True, bias=teacher_bias(net, c))
            before = {n: _steps(q, n, w) for n, w in ref.weights.items()}
            t0 = time.perf_counter()
            r_ref = ref.run(**run)
            t1 = time.perf_counter()
            r_lava = lava.run(**run)
            t2 = time.perf_counter()
            row = {"class": c, "steps": steps, "spikes_equal": r_ref.spike_set() == r_lava.spike_set(),
                   "seconds": {"reference": round(t1 - t0, 2), "lava": round(t2 - t1, 2)}, "projections": {}}
            for n in r_ref.weights:
                wr, wl = _steps(q, n, r_ref.weights[n]), _steps(q, n, r_lava.weights[n])
                d = (wl - wr)[net.projection(n).mask]
                row["projections"][n] = {
                    "weights": int(d.size), "differ": int((d != 0).sum()),
                    "mean_signed_diff_steps": float(d.mean()), "mean_abs_diff_steps": float(np.abs(d).mean()),
                    "mean_change_steps": {"reference": float((wr - before[n]).mean()),
                                          "lava": float((wl - before[n]).mean())}}
            runs.append(row)
            refs.append(r_ref)
            gots.append(r_lava)
            print(row, flush=True)
    finally:
        lava.close()
    cfg = next(c for c in declaration("lava").configurations if c.id == "lava-fixed")
    declared, tol, _ = cfg.expected("trained traversal", True)
    err = grading.measure(refs, gots)
    result = {"network": "traversal_network(3, 2)", "train_per_object": a.train, "seed": a.seed,
              "data_seed": a.data_seed, "training_runs": runs,
              "grader": {"errors": err, "declared": declared, "tolerances": tol, "grade": grading.grade(err, tol)},
              "machine": common.machine()}
    path = common.write(a.out, result)
    print(path)
    return result


if __name__ == "__main__":
    main()
