"""The SpiNNaker bundle's script on malformed data: every edit of data/*.json refused in one line naming the file,
the field and the value (exit 2, before anything is built), its cost refused past the budget, its results never
written outside the bundle or the working directory; and check_bundle, which applies the same schema from
rankorder's side."""

import json
import os
import shutil
import subprocess
import sys
import time

import pytest

from rankorder.deploy import spinnaker
from rankorder.deploy.spinnaker import schema
from rankorder.deploy.spinnaker.checking import check_bundle
from rankorder.errors import RankorderError
from rankorder.commands.export import spinnaker_examples
from rankorder.model import LIF, Network, Projection, Readout, SpikeInput
from rankorder.traversal import traversal_network


def _small_network():
    """Two populations (one with scheduled resets), a readout, and an input with spikes: every kind of field."""
    return Network((LIF("p", 3, du=1.0, dv=1.0, vth=0.5, reset_interval=10, reset_offset=2),
                    LIF("out", 2, du=1.0, dv=0.0, vth=1.0)),
                   (SpikeInput("in", 2, ((0.001, 0.004), (0.002,))),),
                   (Projection("w", "in", "p", "all_to_all", 0.6), Projection("v", "p", "out", "all_to_all", 0.4)),
                   readout=Readout("out"))


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    out = tmp_path_factory.mktemp("small") / "S"
    spinnaker.write_bundle(_small_network(), out)
    return out


@pytest.fixture
def bundle(small, tmp_path):
    """A fresh copy of the small bundle to edit."""
    out = tmp_path / "S"
    shutil.copytree(small, out)
    return out


def _env(tmp_path):
    """No user config anywhere: a sPyNNaker that got so far would write to this HOME, not the user's."""
    home = tmp_path / "home"
    home.mkdir(exist_ok=True)
    return {**os.environ, "HOME": str(home), "XDG_CONFIG_HOME": str(home / ".config"), "PYNEST_QUIET": "1"}


def _script(bundle, *args, cwd=None, env=None, timeout=600):
    return subprocess.run([sys.executable, str(bundle / spinnaker.SCRIPT), *args], capture_output=True, text=True,
                          cwd=cwd or bundle, env=env or _env(bundle.parent), timeout=timeout)


def _edit(bundle, name, change):
    f = bundle / "data" / f"{name}.json"
    data = json.loads(f.read_text())
    change(data)
    f.write_text(json.dumps(data))


def _set(path, value):
    def change(d):
        for k in path[:-1]:
            d = d[k]
        d[path[-1]] = value
    return change


def _drop(path):
    def change(d):
        for k in path[:-1]:
            d = d[k]
        del d[path[-1]]
    return change


def _append(path, value):
    def change(d):
        for k in path:
            d = d[k]
        d.append(value)
    return change


def _both(*changes):
    def change(d):
        for c in changes:
            c(d)
    return change


NET, STIM = "data/network.json", "data/stimulus.json"
W0 = ("projections", 0, "connections", 0)

#: (file, edit, what the one line says after "run_spinnaker: error: "): the 13 edits that gave a traceback (the
#: pre index of 999 under both simulators) and the 2 that ran silently
CASES = {
    "weight as a string": ("network", _set(W0 + (2,), "0.5"),
                           f"{NET}: projections[0].connections[0][2] (weight nA) = '0.5': must be a number"),
    "size as a string": ("network", _set(("populations", 0, "size"), "3"),
                         f"{NET}: populations[0].size = '3': must be an integer"),
    "parameter as a string": ("network", _set(("populations", 0, "params", "tau_m"), "20"),
                              f"{NET}: populations[0].params.tau_m = '20': must be a number or a list of numbers"),
    "limits missing": ("network", _drop(("limits",)), f"{NET}: missing field 'limits'"),
    "params missing": ("network", _drop(("populations", 1, "params")),
                       f"{NET}: populations[1]: missing field 'params'"),
    "reset on a ghost": ("network", _set(("resets", 0, "population"), "ghost"),
                         f"{NET}: resets[0].population = 'ghost': no such population (known: 'p', 'out')"),
    "ghost readout": ("network", _set(("readout", "population"), "ghost"),
                      f"{NET}: readout.population = 'ghost': no such population (known: 'p', 'out')"),
    "dt_ms 0": ("network", _set(("dt_ms",), 0), f"{NET}: dt_ms = 0: must be a finite number in [0.001, 100]"),
    "connection of 3 fields": ("network", _set(W0, [0, 0, 0.5]),
                               f"{NET}: projections[0].connections[0] = [0, 0, 0.5]: must be a list of 4 (pre, post, "
                               f"weight nA, delay ms), got 3 items"),
    "reset interval 0": ("network", _set(("resets", 0, "interval"), 0),
                         f"{NET}: resets[0].interval = 0: must be an integer in 1..1000000000"),
    "stimulus of the wrong shape": ("stimulus", _append(("trials", 0, "spike_times", "in"), [5.0]),
                                    f"{STIM}: trials[0].spike_times.in: 3 spike trains for input 'in' of 2 neurons"),
    "pre index 999": ("network", _set(W0 + (0,), 999),
                      f"{NET}: projections[0].connections[0][0] (pre) = 999: outside 0..1 (projection 'w': 'in' has "
                      f"2 neurons)"),
    "post index -1": ("network", _set(W0 + (1,), -1),
                      f"{NET}: projections[0].connections[0][1] (post) = -1: must be an integer in 0..196608"),
    "raised limits and weight 1e20": (
        "network", _both(_set(("limits", "max_abs_weight_nA"), 1e30), _set(W0 + (2,), 1e20)),
        f"{NET}: projections[0].connections[0][2] (weight nA) = 1e+20: must be a finite number in (-65536, 65536)"),
}
NESTING = ("network", "stimulus")


def _one_line(p):
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1 and "Traceback" not in p.stderr, p.stderr[-2000:]
    assert lines[0].startswith("run_spinnaker: error: ")
    return lines[0][len("run_spinnaker: error: "):]


@pytest.mark.parametrize("mode", [("--simulator", "nest", "--trial", "0"), ("--map-only",)])
@pytest.mark.parametrize("case", list(CASES))
def test_each_malformed_file_is_one_line(bundle, case, mode):
    name, change, said = CASES[case]
    _edit(bundle, name, change)
    assert _one_line(_script(bundle, *mode)) == said
    assert not list(bundle.glob("results*"))


@pytest.mark.parametrize("mode", [("--simulator", "nest"), ("--map-only",)])
@pytest.mark.parametrize("name", NESTING)
def test_100000_levels_of_nesting_are_one_line(bundle, name, mode):
    (bundle / "data" / f"{name}.json").write_text("[" * 100_000 + "]" * 100_000)
    assert _one_line(_script(bundle, *mode)) == f"data/{name}.json: nested 100000 levels deep, at most 8"


@pytest.mark.parametrize("case", list(CASES))
def test_check_bundle_says_what_the_script_says(bundle, case):
    """One schema: rankorder's check_bundle refuses each case with the script's own words."""
    name, change, said = CASES[case]
    _edit(bundle, name, change)
    with pytest.raises(RankorderError) as e:
        check_bundle(bundle)
    assert str(e.value) == f"spinnaker bundle {str(bundle)!r}: {said}"


def test_the_limits_block_is_checked_against_the_scripts_own(bundle):
    _edit(bundle, "network", _set(("limits", "max_abs_weight_nA"), 1e30))
    assert _one_line(_script(bundle, "--map-only")) == (
        f"{NET}: limits.max_abs_weight_nA = 1e+30, but the script's own limit is 65536.0 (the limits block is "
        f"informative: sPyNNaker's ranges are the script's constants)")


def test_the_scripts_limits_are_spynnakers_ranges(small):
    from rankorder.deploy.spinnaker import limits

    text = (small / spinnaker.SCRIPT).read_text()
    assert text == spinnaker.script_text() and "#@SCHEMA@" not in text
    scope = {}
    exec(compile(text.split("# ---- and the data files' schema")[0].split("# ---- written by")[1].split("\n", 1)[1],
                 "limits", "exec"), scope)
    assert scope["LIMITS"] == limits.SPYNNAKER_RANGES


@pytest.mark.parametrize("edit, said", [
    (_set(("steps",), 10**9), "data/stimulus.json: steps = 1000000000: the run would be 1000000003 steps x 7 neurons x "
                              "1 trial(s) = 7e+09 neuron-steps, and about 80 GB of memory; past the budget of 100000 "
                              "steps a trial (--max-steps raises it)"),
])
def test_a_billion_steps_are_refused_at_once_with_the_estimate(bundle, edit, said):
    _edit(bundle, "stimulus", edit)
    t = time.perf_counter()
    assert _one_line(_script(bundle, "--simulator", "nest", "--trial", "0")) == said
    assert time.perf_counter() - t < 5
    raised = _one_line(_script(bundle, "--simulator", "nest", "--max-steps", str(10**10)))
    assert raised.endswith("past the memory budget of 4.29 GB") and "80 GB of memory" in raised


def test_the_step_budget_is_inclusive(small):
    net, stim, size = schema.load(str(small), spinnaker.limits.SPYNNAKER_RANGES)
    cost = schema.estimate(net, stim, 1, size)
    schema.check_cost(cost, stim["steps"])  # exactly at the budget: runs
    with pytest.raises(schema.DataError, match=f"past the budget of {stim['steps'] - 1} steps"):
        schema.check_cost(cost, stim["steps"] - 1)
    assert cost["neuron_steps"] == 7 * (stim["steps"] + 3) and cost["synapses"] == 2 * 3 * 2 + 3 * 2 * 2


def test_max_steps_must_be_positive(small):
    p = _script(small, "--max-steps", "0")
    assert p.returncode == 2 and "--max-steps: must be a positive integer, got '0'" in p.stderr


def test_a_results_symlink_outside_the_bundle_is_refused_and_its_target_kept(bundle, tmp_path):
    target = tmp_path / "elsewhere.json"
    target.write_text("keep")
    (bundle / "results-nest.json").symlink_to(target)
    said = _one_line(_script(bundle, "--simulator", "nest"))
    assert said.startswith(f"--out {str(bundle / 'results-nest.json')!r} is a symlink (to {str(target)!r})")
    assert target.read_text() == "keep"


@pytest.mark.parametrize("where", ["outside", "through a linked folder", "a folder", "the data", "the script",
                                   "no folder"])
def test_results_go_only_inside_the_bundle_or_the_working_directory(bundle, tmp_path, where):
    (tmp_path / "away").mkdir()
    if where == "outside":
        out = tmp_path / "away" / "r.json"
        said = f"--out {str(out)!r}: the results are written only inside the bundle"
    elif where == "through a linked folder":
        (bundle / "linked").symlink_to(tmp_path / "away")
        out = bundle / "linked" / "r.json"
        said = f"--out {str(out)!r}: the results are written only inside the bundle"
    elif where == "a folder":
        (bundle / "r.json").mkdir()
        out = bundle / "r.json"
        said = f"--out {str(out)!r} exists and is not a regular file"
    elif where == "no folder":
        out = bundle / "nowhere" / "r.json"
        said = f"--out {str(out)!r}: no folder {str(bundle / 'nowhere')!r}"
    else:
        out = bundle / "data" / "network.json" if where == "the data" else bundle / spinnaker.SCRIPT
        said = f"--out {str(out)!r} is one of the bundle's own files (the script, data/)"
    before = {f: f.read_bytes() for f in bundle.rglob("*") if f.is_file()}
    assert _one_line(_script(bundle, "--simulator", "nest", "--out", str(out))).startswith(said)
    assert not list((tmp_path / "away").iterdir())
    assert {f: f.read_bytes() for f in bundle.rglob("*") if f.is_file()} == before


@pytest.mark.parametrize("what", ["data folder", "network file"])
def test_symlinked_data_are_refused(bundle, tmp_path, what):
    if what == "data folder":
        shutil.move(bundle / "data", tmp_path / "data")
        (bundle / "data").symlink_to(tmp_path / "data")
        said = "data/network.json: data is a symlink; the bundle's files must be regular files inside it"
    else:
        shutil.move(bundle / "data" / "network.json", tmp_path / "network.json")
        (bundle / "data" / "network.json").symlink_to(tmp_path / "network.json")
        said = "data/network.json: data/network.json is a symlink; the bundle's files must be regular files inside it"
    assert _one_line(_script(bundle, "--map-only")) == said
    with pytest.raises(RankorderError, match="is a symlink"):
        check_bundle(bundle)


def test_without_a_spynnaker_config_nothing_is_written_to_home(bundle, tmp_path):
    env = _env(tmp_path)
    said = _one_line(_script(bundle, "--trial", "0", env=env))
    assert said.startswith("no sPyNNaker config (") and "or run --simulator nest" in said
    assert not list((tmp_path / "home").iterdir())


def test_check_bundle_passes_an_exported_bundle_and_runs_nothing_of_it(bundle, tmp_path):
    check_bundle(bundle)
    marker = tmp_path / "ran"
    (bundle / spinnaker.SCRIPT).write_text(f"open({str(marker)!r}, 'w').write('ran')\n")
    with pytest.raises(RankorderError, match=r"run_spinnaker\.py: not the script this rankorder writes"):
        check_bundle(bundle)
    assert not marker.exists()


def test_check_bundle_refuses_a_linked_or_missing_bundle(bundle, tmp_path):
    (tmp_path / "link").symlink_to(bundle)
    with pytest.raises(RankorderError, match=r"spinnaker bundle '.*link': is a symlink"):
        check_bundle(tmp_path / "link")
    with pytest.raises(RankorderError, match=r"spinnaker bundle '.*nowhere': cannot be read"):
        check_bundle(tmp_path / "nowhere")
    (bundle / "data" / "stimulus.json").unlink()
    with pytest.raises(RankorderError, match=r"data/stimulus\.json: cannot be read \(No such file"):
        check_bundle(bundle)


@pytest.fixture(scope="module")
def traversal(tmp_path_factory):
    out = tmp_path_factory.mktemp("trav") / "S"
    net = traversal_network(3, 2)
    spinnaker.write_bundle(net, out, spinnaker_examples(net))
    return out


def test_the_virtual_board_leaves_the_nest_results_alone(traversal, tmp_path):
    """--trial 0 on a virtual board writes its own file, with no agreement figure, and says so at WARNING."""
    pytest.importorskip("pyNN.nest")
    pytest.importorskip("spynnaker")
    env = _env(tmp_path)
    (tmp_path / "home" / ".spynnaker.cfg").write_text(spinnaker.CONFIG)
    work = tmp_path / "work"
    work.mkdir()
    p = _script(traversal, "--simulator", "nest", "--trial", "0", env=env, cwd=work)
    assert p.returncode == 0, p.stderr[-2000:]
    nest = (traversal / "results-nest.json").read_bytes()
    assert json.loads(nest)["agreement"] == 1.0 and json.loads(nest)["spikes_recorded"] > 0
    p = _script(traversal, "--trial", "0", env=env, cwd=work)
    assert p.returncode == 0, p.stderr[-2000:]
    assert (traversal / "results-nest.json").read_bytes() == nest
    board = json.loads((traversal / "results-spinnaker.json").read_text())
    assert board["simulator"] == "spinnaker" and board["spikes_recorded"] == 0 and board["agreement"] is None
    assert "run_spinnaker: WARNING: no spike was recorded in 1 trial(s) on spinnaker" in p.stderr
    assert "agreement with the reference" not in p.stdout
    assert set(os.listdir(tmp_path / "home")) <= {".spynnaker.cfg", ".config", ".cache", "mpl"}


def _said(bundle, name, change):
    """schema.load's refusal of the small bundle with ``change`` made to data/NAME.json, or None."""
    _edit(bundle, name, change)
    try:
        schema.load(str(bundle), spinnaker.limits.SPYNNAKER_RANGES)
    except schema.DataError as e:
        return str(e)
    return None


def _alpha_minus_v(span):
    """'out' with tau_m / cm = 1e-20 (alpha = v_rest, to the last bit) and v_rest = -v_thresh = -span / 2: alpha - V
    reaches exactly -span on the inhibitory side; s16.15 holds |x| < 2^16 only."""
    return _both(*(_set(("populations", 1, "params", k), v) for k, v in
                   (("tau_m", 1e-20), ("cm", 1.0), ("v_rest", -span / 2), ("v_thresh", span / 2), ("v_reset", 0.0))))


V0 = ("projections", 2, "connections", 0)  # 'v': p (3 neurons) -> out (2)
TRAIN = ("trials", 0, "spike_times", "in", 0)  # steps 16 after t0 = 2: spikes at steps 2..17 (dt 1 ms)


@pytest.mark.parametrize("name, change, said", [
    ("network", _set(W0 + (0,), 1), None),  # the last neuron of 'in'
    ("network", _set(W0 + (0,), 2), "(pre) = 2: outside 0..1"),
    ("network", _set(V0 + (1,), 1), None),
    ("network", _set(V0 + (1,), 2), "(post) = 2: outside 0..1"),
    ("network", _set(V0 + (3,), 144.0), None),
    ("network", _set(V0 + (3,), 145.0), "(delay ms) = 145.0: not 1..144 whole steps of 1 ms"),
    ("network", _set(V0 + (3,), 0.5), "(delay ms) = 0.5: not 1..144 whole steps"),
    ("network", _set(V0 + (2,), 65536.0), "(weight nA) = 65536.0: must be a finite number in (-65536, 65536)"),
    ("network", _set(V0 + (2,), -65536.0), "(weight nA) = -65536.0: must be a finite number in (-65536, 65536)"),
    ("network", _set(("populations", 0, "params", "tau_m"), 0.0), "params.tau_m = 0.0: must be a finite number in (0"),
    ("network", _set(("populations", 0, "params", "v_thresh"), 65536.0), "params.v_thresh = 65536.0: must be a finite"),
    ("network", _set(("populations", 0, "params", "v_thresh"), [0.5, 0.5]), "params.v_thresh: 2 values for 3 neurons"),
    ("network", _set(("populations", 0, "size"), 196609), "size = 196609: must be an integer in 1..196608"),
    ("network", _set(("populations", 1, "name"), "in"), "inputs[0].name = 'in': a second population of that name"),
    ("network", _set(("projections", 0, "post"), "in"), "projections[0].post = 'in': no such population (a proj"),
    ("network", _set(("projections", 0, "pre"), "nowhere"), "projections[0].pre = 'nowhere': no such population or"),
    ("network", _set(("projections", 1, "tail_of"), "x"), "projections[1].tail_of = 'x': no such projection"),
    ("network", _set(("projections", 1, "name"), "w"), "projections: two projections named 'w'"),
    ("network", _set(("resets", 0, "interval"), 1), None),
    ("network", _set(("limits", "extra"), 1), "limits.extra = 1, but the script's own limit is None"),
    ("network", _drop(("limits", "max_delay_steps")),
     "limits.max_delay_steps = None, but the script's own limit is 144"),
    ("network", _set(("populations", 0, "bias"), 1), "populations[0]: unknown field 'bias'"),
    ("network", _set(("format",), "rankorder-loihi"), "format = 'rankorder-loihi': must be 'rankorder-spinnaker'"),
    ("network", _alpha_minus_v(65536.0), "population 'out' neuron 0 inhibitory: current up to "),
    ("network", _alpha_minus_v(65535.0), None),
    ("stimulus", _set(TRAIN, [2.0, 17.0]), None),
    ("stimulus", _set(TRAIN, [1.0]), "spike_times.in[0][0] = 1.0: spike times must be strictly increasing whole steps"),
    ("stimulus", _set(TRAIN, [18.0]),
     "= 18.0: spike times must be strictly increasing whole steps of 1 ms, 2 to 17 ms"),
    ("stimulus", _set(TRAIN, [3.0, 3.0]), "spike_times.in[0][1] = 3.0: spike times must be strictly increasing"),
    ("stimulus", _set(TRAIN, [3.5]), "= 3.5: spike times must be"),
    ("stimulus", _set(("trials", 0, "spike_times", "ghost"), [[]]), "spike_times.ghost = 'ghost': no such input"),
    ("stimulus", _set(("reference_decisions",), [1]), None),
    ("stimulus", _set(("reference_decisions",), [2]), "reference_decisions[0] = 2: outside -1..1"),
    ("stimulus", _set(("reference_decisions",), [0, 0]), "reference_decisions: 2 decisions for 1 trials"),
    ("stimulus", _set(("trials",), []), "trials = []: no trial to run"),
    ("stimulus", _set(("steps",), 0), "steps = 0: must be an integer in 1.."),
])
def test_each_rule_at_its_boundary(bundle, name, change, said):
    got = _said(bundle, name, change)
    if said is None:
        assert got is None
    else:
        assert got is not None and said in got and got.startswith(f"data/{name}.json: "), got


def test_nesting_and_size_are_bounded_before_parsing(bundle, monkeypatch):
    f = bundle / "data" / "network.json"
    assert schema.json_nesting('{"a": ["[[[", {"b": [1]}]}') == 4  # brackets inside strings do not count
    f.write_text("[" * 8 + "]" * 8)
    assert _said(bundle, "stimulus", lambda d: None) == "data/network.json: must be an object, got a list"
    f.write_text("[" * 9 + "]" * 9)
    assert _said(bundle, "stimulus", lambda d: None) == "data/network.json: nested 9 levels deep, at most 8"
    f.write_text('{"a": ' + "1" * 25 + "}")
    assert _said(bundle, "stimulus", lambda d: None) == "data/network.json: an integer of 25 digits (at most 24)"
    f.write_text('{"a": NaN}')
    assert _said(bundle, "stimulus", lambda d: None) == (
        "data/network.json: NaN is not a JSON number (numbers must be finite)")
    f.write_text('{"a": 1, "a": 2}')
    assert _said(bundle, "stimulus", lambda d: None) == "data/network.json: the field 'a' appears twice in one object"
    f.write_text("[" + " " * 98 + "]")
    monkeypatch.setattr(schema, "MAX_FILE_BYTES", 100)
    assert _said(bundle, "stimulus", lambda d: None) == "data/network.json: must be an object, got a list"
    f.write_text("[" + " " * 99 + "]")
    assert _said(bundle, "stimulus", lambda d: None) == (
        "data/network.json: 101 bytes, more than the 100 a data file may have")


def test_the_memory_budget_is_inclusive(small, monkeypatch):
    net, stim, size = schema.load(str(small), spinnaker.limits.SPYNNAKER_RANGES)
    cost = schema.estimate(net, stim, 1, size)
    assert cost["memory_bytes"] == (schema.JSON_EXPANSION * size + schema.BYTES_PER_SYNAPSE * 24
                                    + schema.BYTES_PER_NEURON * 7 + schema.BYTES_PER_RECORDED_SPIKE * 5 * 19)
    monkeypatch.setattr(schema, "MEMORY_BUDGET_BYTES", cost["memory_bytes"])
    schema.check_cost(cost, 10**6)
    monkeypatch.setattr(schema, "MEMORY_BUDGET_BYTES", cost["memory_bytes"] - 1)
    with pytest.raises(schema.DataError, match="past the memory budget"):
        schema.check_cost(cost, 10**6)


def test_the_script_stands_alone(bundle, tmp_path):
    """It imports the standard library, PyNN and sPyNNaker's appdirs only, and checks its data with no site
    packages at all (python -S -I: no rankorder, no PyNN)."""
    import ast

    tree = ast.parse((bundle / spinnaker.SCRIPT).read_text())
    imported = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    imported |= {n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert imported - sys.stdlib_module_names == {"pyNN", "appdirs"}
    _edit(bundle, "network", _set(W0 + (0,), 999))
    p = subprocess.run([sys.executable, "-S", "-I", str(bundle / spinnaker.SCRIPT), "--map-only"], capture_output=True,
                       text=True, cwd=tmp_path, env=_env(tmp_path))
    assert _one_line(p).startswith(f"{NET}: projections[0].connections[0][0] (pre) = 999: outside 0..1")


def test_rankorder_check_takes_a_spinnaker_bundle(bundle):
    def check():
        return subprocess.run([sys.executable, "-m", "rankorder", "check", str(bundle)], capture_output=True, text=True,
                              timeout=300)

    ok = check()
    assert ok.returncode == 0, ok.stderr
    name, change, said = CASES[next(iter(CASES))]
    _edit(bundle, name, change)
    bad = check()
    lines = bad.stderr.strip().splitlines()
    assert bad.returncode == 2 and len(lines) == 1 and lines[0].startswith("rankorder: error: spinnaker bundle")
    assert lines[0].endswith(said)
