"""``rankorder export --target loihi2``: the Loihi 2 deployment bundle.

``OUT/manifest.json``   populations -> Lava processes with quantised parameters, connectivity (weights as
                        Loihi 2 mantissas with exponents), learning rules, the network's (trained) weights,
                        and every parameter's quantisation error;
``OUT/resources.json``  neurons, synapses and synaptic memory per core against Loihi 2's limits;
``OUT/load_bundle.py``  rebuilds the process graph from manifest.json alone and runs it
                        (Loihi2HwCfg with lava-loihi, else Loihi2SimCfg fixed_pt).

No pickle is written: the manifest is plain JSON.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from rankorder.deploy.loihi2 import formats as F
from rankorder.deploy.loihi2.limits import check, resources
from rankorder.deploy.loihi2.quantise import quantise
from rankorder.errors import RankorderError
from rankorder.io import atomic_write, write_json
from rankorder.model import Network

FORMAT = "rankorder/loihi2-bundle"
VERSION = 1


def manifest(network: Network, source=None) -> dict:
    net = network
    for p in net.populations:
        if p.refractory:
            raise RankorderError(f"population {p.name!r}: refractory = {p.refractory} has no fixed-point Lava "
                                 f"process (LIFRefractory is floating_pt only in lava-nc 0.10)")
    q = quantise(net)
    pops = []
    for p in net.populations:
        qp = q.pops[p.name]
        pops.append({"name": p.name, "size": p.size, "process": "LIFReset" if p.reset_interval else "LIF",
                     "du": qp.du, "dv": qp.dv, "vth": qp.vth, "bias_mant": qp.bias.tolist(),
                     "bias_exp": qp.bias_exp.tolist(), "reset_interval": p.reset_interval,
                     "reset_offset": p.reset_offset, "voltage_scale": qp.scale})
    projs = []
    for pr in net.projections:
        qp = q.projs[pr.name]
        if np.abs(qp.weights).max(initial=0) > F.MAX_WEIGHT:
            raise RankorderError(f"projection {pr.name!r}: a weight needs more than weight_bits = {F.WEIGHT_BITS}")
        entry = {"name": pr.name, "pre": pr.pre, "post": pr.post, "connector": pr.connector, "sign": pr.sign,
                 "process": "Dense" if pr.delay == 1 else "DelayDense", "delay": pr.delay,
                 "weight_exp": qp.weight_exp, "weights": qp.weights.T.tolist(), "synapses": pr.n_synapses,
                 "weight_gain": qp.gain}
        if pr.plasticity is not None:
            s = pr.plasticity
            entry["learning"] = {"process": "LearningDense", "rule": "Loihi2FLearningRule", **qp.rule,
                                 "w_min": qp.w_lo, "w_max": qp.w_hi, "t_epoch": 1,
                                 "model": {"A_plus": s.A_plus, "A_minus": s.A_minus, "tau_plus": s.tau_plus,
                                           "tau_minus": s.tau_minus, "w_min": s.w_min, "w_max": s.w_max}}
        projs.append(entry)
    trained = source is not None and Path(source).is_dir()
    return {"format": FORMAT, "version": VERSION, "network": net.name, "dt": net.dt, "precision": "fixed_pt",
            "source": None if source is None else str(source), "trained_weights": trained,
            "inputs": [{"name": i.name, "size": i.size, "process": "RingBuffer"} for i in net.inputs],
            "populations": pops, "projections": projs,
            "readout": None if net.readout is None else {"population": net.readout.population,
                                                         "rule": net.readout.rule, "tie": net.readout.tie},
            "quantisation_errors": q.errors}


def export(network: Network, out, source=None) -> Path:
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise RankorderError(f"--out {str(out)!r} exists and is not a directory")
    report = check(network, resources(network))
    m = manifest(network, source)
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "resources.json", report)
    loader = Path(__file__).with_name("loader.py")
    atomic_write(out / "load_bundle.py", lambda tmp: shutil.copyfile(loader, tmp))
    return write_json(out / "manifest.json", m)
