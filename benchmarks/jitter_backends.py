"""The traversal network on irregular contacts, on another backend against the NumPy reference.

10 training and 12 test traversals of the S-C-E / E-C-S objects, every
interval times exp(N(0, 0.2)) (at least 25 ms); the same train-and-test on
the reference and on each backend named; compared spike for spike, weight
for weight, decision for decision. Writes benchmarks/results/jitter_backends.json.

    python benchmarks/jitter_backends.py --backend brian2 --setting target=numpy
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--backend", default="brian2")
    ap.add_argument("--setting", nargs="*", default=["target=numpy"], help="compile settings KEY=VALUE")
    ap.add_argument("--jitter", type=float, default=0.2)
    a = ap.parse_args(argv)
    from rankorder import backends
    from rankorder.synthetic import TRAVERSAL_OBJECTS, add_noise
    from rankorder.traversal import train_and_test, traversal_network
    from rankorder.traversal import jittered_onsets

    rng = np.random.default_rng(3)
    net = traversal_network(3, 2)
    tx = np.concatenate([add_noise(np.broadcast_to(o.features(), (5, 3, 3)), 0.05, "feature", rng)
                         for o in TRAVERSAL_OBJECTS])
    ty = np.repeat([0, 1], 5)
    vx = np.concatenate([add_noise(np.broadcast_to(o.features(), (6, 3, 3)), 0.05, "feature", rng)
                         for o in TRAVERSAL_OBJECTS])
    on_tr = jittered_onsets((10, 3), 0.06, a.jitter, rng, 0.025)
    on_te = jittered_onsets((12, 3), 0.06, a.jitter, rng, 0.025)
    settings = dict(s.split("=", 1) for s in a.setting)
    out = {}
    for name, kw in (("numpy", {}), (a.backend, settings)):
        c = backends.get(name).compile(net, **kw)
        r = train_and_test(c, tx, ty, vx, None, on_tr, on_te)
        out[name] = (r.spike_set(), c.weights, r.decisions())
    ref, got = out["numpy"], out[a.backend]
    result = {"benchmark": "jitter_backends", "machine": common.machine(), "backend": a.backend, "settings": settings,
              "onset_jitter": a.jitter, "spikes_reference": len(ref[0]), "spikes_equal": ref[0] == got[0],
              "spikes_only_reference": len(ref[0] - got[0]), "spikes_only_backend": len(got[0] - ref[0]),
              "weights_max_abs_difference": float(max(np.abs(ref[1][k] - got[1][k]).max() for k in ref[1])),
              "decisions_reference": ref[2].tolist(), "decisions_backend": got[2].tolist()}
    print({k: v for k, v in result.items() if k != "machine"}, file=sys.stderr)
    common.write("jitter_backends", result)
    return result


if __name__ == "__main__":
    main()
