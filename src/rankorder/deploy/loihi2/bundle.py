"""``rankorder export --target loihi2``: the Loihi 2 deployment bundle.

``OUT/manifest.json``      the graph spec of the stock Lava processes (``graph``: the same spec the ``lava``
                           backend builds in fixed point, ``rankorder/backends/lava/spec.py``), with the
                           network's (trained) weights as Loihi 2 mantissas and exponents, plastic projections
                           as ``LearningDense`` with their ``Loihi2FLearningRule``, every parameter's
                           quantisation error, and a sha256 for every other file;
``OUT/resources.json``     neurons, synapses and synaptic memory per core against Loihi 2's limits;
``OUT/load_bundle.py``     checks the bundle and runs it (``rankorder/deploy/loihi2/loader.py``);
``OUT/lava_graph.py``      the graph builder (``rankorder/backends/lava/graph.py``);
``OUT/loihi2_formats.py``  Loihi 2's number formats (``formats.py``), which the loader checks against.

No pickle is written: the manifest is plain JSON.
"""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

from rankorder.backends.lava import spec as S
from rankorder.deploy.loihi2.limits import check, resources
from rankorder.deploy.loihi2.loader import FILES, FORMAT, VERSION
from rankorder.errors import RankorderError
from rankorder.fixed_point import formats
from rankorder.fixed_point.quantise import quantise
from rankorder.io import atomic_write, write_json
from rankorder.model import Network

COPIED = {"load_bundle.py": Path(__file__).with_name("loader.py"),
          "lava_graph.py": Path(S.__file__).with_name("graph.py"),
          "loihi2_formats.py": Path(formats.__file__)}


def manifest(network: Network, source=None) -> dict:
    net = network
    reason = S.refusal(net, "fixed")
    if reason:
        raise RankorderError(f"loihi2 bundle: {reason}")
    q = quantise(net)
    for name, qp in q.projs.items():
        if abs(qp.weights).max(initial=0) > formats.MAX_WEIGHT:
            raise RankorderError(f"projection {name!r}: a weight needs more than weight_bits = {formats.WEIGHT_BITS}")
    trained = source is not None and Path(source).is_dir()
    return {"format": FORMAT, "version": VERSION, "network": net.name, "dt": net.dt,
            "source": None if source is None else str(source), "trained_weights": trained,
            "graph": S.fixed_spec(net, q),
            "voltage_scale": {n: qp.scale for n, qp in q.pops.items()},
            "weight_gain": {n: qp.gain for n, qp in q.projs.items()},
            "stdp": {pr.name: {"A_plus": pr.plasticity.A_plus, "A_minus": pr.plasticity.A_minus,
                               "tau_plus": pr.plasticity.tau_plus, "tau_minus": pr.plasticity.tau_minus,
                               "w_min": pr.plasticity.w_min, "w_max": pr.plasticity.w_max} for pr in net.plastic_projections},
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
    for name, src in COPIED.items():
        atomic_write(out / name, lambda tmp, src=src: shutil.copyfile(src, tmp))
    m["files"] = {name: hashlib.sha256((out / name).read_bytes()).hexdigest() for name in FILES}
    return write_json(out / "manifest.json", m)
