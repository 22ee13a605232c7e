"""``rankorder export --target loihi2``: the Loihi 2 deployment bundle.

``OUT/manifest.json``      the graph spec of the stock Lava processes (``graph``: the same spec the ``lava``
                           backend builds in fixed point, ``rankorder/backends/lava/spec.py``), with the
                           network's (trained) weights as Loihi 2 mantissas and exponents, plastic projections
                           as ``LearningDense`` with their ``Loihi2FLearningRule``, every parameter's
                           quantisation error, and a sha256 for every other file;
``OUT/resources.json``     neurons, synapses and synaptic memory per core against Loihi 2's limits;
``OUT/load_bundle.py``     checks the bundle and runs it (``rankorder/deploy/loihi2/loader.py``, with Loihi 2's
                           number formats, ``formats.FIELDS``, written into it: ``loader_source``);
``OUT/lava_graph.py``      the graph builder (``rankorder/backends/lava/graph.py``, with ``workers.py`` written into
                           it: ``graph_source``).

No pickle is written: the manifest is plain JSON. ``rankorder check OUT`` (``checking.py``) checks a bundle with
rankorder's own code and limits.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from rankorder import strict_json
from rankorder.backends.lava import spec as lava_spec
from rankorder.deploy import standalone
from rankorder.deploy.loihi2 import loader, schema
from rankorder.deploy.loihi2.limits import check
from rankorder.deploy.loihi2.schema import FILES, FORMAT, VERSION
from rankorder.errors import RankorderError
from rankorder.fixed_point import formats
from rankorder.fixed_point.quantise import quantise
from rankorder.io import atomic_write, write_json
from rankorder.model import Network

IMPORT_LINE = "from rankorder.deploy.loihi2.schema import BundleError, check, read"
BODY_MARK = "# --- load_bundle.py holds this file from here on ---\n"
FIELDS_LINE = "\nfrom rankorder.fixed_point.formats import FIELDS\n"
STRICT_JSON_LINE = "from rankorder.strict_json import json_nesting, strict_json\n"


def loader_source() -> bytes:
    """``load_bundle.py``: the loader with the check (``schema.py`` from its marker line on) in place of its import,
    and rankorder's format table (``formats.FIELDS``) and strict JSON reader (``rankorder.strict_json``) in place
    of the check's imports of them: one file, needing no other."""
    text = Path(loader.__file__).read_text(encoding="utf-8")
    body = Path(schema.__file__).read_text(encoding="utf-8").split(BODY_MARK)
    lines = [line for line in text.splitlines(keepends=True) if line.startswith(IMPORT_LINE)]
    if len(lines) != 1 or len(body) != 2 or body[1].count(FIELDS_LINE) != 1:
        raise AssertionError("loader.py must import schema.py in one line, schema.py hold its marker and import "
                             "FIELDS once")
    table = "".join(f"    {k!r}: {tuple(v)!r},\n" for k, v in formats.FIELDS.items())
    check = body[1].replace(FIELDS_LINE, f"\nFIELDS = {{\n{table}}}\n")
    check = standalone.inline(check, STRICT_JSON_LINE, Path(strict_json.__file__))
    return text.replace(lines[0], check).encode("utf-8")


#: graph.py's import of workers.py, which lava_graph.py holds in its place
WORKERS_LINE = "from rankorder.backends.lava.workers import Workers\n"


def graph_source() -> bytes:
    """``lava_graph.py``: the graph builder (graph.py) with the code of Lava's worker handling (workers.py) in place
    of its import of it: one file, needing numpy and lava-nc only."""
    here = Path(lava_spec.__file__).parent
    text = (here / "graph.py").read_text(encoding="utf-8")
    return standalone.inline(text, WORKERS_LINE, here / "workers.py").encode("utf-8")


WRITTEN = {"load_bundle.py": loader_source, "lava_graph.py": graph_source}


def unenforced_w_max(network: Network, q) -> str | None:
    """Why a plastic projection's w_max would not hold on chip (None: every one is the mantissa's top)."""
    for pr in network.plastic_projections:
        qp = q.projs[pr.name]
        if qp.w_hi != formats.MAX_WEIGHT:
            return (f"plastic projection {pr.name!r}: w_max = {pr.plasticity.w_max:g} is {qp.w_hi} mantissa steps, "
                    f"but the stock LearningDense saturates learned weights at {formats.MAX_WEIGHT} only, so it "
                    f"would not be enforced on chip; w_max = {256 / qp.gain:g} (held at {formats.MAX_WEIGHT} "
                    f"steps) or {128 / qp.gain:g} would be")
    return None


def training_schedule(network: Network, q, training: list[dict] | None) -> dict | None:
    """The training (``rankorder.traversal.train_and_test``): one phase per class, run in class order,
    ``training[c]`` its run-time biases, population -> per-neuron bias (a traversal network's
    ``rankorder.traversal.teacher_bias``: its teach relays on, the other classes' detectors silenced, flush off);
    None without one. A traversal network (its metadata's builder) needs it."""
    if training is None:
        if dict(network.metadata).get("builder") == "traversal_network":
            raise RankorderError("loihi2 bundle: a traversal network needs its training phases, training=[its "
                                 "teacher biases per class] (rankorder.traversal.teacher_bias)")
        return None
    phases = []
    for c, biases in enumerate(training):
        bias = {}
        for name, b in biases.items():
            mant, exp = q.bias_to_lava(name, np.broadcast_to(b, (network.population(name).size,)))
            bias[name] = {"bias_mant": mant.tolist(), "bias_exp": exp.tolist()}
        phases.append({"name": f"class {c}", "bias": bias})
    return {"phases": phases, "order": list(range(len(phases)))}


def manifest(network: Network, source=None, q=None, training: list[dict] | None = None) -> dict:
    net = network
    reason = lava_spec.refusal(net, "fixed")
    if reason:
        raise RankorderError(f"loihi2 bundle: {reason}")
    q = q or quantise(net)
    reason = unenforced_w_max(net, q)
    if reason:
        raise RankorderError(f"loihi2 bundle: {reason}")
    trained = source is not None and Path(source).is_dir()
    return {"format": FORMAT, "version": VERSION, "network": net.name, "dt": net.dt,
            "source": None if source is None else str(source), "trained_weights": trained,
            "graph": lava_spec.fixed_spec(net, q),
            "voltage_scale": {n: qp.scale for n, qp in q.pops.items()},
            "weight_gain": {n: qp.gain for n, qp in q.projs.items()},
            "stdp": {pr.name: {"A_plus": pr.plasticity.A_plus, "A_minus": pr.plasticity.A_minus,
                               "tau_plus": pr.plasticity.tau_plus, "tau_minus": pr.plasticity.tau_minus,
                               "w_min": pr.plasticity.w_min, "w_max": pr.plasticity.w_max} for pr in net.plastic_projections},
            "readout": None if net.readout is None else {"population": net.readout.population,
                                                         "rule": net.readout.rule, "tie": net.readout.tie},
            "training": training_schedule(net, q, training),
            "quantisation_errors": q.errors}


def export(network: Network, out, source=None, training: list[dict] | None = None) -> Path:
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise RankorderError(f"--out {str(out)!r} exists and is not a directory")
    reason = lava_spec.refusal(network, "fixed")
    if reason:
        raise RankorderError(f"loihi2 bundle: {reason}")
    q = quantise(network)
    report = check(network, q=q)
    m = manifest(network, source, q, training)
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "resources.json", report)
    for name, source_of in WRITTEN.items():
        atomic_write(out / name, lambda tmp, data=source_of(): Path(tmp).write_bytes(data))
    m["files"] = {name: hashlib.sha256((out / name).read_bytes()).hexdigest() for name in FILES}
    written = write_json(out / "manifest.json", m)
    try:  # the bundle's own check, as load_bundle.py will run it: export never hands over a bundle it refuses
        schema.check(out)
    except schema.BundleError as e:
        raise RankorderError(f"loihi2 bundle: the bundle written fails its check: {e}") from None
    return written
