"""``rankorder export --target spinnaker``: a standalone sPyNNaker bundle, mapped on a virtual board.

Writes to OUT/:

- ``run_spinnaker.py`` (``pyNN.spiNNaker``, or ``pyNN.nest`` with ``--simulator nest``) and
  ``data/network.json`` (IF_curr_exp parameters and from-list connections, translated by the PyNN
  backend's one table, rankorder.backends.pynn.translation, checked against sPyNNaker's ranges,
  limits.SPYNNAKER_RANGES; a ``.tail`` twin ends each one-step synaptic pulse, pulse_tail),
  ``data/stimulus.json`` (example trials: for a traversal network, the example trials passed
  in; and the NumPy reference's decisions on them);
- ``mapping.json`` and ``mapping.md``: sPyNNaker's own mapping of the network on a
  virtual SpiNNaker 1 board (placements, routing tables, per-core SDRAM), run
  in a subprocess whose HOME is a temporary directory holding the config
  (never the user's), plus the raw reports under ``reports/``;
- ``spinnaker2.json``: a per-PE resource estimate for SpiNNaker 2 (its software
  stack imports the NIR graph: ``rankorder export --target nir``).
"""

from __future__ import annotations

import importlib.util
import os
import pprint
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from rankorder import io, strict_json
from rankorder.backends.pynn import translation
from rankorder.deploy import standalone
from rankorder.deploy.spinnaker import limits, reports, schema
from rankorder.deploy.spinnaker.alpha_bound import alpha_bounds
from rankorder.deploy.spinnaker.packing import spinnaker2_estimate
from rankorder.deploy.spinnaker.voltage_scale import voltage_scales
from rankorder.errors import BackendUnavailable, RankorderError
from rankorder.model import Network, SpikeInput
from rankorder.model.stimulus import default_raster

SCRIPT = "run_spinnaker.py"
T0 = 2  # an input spike at step k is emitted at (k + T0) dt, as in the PyNN backend
CONFIG = """[Machine]
virtual_board = True
version = 5

[Mode]
mode = Debug

[Reports]
write_network_graph = False
"""


#: suffix of the projection that ends a one-step synaptic pulse (see pulse_tail)
TAIL = ".tail"


def pulse_tail(pop, cell: translation.Cell, dt: float) -> float:
    """The fraction of a synaptic current left one step after a spike arrives on ``pop``, where the reference's
    current lasts one step only (``du = 1``, or a swapped population's pulse); 0 where it is meant to decay.

    The ``spinnaker`` profile's fast synapse (``tau_syn = dt/2``) keeps exp(-2) ~ 0.14 of it per step, which an
    integrating population adds up (1 / (1 - exp(-2)) ~ 1.16 times every weight). Each such projection gets a
    twin on the other receptor, one step later, weighing ``-tail`` times as much: it takes that current back
    exactly (iaf_psc_exp's and sPyNNaker's exponential synapses both add a weight to the decayed current), so the
    current is a pulse of one step as in the reference, with sPyNNaker's own synapse types.
    """
    if not (cell.swapped or pop.du >= 1.0):
        return 0.0
    return float(np.exp(-dt / cell.tau_syn))


def network_data(net: Network, scale_voltages: bool = True) -> dict:
    """The network as IF_curr_exp populations and from-list projections (frozen weights).

    ``scale_voltages``: each population on the least power-of-two voltage scale that keeps sPyNNaker's
    alpha = I tau_m / cm within s16.15 (voltage_scale.py, translation.V_SCALE); False: every scale 1.
    """
    dt = net.dt * 1e3
    data = _data(net, {p.name: translation.cell(p, dt, "spinnaker") for p in net.populations})
    if scale_voltages:
        scales = voltage_scales(data)
        if any(s != 1.0 for s in scales.values()):
            data = _data(net, {p.name: translation.cell(p, dt, "spinnaker", scales[p.name]) for p in net.populations})
    return data


def _data(net: Network, cells: dict[str, translation.Cell]) -> dict:
    dt = net.dt * 1e3
    pops = []
    for p in net.populations:
        params = cells[p.name].params(p.bias)
        pops.append({"name": p.name, "size": p.size, "v_scale": cells[p.name].v_scale,
                     "params": {k: (np.asarray(v).tolist() if np.ndim(v) else float(v)) for k, v in params.items()}})
    projs = []
    for pr in net.projections:
        ii, jj, w = pr.synapses()
        sign = 1.0 if pr.sign == "excitatory" else -1.0
        w = sign * w * cells[pr.post].w_scale
        conns = np.column_stack([ii, jj, w, np.full(ii.size, pr.delay * dt)])
        d = {"name": pr.name, "pre": pr.pre, "post": pr.post, "receptor": "excitatory" if sign > 0 else "inhibitory",
             "nA_per_weight": cells[pr.post].w_scale,
             "connections": [[int(a), int(b), float(c), float(e)] for a, b, c, e in conns]}
        if pr.plasticity is not None:
            s = pr.plasticity
            d["frozen_stdp"] = {"A_plus": s.A_plus, "A_minus": s.A_minus, "tau_plus": s.tau_plus,
                                "tau_minus": s.tau_minus, "w_min": s.w_min, "w_max": s.w_max}
        projs.append(d)
        tail = pulse_tail(net.population(pr.post), cells[pr.post], dt)
        if tail and ii.size:
            projs.append({"name": f"{pr.name}{TAIL}", "pre": pr.pre, "post": pr.post, "tail_of": pr.name,
                          "receptor": "inhibitory" if sign > 0 else "excitatory",
                          "nA_per_weight": cells[pr.post].w_scale,
                          "connections": [[int(a), int(b), -tail * float(c), float(e) + dt] for a, b, c, e in conns]})
    out = {"format": "rankorder-spinnaker", "name": net.name, "dt_ms": dt, "t0": T0,
           "profile": translation.PROFILES["spinnaker"], "populations": pops,
           "inputs": [{"name": i.name, "size": i.size} for i in net.inputs], "projections": projs,
           "resets": [{"population": p.name, "interval": p.reset_interval, "offset": p.reset_offset}
                      for p in net.populations if p.reset_interval],
           "readout": None,
           "limits": schema.limits_block(limits.SPYNNAKER_RANGES)}
    if net.readout is not None:
        out["readout"] = {"population": net.readout.population, "rule": net.readout.rule, "tie": net.readout.tie}
    return out


def example_stimulus(net: Network, examples: tuple | None = None) -> dict:
    """Example trials and the reference's decisions on them.

    ``examples`` = (stimulus, steps, labels): the trials' input rasters, input -> (N, steps, size) bool, and one
    label per trial (for a traversal network, which needs them: ``rankorder.traversal.test_stimulus`` of
    ``rankorder.synthetic.example_traversals``, the paper's objects, noise-free and noisy). Without
    them, the inputs' own spikes. ``reference_decisions``: the NumPy reference's decisions (a network with a
    readout).
    """
    dt = net.dt * 1e3
    if examples is not None:
        stim, steps, labels = _example_trials(net, examples)
    elif dict(net.metadata).get("builder") == "traversal_network":
        raise RankorderError("spinnaker export: a traversal network needs example trials, examples=(stimulus, "
                             "steps, labels) (rankorder.traversal.test_stimulus of "
                             "rankorder.synthetic.example_traversals)")
    else:
        steps = 1
        for i in net.inputs:
            if isinstance(i, SpikeInput) and i.spike_times:
                steps = max(steps, max((net.step_of(t) for r in i.spike_times for t in r), default=0) + 1)
        steps += max((pr.delay for pr in net.projections), default=1) + 10
        stim = {i.name: default_raster(i, net.dt, steps, 1) for i in net.inputs}
        labels = ["inputs' own spike times"]
    trials = []
    for b, label in enumerate(labels):
        times = {}
        for name, r in stim.items():
            times[name] = [((np.nonzero(r[b, :, n])[0] + T0) * dt).tolist() for n in range(r.shape[2])]
        trials.append({"label": label, "spike_times": times})
    out = {"steps": int(steps), "trials": trials}
    if net.readout is not None:
        from rankorder.backends.numpy import BACKEND as REFERENCE

        out["reference_decisions"] = REFERENCE.compile(net).run(steps, stim).decisions().tolist()
    return out


def _example_trials(net: Network, examples: tuple) -> tuple[dict, int, list]:
    """``examples`` checked against the network's inputs: (stimulus, steps, labels), one line naming what is off."""
    try:
        stim, steps, labels = examples
    except (TypeError, ValueError):
        raise RankorderError("spinnaker export: examples must be (stimulus, steps, labels)") from None
    steps, labels, sizes = int(steps), list(labels), {i.name: i.size for i in net.inputs}
    stim = {name: np.asarray(r, dtype=bool) for name, r in dict(stim).items()}
    for name, r in stim.items():
        if name not in sizes:
            raise RankorderError(f"spinnaker export: example stimulus {name!r} is not an input of the network "
                                 f"(inputs: {', '.join(sizes)})")
        if r.shape != (len(labels), steps, sizes[name]):
            raise RankorderError(f"spinnaker export: example stimulus {name!r} has shape {r.shape}, the network "
                                 f"needs ({len(labels)} trials, {steps} steps, {sizes[name]} neurons)")
    return stim, steps, labels


#: the line of script.py that the export replaces by the limits and the schema's code
SCHEMA_MARK = "#@SCHEMA@\n"
#: schema.py's imports of its schema language (conform.py) and of the strict JSON reader, whose code the script
#: holds in their place
CONFORM_LINE = "from rankorder.deploy.spinnaker.conform import DataError, conform, show\n"
STRICT_JSON_LINE = "from rankorder.strict_json import RANKORDER_WORDS, json_nesting, strict_json\n"


def script_text() -> str:
    """The bundle's run_spinnaker.py: script.py with, at its mark, ``LIMITS`` (sPyNNaker's ranges,
    limits.SPYNNAKER_RANGES) and the code of schema.py (all but its docstring, with conform.py's and
    rankorder.strict_json's code in place of its imports of them), so the script checks its data with the same
    schema as rankorder's check_bundle, and stands alone."""
    here = Path(__file__).parent
    text = (here / "script.py").read_text(encoding="utf-8")
    code = standalone.code_of(here / "schema.py")
    code = standalone.inline(code, CONFORM_LINE, here / "conform.py")
    code = standalone.inline(code, STRICT_JSON_LINE, Path(strict_json.__file__))
    if text.count(SCHEMA_MARK) != 1:
        raise AssertionError(f"script.py must hold the line {SCHEMA_MARK.strip()!r} once")
    block = (f"# ---- written by rankorder's export: sPyNNaker's ranges (rankorder/deploy/spinnaker/limits.py) ----\n"
             f"LIMITS = {pprint.pformat(limits.SPYNNAKER_RANGES, sort_dicts=False, width=110)}\n\n"
             f"# ---- and the data files' schema (rankorder/deploy/spinnaker/schema.py) ----\n{code}\n")
    return text.replace(SCHEMA_MARK, block)


def write_bundle(net: Network, out: Path, examples: tuple | None = None) -> dict:
    """Write the script and data/; refuses (by name and value) anything outside sPyNNaker's ranges. Returns the
    weight resolution per post population and receptor and the current / alpha bounds (alpha_bound.alpha_bounds)."""
    data = network_data(net)
    resolution = limits.check_spynnaker_ranges(data)
    stimulus = example_stimulus(net, examples)  # refused before anything is written
    io.write_json(out / "data" / "network.json", data)
    io.write_json(out / "data" / "stimulus.json", stimulus)
    io.write_text(out / SCRIPT, script_text())
    return {"weight_resolution_nA_at_most": resolution, "alpha_bounds": alpha_bounds(data)}


def map_on_virtual_board(out: Path, timeout: float = 600.0) -> Path:
    """Run the bundle's script with --map-only under sPyNNaker in a temporary HOME; returns the run's report dir."""
    if importlib.util.find_spec("spynnaker") is None:
        raise BackendUnavailable("the spinnaker export maps with sPyNNaker: pip install spynnaker")
    out = Path(out).resolve()
    tmp = Path(tempfile.mkdtemp(prefix="rankorder-spinnaker-"))
    home = tmp / "home"
    home.mkdir()
    (home / ".spynnaker.cfg").write_text(CONFIG)
    work = tmp / "work"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONSTARTUP",)}
    env.update(HOME=str(home), MPLCONFIGDIR=str(home / "mpl"), XDG_CONFIG_HOME=str(home / ".config"),
               XDG_CACHE_HOME=str(home / ".cache"))
    try:
        p = subprocess.run([sys.executable, str(out / SCRIPT), "--map-only"], cwd=work, env=env, capture_output=True,
                           text=True, timeout=timeout)
        io.write_text(out / "reports" / "spynnaker.log", p.stdout + p.stderr)
        if p.returncode != 0:
            tail = (p.stderr or p.stdout).strip().splitlines()[-1:] or ["(no output)"]
            raise RankorderError(f"sPyNNaker could not map the network on a virtual board: {tail[0]} "
                                 f"(log: {out / 'reports' / 'spynnaker.log'})")
        runs = sorted(work.glob("reports/*/run_1"))
        if not runs:
            raise RankorderError(f"sPyNNaker mapped the network but wrote no reports (log: {out / 'reports'})")
        dest = out / "reports" / "run_1"
        if dest.exists():
            shutil.rmtree(dest)
        shutil.copytree(runs[-1], dest, ignore=shutil.ignore_patterns("data_spec_text_files", "*.sqlite3"))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return dest


def export(network: Network, out: str | Path, source=None, map_board: bool = True, examples: tuple | None = None) -> Path:
    out = Path(out)
    estimate = spinnaker2_estimate(network)  # raises if a single neuron cannot fit one PE
    checked = write_bundle(network, out, examples)
    io.write_json(out / "spinnaker2.json", estimate)
    summary = {"network": network.name, "source": str(source) if source is not None else None,
               "script": SCRIPT, "spinnaker2": estimate["total"], "ranges": limits.SPYNNAKER_RANGES, **checked,
               "resets": "sPyNNaker set_state(v=0) between runs (pyNN.nest: initialize(v=0))"}
    if map_board:
        rep = map_on_virtual_board(out)
        summary["spinnaker1_virtual_board"] = reports.summarise(rep, network)
    io.write_json(out / "mapping.json", summary)
    io.write_text(out / "mapping.md", reports.markdown(summary, estimate))
    return out / "mapping.json"
