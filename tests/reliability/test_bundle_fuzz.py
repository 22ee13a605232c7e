"""The fuzz corpus for Loihi 2 bundles: mutated manifests never give a traceback, at ``rankorder check`` nor at the
bundle's own check (``load_bundle.py``'s ``check``, from the file export writes).

A few dozen examples in ``make test``; the ``slow`` variant, under ``make test-all``, runs 1,000.
"""

import json
import shutil
import tempfile
import types
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rankorder.deploy.loihi2 import export
from rankorder.deploy.loihi2.bundle import loader_source
from rankorder.model import LIF, Network, Projection, SpikeInput
from rankorder.plasticity import STDP
from tests.reliability import corpus

FAST = settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck))
LONG = settings(max_examples=1000, deadline=None, suppress_health_check=list(HealthCheck))


def _network():
    """Every kind of entry a manifest holds, small: a LIFReset, a delayed projection, a plastic one, a readout."""
    import numpy as np

    from rankorder.model import Readout

    return Network((LIF("r", 2, du=1.0, dv=0.5, vth=0.5, reset_interval=8, reset_offset=3),
                    LIF("d", 2, du=1.0, dv=0.0, vth=1.0)), (SpikeInput("contacts", 2),),
                   (Projection("w", "contacts", "r", "one_to_one", 0.25, delay=3),
                    Projection("p", "r", "d", "all_to_all", np.full((2, 2), 0.2),
                               plasticity=STDP(A_plus=0.01, A_minus=0.012, tau_plus=0.02, tau_minus=0.02, w_min=0.0,
                                               w_max=0.5))),
                   readout=Readout("d"))


DIR = Path(tempfile.mkdtemp(prefix="rankorder-bundle-fuzz-"))
TEMPLATE = export(_network(), DIR / "template").parent
BASE = json.loads((TEMPLATE / "manifest.json").read_text())
PATHS = [p for p in corpus._paths(BASE) if p]
OWN = types.ModuleType("load_bundle")
exec(compile(loader_source(), "load_bundle.py", "exec"), OWN.__dict__)

SCALAR = st.sampled_from([0, 7, "x", None, True, 1.5])


@st.composite
def manifests(draw) -> str:
    doc = json.loads(json.dumps(BASE))
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(PATHS))
        try:
            parent = corpus._get(doc, path[:-1])
        except (KeyError, IndexError, TypeError):
            continue
        key = path[-1]
        op = draw(st.sampled_from(["replace", "replace", "delete", "unknown", "wrap", "scalar"]))
        if isinstance(parent, dict) and key in parent:
            if op == "delete":
                del parent[key]
            elif op == "unknown":
                parent[key + "s"] = draw(corpus.junk)
            else:
                parent[key] = [parent[key]] if op == "wrap" else draw(SCALAR if op == "scalar" else corpus.junk)
        elif isinstance(parent, list) and isinstance(key, int) and key < len(parent):
            if op == "delete":
                del parent[key]
            else:
                parent[key] = [parent[key]] if op == "wrap" else draw(SCALAR if op == "scalar" else corpus.junk)
    text = json.dumps(doc)
    edit = draw(st.sampled_from(["none"] * 6 + ["truncate", "bigint", "deep", "garble", "nan"]))
    if edit == "truncate":
        text = text[:draw(st.integers(0, len(text)))]
    elif edit == "bigint":
        text = text.replace('"size": 2', '"size": ' + "9" * draw(st.sampled_from([25, 400, 5000])), 1)
    elif edit == "deep":
        n = draw(st.sampled_from([15, 17, 5000, 100_000]))
        text = text[:-1] + ', "x": ' + "[" * n + "]" * n + "}"
    elif edit == "garble":
        at = draw(st.integers(0, len(text)))
        text = text[:at] + draw(st.text(max_size=4)) + text[at:]
    elif edit == "nan":
        text = text.replace('"dt": 0.001', '"dt": ' + draw(st.sampled_from(["NaN", "Infinity", "-Infinity", "1e999"])))
    return text


def _outcome(text: str) -> None:
    with tempfile.TemporaryDirectory() as d:
        b = Path(shutil.copytree(TEMPLATE, Path(d) / "B"))
        (b / "manifest.json").write_text(text)
        code, out, err = corpus.run_cli(["check", str(b)])
        if code:
            corpus.assert_refused_in_one_line(code, err, ["check", text[:200]])
        try:
            OWN.check(b)
        except OWN.BundleError:
            assert code == 2, "the bundle's check refused what rankorder's passed"
        else:
            assert code == 0, f"the bundle's check passed what rankorder's refused: {err}"


def test_the_template_passes():
    assert BASE["dt"] == 0.001 and '"size": 2' in json.dumps(BASE)
    _outcome(json.dumps(BASE))


@FAST
@given(manifests())
def test_malformed_manifests(text):
    _outcome(text)


@pytest.mark.slow
@LONG
@given(st.one_of(manifests(), st.text(max_size=300)))
def test_malformed_manifests_long(text):
    _outcome(text)
