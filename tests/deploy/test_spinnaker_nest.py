"""The exported sPyNNaker script, unchanged, on pyNN.nest: its decisions against the reference's on a trained network.

The virtual board returns no spikes, so NEST is what checks what the script does (docs/deploy.md). The bundle
is made as a user makes it: `rankorder experiment traversal --backend numpy`, then `rankorder export --target
spinnaker RUN` (which also maps it on sPyNNaker's virtual board when sPyNNaker is installed).
"""

import importlib.util
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pyNN.nest")

import rankorder  # noqa: E402
from rankorder.deploy import spinnaker  # noqa: E402
from rankorder import synthetic  # noqa: E402
from rankorder.backends.pynn.declared import TOLERANCES as PYNN_TOLERANCES  # noqa: E402

ENV = {**os.environ, "PYTHONPATH": str(Path(rankorder.__file__).parents[1])}


def _rankorder(*args):
    p = subprocess.run([sys.executable, "-m", "rankorder", *args], capture_output=True, text=True, env=ENV,
                       timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]


def _script(bundle, *args):
    return subprocess.run([sys.executable, str(bundle / spinnaker.SCRIPT), *args], capture_output=True, text=True,
                          cwd=bundle, timeout=600)


@pytest.fixture(scope="module")
def bundle(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("spin")
    _rankorder("experiment", "traversal", "--backend", "numpy", "--train", "20", "--trials", "5", "--out",
               str(tmp / "R"), "--no-progress")
    _rankorder("export", "--target", "spinnaker", str(tmp / "R" / "traversal"), "--out", str(tmp / "S"))
    return tmp / "S"


def test_script_on_nest_agrees_with_the_reference(bundle):
    if importlib.util.find_spec("spynnaker") is not None:  # the export mapped it on the virtual board too
        assert json.loads((bundle / "mapping.json").read_text())["spinnaker1_virtual_board"]["application_cores"] > 0
    stim = json.loads((bundle / "data" / "stimulus.json").read_text())
    assert len(stim["trials"]) == 2 + 2 * synthetic.NOISY_TRIALS
    p = _script(bundle, "--simulator", "nest")
    assert p.returncode == 0, p.stderr[-2000:]
    res = json.loads((bundle / "results-nest.json").read_text())
    assert res["simulator"] == "nest" and res["reference_decisions"] == stim["reference_decisions"]
    assert set(res["reference_decisions"]) == {0, 1}  # both classes decided: agreement is not vacuous
    same = np.mean(np.array(res["decisions"]) == np.array(res["reference_decisions"]))
    assert res["agreement"] == pytest.approx(same)
    assert res["agreement"] >= PYNN_TOLERANCES["decisions"]


@pytest.mark.slow
def test_pulse_tails_are_what_makes_it_agree(bundle, tmp_path):
    """Without the projections that end each one-step synaptic pulse, the same script disagrees: they do the work."""
    copy = tmp_path / "S"
    shutil.copytree(bundle, copy)
    f = copy / "data" / "network.json"
    data = json.loads(f.read_text())
    tails = [p for p in data["projections"] if "tail_of" in p]
    assert {p["post"] for p in tails} >= {"detect_0", "detect_1", "accumulator"}
    data["projections"] = [p for p in data["projections"] if "tail_of" not in p]
    f.write_text(json.dumps(data))
    assert _script(copy, "--simulator", "nest").returncode == 0
    assert json.loads((copy / "results-nest.json").read_text())["agreement"] < PYNN_TOLERANCES["decisions"]
