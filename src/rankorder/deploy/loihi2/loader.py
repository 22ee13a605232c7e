"""Check a rankorder Loihi 2 bundle, rebuild its stock-process graph from manifest.json, and run trials.

Standalone: ``--check`` needs only Python; running needs numpy and lava-nc, never rankorder. The bundle carries this
file as ``load_bundle.py``, with Loihi 2's limits written into it at export (``FIELDS``), and the graph builder the
``lava`` backend simulates as ``lava_graph.py``; manifest.json lists a sha256 for each of them and for resources.json.

    python load_bundle.py BUNDLE --check
    python load_bundle.py BUNDLE --stimulus STIM.npz [--steps N] --out SPIKES.npz [--learn]

``STIM.npz`` maps input names to bool rasters ``(trials, steps, size)`` (or
``(steps, size)``: one trial). Test trials run as parallel copies, many per
round, all in one Lava runtime, each from rest; with ``--learn`` they run one
after another with on-chip learning (``LearningDense``), the trained weights
as the start, each trial with the run-time biases of its phase of the
bundle's training schedule (``training``: trial k is phase ``order[k]``),
and the learned weights are written too. ``SPIKES.npz`` maps every
population to its raster ``(trials, steps, size)``. A bad bundle or
argument: one line ``load_bundle: error: ...`` and exit 2.

The check (``rankorder/deploy/loihi2/schema.py``, which export writes into this file with the limits) reads every
file as a regular file inside the bundle (no symbolic link), bounds the manifest's size and nesting before parsing
it, validates the whole manifest against a schema before it uses any field, and imports nothing from the bundle. It
guards against a damaged or mis-edited bundle; it cannot guard against whoever can rewrite this file (``rankorder
check BUNDLE`` can: docs/reliability.md, "Threat model").
"""

from __future__ import annotations

import argparse
import hashlib
import os
import signal
import sys
import types
from pathlib import Path

from rankorder.deploy.loihi2.schema import BundleError, check, read  # export writes schema.py in place of this line


def _stimulus(m: dict, path: str, steps: int | None) -> tuple[dict, int, int]:
    """(input -> (trials, steps, size) bool, trials, steps); ``steps`` None: the stimulus's own."""
    import numpy as np

    try:
        raw = dict(np.load(path))
    except (OSError, ValueError) as e:
        raise BundleError(f"{path}: cannot be read as npz ({e})") from None
    inputs = {i["name"]: i["size"] for i in m["graph"]["inputs"]}
    unknown = set(raw) - set(inputs)
    if unknown:
        raise BundleError(f"{path}: inputs {sorted(unknown)} are not in the bundle (it has {sorted(inputs)})")
    if steps is None:
        if not raw:
            raise BundleError(f"{path}: no input raster, so --steps is needed")
        x = np.asarray(next(iter(raw.values())))
        steps = int(x.shape[-2]) if x.ndim >= 2 else 0
        if steps < 1:
            raise BundleError(f"{path}: input {next(iter(raw))!r} has shape {x.shape}: no steps")
    trials = None
    out = {}
    for name, x in raw.items():
        x = np.asarray(x)
        x = x[None] if x.ndim == 2 else x
        if x.ndim != 3 or x.shape[1:] != (steps, inputs[name]) or (trials is not None and x.shape[0] != trials):
            raise BundleError(f"{path}: input {name!r} has shape {x.shape}, expected (trials, {steps}, "
                              f"{inputs[name]})")
        trials = x.shape[0]
        out[name] = x.astype(bool)
    return out, trials or 1, steps


def schedule(m: dict, trials: int) -> list[dict]:
    """Each learning trial's run-time biases, population -> (mantissa, exponent) per neuron: the bundle's own,
    with the biases of the training phase the schedule (``training.order``) gives that trial."""
    import numpy as np

    own = {p["name"]: {"bias_mant": p["bias_mant"], "bias_exp": p["bias_exp"]} for p in m["graph"]["populations"]}
    t = m["training"]
    if t is None:
        return [{n: (np.asarray(b["bias_mant"]), np.asarray(b["bias_exp"])) for n, b in own.items()}] * trials
    if trials != len(t["order"]):
        names = [t["phases"][k]["name"] for k in t["order"]]
        raise BundleError(f"--learn: the stimulus has {trials} trial(s), the bundle's training schedule "
                          f"{len(t['order'])} ({', '.join(names)}, in this order)")
    return [{n: (np.asarray(b["bias_mant"]), np.asarray(b["bias_exp"]))
             for n, b in {**own, **t["phases"][k]["bias"]}.items()} for k in t["order"]]


def _graph_module(bundle: Path, m: dict):
    """lava_graph.py, from the bytes whose sha256 the manifest lists (read once: no file swapped in between)."""
    data = read(bundle, "lava_graph.py")
    if hashlib.sha256(data).hexdigest() != m["files"]["lava_graph.py"]:
        raise BundleError("lava_graph.py: changed since the check")
    mod = types.ModuleType("lava_graph")
    mod.__file__ = str(bundle / "lava_graph.py")
    sys.modules["lava_graph"] = mod
    exec(compile(data, mod.__file__, "exec"), mod.__dict__)
    return mod


def run(bundle, stimulus: dict, steps: int, trials: int, learn: bool = False, copies: int = 32, m=None):
    """Every trial from rest in one runtime: (population -> (trials, steps, size) bool, learned weights)."""
    import numpy as np

    bundle = Path(bundle)
    m = m or check(bundle)
    lava_graph = _graph_module(bundle, m)
    spec = m["graph"]
    plastic = [p["name"] for p in spec["projections"] if p.get("learning")]
    batch = 1 if learn else max(1, min(int(copies), trials))  # trials run at once, one copy of the graph each
    biases = schedule(m, trials) if learn else None
    graph = lava_graph.Graph(spec, copies=batch, learning=plastic if learn else ())
    pops = {p["name"]: p["size"] for p in spec["populations"]}
    out = {n: np.zeros((trials, steps, s), bool) for n, s in pops.items()}
    try:
        for lo in range(0, trials, batch):
            hi = min(lo + batch, trials)
            stim = {}
            for i in spec["inputs"]:
                x = np.zeros((batch, steps, i["size"]), bool)
                if i["name"] in stimulus:
                    x[: hi - lo] = stimulus[i["name"]][lo:hi]
                stim[i["name"]] = x.transpose(0, 2, 1).reshape(batch * i["size"], steps)
            rec = graph.run(steps, stim, biases[lo] if learn else None)
            for n, s in pops.items():
                out[n][lo:hi] = rec[n].reshape(batch, s, steps).transpose(0, 2, 1)[: hi - lo]
        learned = {n: graph.get_weights(n).astype(np.int64) for n in plastic} if learn else {}
    finally:
        graph.stop()
    return out, learned


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("bundle")
    ap.add_argument("--check", action="store_true", help="validate the bundle without running it")
    ap.add_argument("--stimulus", help="npz: input name -> bool raster (trials, steps, size)")
    ap.add_argument("--steps", type=int, help="steps per trial (default: the stimulus's)")
    ap.add_argument("--out", help="npz to write: population -> bool raster (trials, steps, size)")
    ap.add_argument("--learn", action="store_true", help="on-chip learning (LearningDense), trials in sequence")
    ap.add_argument("--copies", type=int, default=32, help="parallel trial copies per round (test runs)")
    a = ap.parse_args(argv)
    signal.signal(signal.SIGTERM, _interrupt)  # the runtime is stopped on SIGTERM too
    try:
        if a.check:
            check(a.bundle)
            print(f"{a.bundle}: ok")
            return 0
        if not (a.stimulus and a.out):
            raise BundleError("--stimulus and --out are needed to run (or --check)")
        if (a.steps is not None and a.steps < 1) or a.copies < 1:
            raise BundleError(f"--steps and --copies must be >= 1, got {a.steps}, {a.copies}")
        m = check(a.bundle)
        stim, trials, steps = _stimulus(m, a.stimulus, a.steps)
        if a.learn:
            schedule(m, trials)  # refused before Lava starts
        spikes, learned = run(a.bundle, stim, steps, trials, learn=a.learn, copies=a.copies, m=m)
    except BundleError as e:
        print(f"load_bundle: error: {' '.join(str(e).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("load_bundle: interrupted (Lava runtime stopped)", file=sys.stderr)
        return 130
    import numpy as np

    tmp = a.out + ".tmp.npz"
    np.savez(tmp, **spikes, **{f"weights:{k}": v for k, v in learned.items()})
    os.replace(tmp, a.out)
    print(f"wrote {a.out}: {trials} trials")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
