"""Loihi 2 bundle loader throughput: test traversals per minute of a trained traversal bundle, on Loihi2SimCfg.

    python benchmarks/loihi2_loader.py [--trials 120] [--out benchmarks/results/loihi2_loader.json]
    python benchmarks/loihi2_loader.py --python /path/to/other/.venv/bin/python --per-trial --trials 3 --out X

Trains the traversal network (3 features, 2 classes) with the reference in
fixed point, writes it as a run, exports it with ``--python``'s rankorder
(default: this checkout), then times ``python BUNDLE/load_bundle.py`` on
``--trials`` test traversals: all in one invocation (one runtime), or with
``--per-trial`` one invocation per traversal with a (steps, size) stimulus,
the interface of bundle version 1. Wall time includes starting Python and
Lava. Spikes are compared with the fixed-point reference's.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402

from rankorder.backends.numpy import BACKEND as REFERENCE  # noqa: E402
from rankorder.synthetic import TRAVERSAL_OBJECTS, add_noise  # noqa: E402
from rankorder.traversal import traversal_network  # noqa: E402
from rankorder.traversal import teacher_bias, test_stimulus, training_stimulus  # noqa: E402
from rankorder.runs import write_network  # noqa: E402


def trained(run_dir: Path, seed: int = 0):
    rng = np.random.default_rng(seed)
    net = traversal_network(3, 2)
    c = REFERENCE.compile(net, precision="fixed", seed=seed)
    for k, o in enumerate(TRAVERSAL_OBJECTS):
        x = add_noise(np.broadcast_to(o.features(), (10, 3, 3)), 0.05, "feature", rng)
        stim, steps = training_stimulus(net, x)
        c.run(steps, stim, learning=True, bias=teacher_bias(net, k))
    net = net.with_weights(c.weights)
    write_network(run_dir, net)
    return net, rng


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=120)
    ap.add_argument("--copies", type=int, default=32)
    ap.add_argument("--python", default=sys.executable, help="the Python whose rankorder exports the bundle")
    ap.add_argument("--per-trial", action="store_true", help="one loader invocation per traversal (version 1)")
    ap.add_argument("--out", default=str(common.RESULTS / "loihi2_loader.json"))
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="rankorder-loader-") as tmp:
        tmp = Path(tmp)
        net, rng = trained(tmp / "run")
        env = {**{k: v for k, v in os.environ.items() if k != "PYTHONPATH"}, "PYTHONDONTWRITEBYTECODE": "1"}
        if a.python == sys.executable:
            env["PYTHONPATH"] = str(common.ROOT / "src")
        subprocess.run([a.python, "-m", "rankorder", "export", "--target", "loihi2", str(tmp / "run"), "--out",
                        str(tmp / "B")], check=True, env=env, cwd=tmp, capture_output=True)
        objs = np.stack([o.features() for o in TRAVERSAL_OBJECTS])
        x = add_noise(objs[np.arange(a.trials) % len(objs)], 0.05, "feature", rng)
        stim, steps = test_stimulus(net, x)
        ref = REFERENCE.compile(net, precision="fixed").run(steps, stim)
        loader = [sys.executable, str(tmp / "B" / "load_bundle.py"), str(tmp / "B")]
        t = time.perf_counter()
        got = {}
        if a.per_trial:
            for k in range(a.trials):
                np.savez(tmp / "s.npz", **{n: v[k] for n, v in stim.items()})
                subprocess.run(loader + ["--stimulus", str(tmp / "s.npz"), "--steps", str(steps), "--out",
                                         str(tmp / "o.npz"), "--simulate"], check=True, capture_output=True)
                for n, v in np.load(tmp / "o.npz").items():
                    got.setdefault(n, []).append(v)
            got = {n: np.stack(v) for n, v in got.items()}
        else:
            np.savez(tmp / "s.npz", **stim)
            subprocess.run(loader + ["--stimulus", str(tmp / "s.npz"), "--steps", str(steps), "--out",
                                     str(tmp / "o.npz"), "--copies", str(a.copies)], check=True, capture_output=True)
            got = dict(np.load(tmp / "o.npz"))
        wall = time.perf_counter() - t
    same = all(np.array_equal(got[p.name], ref.raster(p.name)) for p in net.populations)
    exporter = "this checkout" if a.python == sys.executable else "another checkout's rankorder (--python)"
    out = {"benchmark": "loihi2_loader", "machine": common.machine(), "exporter": exporter,
           "mode": "per-trial" if a.per_trial else f"one runtime, {a.copies} copies per round",
           "trials": a.trials, "steps_per_trial": steps, "wall_s": wall,
           "traversals_per_minute": 60 * a.trials / wall, "same_spikes_as_fixed_reference": same}
    common.io.write_json(a.out, out)
    print(out)
    return out


if __name__ == "__main__":
    main()
