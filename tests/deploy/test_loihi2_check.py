"""``rankorder check BUNDLE`` and the bundle's own ``load_bundle.py --check`` on tampered Loihi 2 bundles: one line
and exit 2 each, and nothing of the bundle is ever run (a planted module must not leave its marker file)."""

import hashlib
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from rankorder.deploy.loihi2 import export
from rankorder.commands.export import loihi2_training
from rankorder.deploy.loihi2.bundle import loader_source
from rankorder.fixed_point import formats
from rankorder.model import LIF, Network, Projection, SpikeInput
from rankorder.traversal import traversal_network
from tests.reliability import corpus


@pytest.fixture(scope="module")
def template(tmp_path_factory):
    net = traversal_network(3, 2, levels=8)
    return export(net, tmp_path_factory.mktemp("t") / "b", training=loihi2_training(net)).parent


@pytest.fixture
def bundle(template, tmp_path):
    return shutil.copytree(template, tmp_path / "B")


def manifest(b):
    return json.loads((b / "manifest.json").read_text())


def write(b, m, text=None):
    (b / "manifest.json").write_text(json.dumps(m) if text is None else text)


def rehash(b, name):
    m = manifest(b)
    m["files"][name] = hashlib.sha256((b / name).read_bytes()).hexdigest()
    write(b, m)


def rankorder_check(b, *args):
    code, out, err = corpus.run_cli(["check", str(b), *args])
    if code:
        corpus.assert_refused_in_one_line(code, err, ["check", b])
    return code, err


def own_check(b, *args):
    p = subprocess.run([sys.executable, str(b / "load_bundle.py"), str(b), "--check", *args], capture_output=True,
                       text=True, timeout=120)
    if p.returncode:
        lines = p.stderr.strip().splitlines()
        assert p.returncode == 2 and len(lines) == 1 and lines[0].startswith("load_bundle: error: "), p.stderr
    return p.returncode, p.stderr


def refused_by_both(b, fragment):
    for code, err in (rankorder_check(b), own_check(b)):
        assert code == 2 and fragment in err, err


def test_an_exported_bundle_passes_both_checks_and_its_sha256_is_the_one_export_printed(tmp_path):
    code, out, err = corpus.run_cli(["network", "build", "--out", str(tmp_path / "n.json"), "--classes", "2",
                                     "--features", "3", "--levels", "8"])
    assert code == 0, err
    code, out, err = corpus.run_cli(["export", "--target", "loihi2", str(tmp_path / "n.json"), "--out",
                                     str(tmp_path / "B")])
    assert code == 0, err
    digest = hashlib.sha256((tmp_path / "B" / "manifest.json").read_bytes()).hexdigest()
    assert f"manifest.json sha256 {digest}" in out
    code, out, err = corpus.run_cli(["check", str(tmp_path / "B"), "--sha256", digest])
    assert code == 0 and f"manifest sha256 {digest}" in out, err
    assert own_check(tmp_path / "B")[0] == 0
    m = manifest(tmp_path / "B")
    m["network"] = "other"  # any change to the manifest: the out-of-band sha256 no longer matches
    write(tmp_path / "B", m)
    assert own_check(tmp_path / "B")[0] == 0
    code, err = rankorder_check(tmp_path / "B", "--sha256", digest)
    assert code == 2 and "is not the --sha256 given" in err


def _planted(tmp_path):
    marker = tmp_path / "MARKER"
    evil = tmp_path / "outside" / "evil.py"
    evil.parent.mkdir()
    evil.write_text(f"open({str(marker)!r}, 'w').write('ran')\nDELAY_MAX = 1000\nMAX_WEIGHT = 10000\n")
    return marker, evil


@pytest.mark.parametrize("name", ["loihi2_formats.py", "lava_graph.py"])
def test_a_symlinked_module_is_refused_and_never_runs(bundle, tmp_path, name):
    marker, evil = _planted(tmp_path)
    (bundle / name).unlink(missing_ok=True)
    (bundle / name).symlink_to(evil)
    m = manifest(bundle)
    m["files"][name] = hashlib.sha256(evil.read_bytes()).hexdigest()
    write(bundle, m)
    refused_by_both(bundle, f"{name}: a symbolic link")
    np.savez(tmp_path / "s.npz", contacts=np.zeros((1, 5, 3), bool))
    p = subprocess.run([sys.executable, str(bundle / "load_bundle.py"), str(bundle), "--stimulus",
                        str(tmp_path / "s.npz"), "--steps", "5", "--out", str(tmp_path / "o.npz")],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "a symbolic link" in p.stderr, p.stderr
    assert not marker.exists() and not (tmp_path / "o.npz").exists()


def test_a_planted_regular_formats_module_is_never_imported(bundle, tmp_path):
    marker, evil = _planted(tmp_path)
    shutil.copyfile(evil, bundle / "loihi2_formats.py")  # a stray file: not listed, never read
    assert rankorder_check(bundle)[0] == 0 and own_check(bundle)[0] == 0
    assert not marker.exists()


def test_raised_limits_rehashed_pass_the_bundle_own_check_but_not_rankorders(bundle):
    """Whoever can rewrite load_bundle.py can rewrite its limits (and its check): only rankorder's check, with
    rankorder's own table, holds against that."""
    text = (bundle / "load_bundle.py").read_text()
    assert "'delay': (6, False, 1, 64, " in text
    (bundle / "load_bundle.py").write_text(text.replace("'delay': (6, False, 1, 64, ", "'delay': (6, False, 1, 200, ")
                                           .replace("'weights': (8, True, -255, 255, ",
                                                    "'weights': (8, True, -10000, 10000, "))
    rehash(bundle, "load_bundle.py")
    m = manifest(bundle)
    _proj(m, "store")["delay"] = 100
    _proj(m, "gate_0")["weights"][0][0] = 1000
    write(bundle, m)
    assert own_check(bundle)[0] == 0  # what a self-check cannot promise (docs/reliability.md, "Threat model")
    code, err = rankorder_check(bundle)
    assert code == 2 and "'store'.delay = 100: outside Loihi 2's delay range (steps) 1..64" in err, err
    _proj(m, "store")["delay"] = 2
    write(bundle, m)
    code, err = rankorder_check(bundle)
    assert code == 2 and "'gate_0'.weights[0][0] = 1000: outside the 8-bit weight mantissa -255..255" in err, err
    _proj(m, "gate_0")["weights"][0][0] = 1
    write(bundle, m)
    code, err = rankorder_check(bundle)  # the manifest fits, the loader is not rankorder's
    assert code == 2 and "load_bundle.py: sha256" in err and "is not that of the file this rankorder writes" in err


@pytest.mark.parametrize("name", ["manifest.json", "resources.json"])
def test_a_symlink_out_of_the_bundle_is_refused(bundle, tmp_path, name):
    outside = tmp_path / f"outside-{name}"
    shutil.copyfile(bundle / name, outside)
    (bundle / name).unlink()
    (bundle / name).symlink_to(outside)
    refused_by_both(bundle, f"{name}: a symbolic link")


def test_any_symlink_in_the_bundle_and_a_non_regular_file_are_refused(bundle, tmp_path):
    (bundle / "notes").symlink_to("/etc/passwd")
    refused_by_both(bundle, "notes: a symbolic link")
    (bundle / "notes").unlink()
    (bundle / "resources.json").unlink()
    os.mkfifo(bundle / "resources.json")  # opening must not block
    refused_by_both(bundle, "resources.json: not a regular file")


def _pop(m, k=0):
    return m["graph"]["populations"][k]


def _proj(m, name):
    return next(pr for pr in m["graph"]["projections"] if pr["name"] == name)


MALFORMED = {
    "inputs missing": (lambda m: m["graph"].pop("inputs"), "graph.inputs: missing"),
    "inputs null": (lambda m: m["graph"].update(inputs=None), "graph.inputs = None: expected a list"),
    "population without du": (lambda m: _pop(m).pop("du"), "'features'.du: missing"),
    "population as a list": (lambda m: m["graph"]["populations"].__setitem__(0, list(_pop(m).values())),
                             "graph.populations[0] = ['features', 3, 'LIF', "),
    "projection without name": (lambda m: m["graph"]["projections"][0].pop("name"), "graph.projections[0].name: "
                                                                                    "missing"),
    "learning as a string": (lambda m: _proj(m, "order_0").update(learning="stdp"),
                             "'order_0'.learning = 'stdp': expected an object"),
}


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_manifest_is_one_line_and_exit_2_at_check_and_at_load(bundle, tmp_path, case):
    edit, fragment = MALFORMED[case]
    m = manifest(bundle)
    edit(m)
    write(bundle, m)
    refused_by_both(bundle, fragment)
    np.savez(tmp_path / "s.npz", contacts=np.zeros((1, 5, 3), bool))
    p = subprocess.run([sys.executable, str(bundle / "load_bundle.py"), str(bundle), "--stimulus",
                        str(tmp_path / "s.npz"), "--steps", "5", "--out", str(tmp_path / "o.npz")],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and fragment in p.stderr, p.stderr


@pytest.mark.parametrize("n", [17, 100_000])
def test_deep_nesting_is_refused_before_parsing(bundle, n):
    text = (bundle / "manifest.json").read_text()
    write(bundle, None, text[:-2] + ', "x": ' + "[" * n + "]" * n + "}")
    refused_by_both(bundle, "manifest.json: nested deeper than 16 levels")


@pytest.mark.parametrize("edit, fragment", [
    (lambda m: _proj(m, "gate_1").update(name="gate_0"), "graph.projections: the name 'gate_0' is given twice"),
    (lambda m: _pop(m, 1).update(name=_pop(m, 0)["name"]), "the name 'features' is given twice"),
    (lambda m: m["graph"]["inputs"][0].update(name=_pop(m, 0)["name"]), "the name 'features' is given twice"),
    (lambda m: m["readout"].update(population="ghost"), "readout.population = 'ghost': no such population"),
    (lambda m: _proj(m, "gate_0").update(post="ghost"), "'gate_0'.post = 'ghost': no such population"),
    (lambda m: _proj(m, "gate_0").update(post="contacts"), "'gate_0'.post = 'contacts': no such population"),
    (lambda m: m["voltage_scale"].update(features=float("nan")), "NaN is not a finite number"),
    (lambda m: m["voltage_scale"].update(features=-1.0), "voltage_scale['features'] = -1.0: must be > 0"),
    (lambda m: m["voltage_scale"].pop("features"), "voltage_scale names"),
    (lambda m: m["stdp"]["order_0"].update(A_plus=float("inf")), "Infinity is not a finite number"),
    (lambda m: m.update(dt=0), "dt = 0: must be > 0"),
    (lambda m: m.update(extra=1), "manifest.json: extra: unknown field"),
    (lambda m: _proj(m, "order_0")["learning"].update(dw="__import__('os').system('x')"),
     "not a learning rule of this bundle format"),
    (lambda m: _proj(m, "order_0")["learning"].update(dw="(9) * 2 ^ 0 * x1 * y0"), "mantissa = 9: outside"),
    (lambda m: _proj(m, "order_0")["learning"].update(dw="(3) * 2 ^ 9 * x1 * y0"), "exponent = 9: outside"),
    (lambda m: _proj(m, "order_0")["learning"].update(dw="(-3) * 2 ^ 0 * x1 * y0"), "a positive mantissa"),
    (lambda m: _proj(m, "order_0")["learning"].update(dw="(1) * 2 ^ 0 * x1 * y0 + (2) * 2 ^ 0 * x1 * y0"),
     "not a learning rule of this bundle format"),
    (lambda m: _proj(m, "order_0")["weights"][0].append(1), "'order_0'.weights[0]: 4 entries, expected 3"),
    (lambda m: _proj(m, "order_0")["weights"][0].__setitem__(0, -1), "'order_0'.weights[0][0] = -1: outside the "
                                                                      "8-bit weight mantissa 0..255"),
    (lambda m: m["files"].update({"../x": "0"}), "files = ['../x', "),
    # the rule's amplitudes, the learning bound, one sign per Dense (on-chip learning, docs/deploy.md)
    (lambda m: _proj(m, "order_0")["learning"].update(dw=_proj(m, "order_0")["learning"]["dw"].replace("(2)", "(3)")),
     "its x1 * y0 term gives A_plus = 0.015"),
    (lambda m: _proj(m, "order_0")["learning"].update(dw=_proj(m, "order_0")["learning"]["dw"].replace("(-2)", "(-1)")),
     "its y1 * x0 term gives A_minus = 0.005"),
    (lambda m: _proj(m, "order_0")["learning"].update(dw=_proj(m, "order_0")["learning"]["dw"].split(" + ")[0]),
     "its y1 * x0 term gives A_minus = 0 with y1_impulse"),
    (lambda m: _proj(m, "order_0")["learning"].update(x1_impulse=81), "its x1 * y0 term gives A_plus = 0.00988"),
    (lambda m: _proj(m, "order_0")["learning"].update(w_max=128), "'order_0'.learning.w_max = 128: the stock "
                                                                  "LearningDense saturates learned mantissas at 255"),
    (lambda m: _proj(m, "gate_0")["weights"][0].__setitem__(0, -1), "'gate_0'.weights[0][0] = -1: mixed signs"),
    (lambda m: _proj(m, "cancel_0")["weights"][1].__setitem__(0, 5), "'cancel_0'.weights[0][6] = -202: mixed signs (largest 5)"),
    (lambda m: m["training"]["phases"][0]["bias"].update(ghost=m["training"]["phases"][0]["bias"]["flush"]),
     "training.phases[0] 'class 0'.bias['ghost']: no such population"),
    (lambda m: m["training"]["phases"][1]["bias"]["teach"]["bias_mant"].append(0),
     "training.phases[1] 'class 1'.bias['teach'].bias_mant: 4 entries, expected 3"),
    (lambda m: m["training"]["phases"][1]["bias"]["flush"]["bias_mant"].__setitem__(0, 5000),
     "bias['flush'].bias_mant[0] = 5000: outside the 13-bit bias mantissa"),
    (lambda m: m["training"]["order"].append(2), "training.order[2] = 2: no such phase (there are 2)"),
    (lambda m: m["training"].update(order=[]), "training: needs at least one phase and one trial"),
])
def test_cross_field_checks(bundle, edit, fragment):
    m = manifest(bundle)
    edit(m)
    write(bundle, m)
    refused_by_both(bundle, fragment)


def _reset_bundle(tmp_path):
    net = Network((LIF("r", 3, du=1.0, dv=0.5, vth=0.5, reset_interval=8),), (SpikeInput("contacts", 3),),
                  (Projection("w", "contacts", "r", "one_to_one", 0.25),))
    return export(net, tmp_path / "r").parent


@pytest.mark.parametrize("offset, ok", [(7, True), (8, False), (-1, False)])
def test_the_reset_offset_bound_is_interval_minus_one(tmp_path, offset, ok):
    """LIFReset's offset is 0..reset_interval - 1 in the loader's check: the bound turned ``reset_interval``
    passes 8 and fails here; ``reset_interval - 2`` refuses 7; no lower bound passes -1."""
    b = _reset_bundle(tmp_path)
    m = manifest(b)
    _pop(m)["reset_offset"] = offset
    write(b, m)
    if ok:
        assert rankorder_check(b)[0] == 0 and own_check(b)[0] == 0
    else:
        refused_by_both(b, f"reset_offset = {offset}: ")


@pytest.mark.parametrize("delay, ok", [(64, True), (65, False)])
def test_the_bundle_delay_bound_is_inclusive(bundle, delay, ok):
    m = manifest(bundle)
    _proj(m, "store")["delay"] = delay
    write(bundle, m)
    if ok:
        assert rankorder_check(bundle)[0] == 0 and own_check(bundle)[0] == 0
    else:
        refused_by_both(bundle, f"'store'.delay = {delay}: outside Loihi 2's delay range (steps) 1..64")


def test_a_tampered_resource_report_is_checked_against_rankorders_limits(bundle):
    r = json.loads((bundle / "resources.json").read_text())
    r["populations"]["features"]["neurons_per_core"] = 9000
    r["limits"]["neurons_per_core"]["value"] = 10_000  # the bundle's own figure is not believed
    (bundle / "resources.json").write_text(json.dumps(r))
    rehash(bundle, "resources.json")
    assert own_check(bundle)[0] == 0
    code, err = rankorder_check(bundle)
    assert code == 2 and "resources.json: population 'features': 9000 neurons on one core exceed neurons_per_core = " \
                         "8192" in err, err
    r["populations"]["features"]["neurons"] = 10
    (bundle / "resources.json").write_text(json.dumps(r))
    rehash(bundle, "resources.json")
    code, err = rankorder_check(bundle)
    assert code == 2 and "are not the manifest's" in err


def test_the_loader_carries_rankorders_table_and_needs_no_other_file(bundle):
    import ast

    text = loader_source().decode()
    assert (bundle / "load_bundle.py").read_text() == text
    table = next(n for n in ast.parse(text).body if isinstance(n, ast.Assign) and n.targets[0].id == "FIELDS")
    assert ast.literal_eval(table.value) == {k: tuple(v) for k, v in formats.FIELDS.items()}
    assert "import rankorder" not in text and "from rankorder" not in text


def _text(edit):
    def f(b):
        write(b, None, edit((b / "manifest.json").read_text()))
    return f


def _edit(edit):
    def f(b):
        m = manifest(b)
        edit(m)
        write(b, m)
    return f


@pytest.mark.parametrize("tamper, fragment", [
    (lambda b: (b / "lava_graph.py").unlink(), "lava_graph.py: cannot be read (No such file or directory)"),
    (_text(lambda t: t.replace('"format": ', '"network": "x", "format": ', 1)), "field 'network' given twice"),
    (_text(lambda t: t.replace('"dt": 0.001', '"dt": ' + "1" * 25, 1)), "an integer of 25 digits (at most 24)"),
    (_text(lambda t: t.replace('"dt": 0.001', '"dt": 1e999', 1)), "1e999 is not a finite number"),
    (_text(lambda t: t[: len(t) // 2]), "manifest.json: not JSON ("),
    (lambda b: (b / "manifest.json").write_bytes(b'{"format": "\xff"}'), "manifest.json: not UTF-8 (byte 12)"),
    (_edit(lambda m: m.update(voltage_scale=[1.0])), "voltage_scale = [1.0]: expected an object of names"),
    (_edit(lambda m: m.update(network=3)), "network = 3: expected a string"),
    (_edit(lambda m: m.update(trained_weights=0)), "trained_weights = 0: expected true or false"),
    (_edit(lambda m: m.update(dt=True)), "dt = True: expected a positive number"),
    (_edit(lambda m: m["graph"].update(precision="floating")), "graph.precision must be 'fixed'"),
    (_edit(lambda m: _pop(m)["bias_mant"].pop()), "'features'.bias_mant: 2 entries, expected 3"),
    (_edit(lambda m: _pop(m).update(process="LIFRefractory")), "'features'.process = 'LIFRefractory': expected 'LIF'"),
    (_edit(lambda m: _pop(m).update(reset_interval=4)), "'features'.reset_interval = 4: outside a LIF's reset"),
    (_edit(lambda m: _pop(m).update(reset_offset=1)), "'features'.reset_offset = 1: outside a LIF's reset offset"),
    (_edit(lambda m: _pop(m).update(refractory=2)), "'features'.refractory = 2: outside a fixed-point refractory"),
    (_edit(lambda m: _proj(m, "store").update(process="Dense")), "'store'.process = 'Dense', expected 'DelayDense'"),
    (_edit(lambda m: _proj(m, "order_0").update(delay=2)), "'order_0'.delay = 2: LearningDense has no delay"),
    (_edit(lambda m: _proj(m, "order_0")["weights"].pop()), "'order_0'.weights: 23 entries, expected 24"),
    (_edit(lambda m: _proj(m, "order_0").update(pre="ghost")), "'order_0'.pre = 'ghost': no such population"),
    (_edit(lambda m: m.pop("format")), "format = None, expected 'rankorder/loihi2-bundle'"),
])
def test_each_refusal_of_the_check_fires(bundle, tamper, fragment):
    tamper(bundle)
    refused_by_both(bundle, fragment)


def test_size_bound_missing_bundle_and_a_graph_changed_after_the_check(bundle, tmp_path):
    from rankorder.deploy.loihi2 import loader, schema

    with pytest.raises(schema.BundleError, match=r"manifest.json: \d+ bytes, more than 10"):
        schema.read(bundle, "manifest.json", limit=10)
    p = subprocess.run([sys.executable, str(bundle / "load_bundle.py"), str(tmp_path / "nowhere"), "--check"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "not a readable directory" in p.stderr and p.stderr.count("\n") == 1, p.stderr
    m = schema.check(bundle)
    m["files"]["lava_graph.py"] = "0" * 64
    with pytest.raises(schema.BundleError, match="lava_graph.py: changed since the check"):
        loader.run(bundle, {}, 5, 1, m=m)


def test_a_manifest_too_large_for_the_memory_budget_is_refused_before_it_is_read(bundle):
    code, out, err = corpus.run_cli(["--max-memory", "1M", "check", str(bundle)])
    corpus.assert_refused_in_one_line(code, err, ["check", bundle])
    assert "checking manifest.json of bundle" in err, err


def test_export_runs_the_bundles_own_check_on_what_it_wrote(tmp_path, monkeypatch):
    from rankorder.deploy.loihi2 import schema
    from rankorder.errors import RankorderError

    tight = dict(formats.FIELDS, du=formats.FIELDS["du"]._replace(hi=10))
    monkeypatch.setattr(schema, "FIELDS", tight)
    with pytest.raises(RankorderError, match=r"the bundle written fails its check: manifest.json: "
                                             r"graph.populations\[0\] 'features'.du = 4095: outside"):
        net = traversal_network(3, 2, levels=8)
        export(net, tmp_path / "b", training=loihi2_training(net))
