"""Rebuild a rankorder Loihi 2 bundle's process graph from its manifest.json alone, and run it.

Standalone: needs numpy and lava-nc, not rankorder (the bundle carries a copy
of this file as ``load_bundle.py``). Runs on ``Loihi2HwCfg`` when Intel's
lava-loihi is installed, else on ``Loihi2SimCfg(select_tag="fixed_pt")``.
Every run starts from rest in a fresh runtime, so Lava's time step 1 is the
model's step 0 (LIFReset's offset is the model's offset + 1).

    python load_bundle.py BUNDLE_DIR --stimulus STIM.npz --steps N --out SPIKES.npz

``STIM.npz`` maps input names to bool rasters (steps, size); ``SPIKES.npz``
maps every population to its bool raster (steps, size).
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import numpy as np


def hardware_available() -> bool:
    try:
        from lava.utils.loihi import is_installed

        return bool(is_installed())
    except Exception:  # noqa: BLE001 - any failure means: simulate
        return False


def _components(manifest: dict) -> list[set[str]]:
    names = [p["name"] for p in manifest["populations"]] + [i["name"] for i in manifest["inputs"]]
    parent = {n: n for n in names}

    def find(n):
        while parent[n] != n:
            parent[n] = parent[parent[n]]
            n = parent[n]
        return n

    for pr in manifest["projections"]:
        parent[find(pr["pre"])] = find(pr["post"])
    groups: dict[str, set[str]] = {}
    for p in manifest["populations"]:
        groups.setdefault(find(p["name"]), set()).add(p["name"])
    return list(groups.values())


def build(manifest: dict, stimulus: dict, steps: int, populations: set[str]):
    """Lava processes for the given populations (one connected component); returns (sinks, any process)."""
    from lava.proc.dense.process import DelayDense, Dense
    from lava.proc.io.sink import RingBuffer as Sink
    from lava.proc.io.source import RingBuffer as Source
    from lava.proc.lif.process import LIF, LIFReset

    lif, sinks, out = {}, {}, {}
    for p in manifest["populations"]:
        if p["name"] not in populations:
            continue
        kw = dict(shape=(p["size"],), du=p["du"], dv=p["dv"], vth=p["vth"], bias_mant=np.array(p["bias_mant"]),
                  bias_exp=np.array(p["bias_exp"]), name=p["name"])
        if p["process"] == "LIFReset":
            lif[p["name"]] = LIFReset(reset_interval=p["reset_interval"],
                                      reset_offset=(p["reset_offset"] + 1) % p["reset_interval"], **kw)
        else:
            lif[p["name"]] = LIF(**kw)
        sinks[p["name"]] = Sink(shape=(p["size"],), buffer=steps)
        lif[p["name"]].s_out.connect(sinks[p["name"]].a_in)
        out[p["name"]] = lif[p["name"]].s_out
    for i in manifest["inputs"]:
        if any(pr["pre"] == i["name"] and pr["post"] in populations for pr in manifest["projections"]):
            data = np.asarray(stimulus.get(i["name"], np.zeros((steps, i["size"]), bool)), dtype=int).T
            if data.shape != (i["size"], steps):
                raise ValueError(f"stimulus for input {i['name']!r} must be (steps={steps}, {i['size']}), "
                                 f"got {data.T.shape}")
            out[i["name"]] = Source(data=data).s_out
    for pr in manifest["projections"]:
        if pr["post"] not in populations:
            continue
        w = np.array(pr["weights"], dtype=np.int32)  # (post, pre)
        kw = dict(weights=w, weight_exp=pr["weight_exp"], num_weight_bits=8, name=pr["name"])
        if pr["delay"] == 1:
            c = Dense(**kw)
        else:
            c = DelayDense(delays=pr["delay"] - 1, max_delay=pr["delay"] - 1, **kw)
        out[pr["pre"]].connect(c.s_in)
        c.a_out.connect(lif[pr["post"]].a_in)
    return sinks, next(iter(lif.values()))


def run(bundle: str | os.PathLike, stimulus: dict, steps: int, simulate: bool = False) -> dict[str, np.ndarray]:
    from lava.magma.core.run_conditions import RunSteps

    manifest = json.loads((Path(bundle) / "manifest.json").read_text())
    if not simulate and hardware_available():
        from lava.magma.core.run_configs import Loihi2HwCfg

        cfg = Loihi2HwCfg()
    else:
        from lava.magma.core.run_configs import Loihi2SimCfg

        cfg = Loihi2SimCfg(select_tag="fixed_pt")
    spikes = {}
    for group in _components(manifest):
        sinks, proc = build(manifest, stimulus, steps, group)
        proc.run(condition=RunSteps(num_steps=steps), run_cfg=cfg)
        try:
            for name, sink in sinks.items():
                spikes[name] = np.asarray(sink.data.get()).T != 0
        finally:
            proc.stop()
    return spikes


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("bundle")
    ap.add_argument("--stimulus", required=True, help="npz: input name -> bool raster (steps, size)")
    ap.add_argument("--steps", type=int, required=True)
    ap.add_argument("--out", required=True, help="npz to write: population -> bool raster (steps, size)")
    ap.add_argument("--simulate", action="store_true", help="use Loihi2SimCfg even when lava-loihi is installed")
    a = ap.parse_args(argv)
    stim = dict(np.load(a.stimulus))
    spikes = run(a.bundle, stim, a.steps, simulate=a.simulate)
    tmp = a.out + ".tmp.npz"
    np.savez(tmp, **spikes)
    os.replace(tmp, a.out)
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
