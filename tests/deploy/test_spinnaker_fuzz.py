"""A fuzz of the SpiNNaker bundle's data files: whatever an edit makes of data/network.json and data/stimulus.json,
the exported script's checks either refuse it with one DataError line naming the file, or pass data that its
own build and run take without an error (on a stand-in for PyNN that refuses what PyNN would; under ``slow``,
also on pyNN.nest itself, with a larger budget)."""

import copy
import importlib.util
import json
import math

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from rankorder.deploy import spinnaker
from rankorder.deploy.spinnaker import limits, schema
from rankorder.model import LIF, Network, Projection, Readout, SpikeInput

FILES = {"network": schema.NETWORK_FILE, "stimulus": schema.STIMULUS_FILE}


def _network():
    return Network((LIF("p", 3, du=1.0, dv=1.0, vth=0.5, reset_interval=10, reset_offset=2),
                    LIF("out", 2, du=0.5, dv=0.0, vth=1.0, refractory=1)),
                   (SpikeInput("in", 2, ((0.001, 0.004), (0.002,))),),
                   (Projection("w", "in", "p", "all_to_all", 0.6, delay=2),
                    Projection("v", "p", "out", "all_to_all", 0.4, sign="inhibitory")),
                   readout=Readout("out", rule="most_spikes", tie="none"))


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """The bundle, its data as exported, and its script as a module (the copy of the schema the bundle holds)."""
    root = tmp_path_factory.mktemp("fuzz") / "S"
    spinnaker.write_bundle(_network(), root)
    docs = {k: json.loads((root / f).read_text()) for k, f in FILES.items()}
    spec = importlib.util.spec_from_file_location("fuzzed_run_spinnaker", root / spinnaker.SCRIPT)
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    return root, docs, script


# ---- a stand-in for pyNN.nest: refuses what PyNN and NEST refuse, runs nothing --------------------------------

class FakeSim:
    def __init__(self):
        self.dt = None

    def setup(self, timestep, min_delay, max_delay=None, **kw):
        assert timestep > 0 and min_delay == timestep and (max_delay is None or max_delay >= min_delay)
        self.dt, self.max_delay, self.t = timestep, max_delay, 0.0

    def IF_curr_exp(self, **params):
        assert set(params) == set(schema.PARAMS)
        return params

    def SpikeSourceArray(self, spike_times):
        for train in spike_times:
            assert all(isinstance(t, float) and t > 0 for t in train) and train == sorted(set(train))
        return {"spike_times": spike_times}

    def Population(self, size, cell, label):
        assert isinstance(size, int) and not isinstance(size, bool) and size >= 1
        if "spike_times" in cell:  # one train per neuron, or [] for a silent input (PyNN: no spikes anywhere)
            assert len(cell["spike_times"]) in (0, size)
        for k, v in cell.items():
            if k != "spike_times":
                assert all(math.isfinite(x) for x in (v if isinstance(v, list) else [v]))
                assert not isinstance(v, list) or len(v) == size
        return FakePopulation(self, size, label)

    def FromListConnector(self, conns, column_names):
        assert column_names == ["weight", "delay"]
        return conns

    def StaticSynapse(self):
        return None

    def Projection(self, pre, post, conns, synapse, receptor_type, label):
        assert receptor_type in ("excitatory", "inhibitory") and isinstance(post, FakePopulation)
        for a, b, w, d in conns:
            assert 0 <= a < pre.size and 0 <= b < post.size and math.isfinite(w)
            assert self.dt - 1e-9 <= d <= self.max_delay + 1e-9

    def run(self, t):
        assert math.isfinite(t) and t > 0
        self.t += t

    def end(self):
        pass


class FakePopulation:
    def __init__(self, sim, size, label):
        self.sim, self.size, self.label = sim, size, label

    def initialize(self, v):
        assert math.isfinite(v)

    def record(self, what):
        assert what == "spikes"

    def get_data(self, what):
        train = type("Train", (list,), {"annotations": {}})
        trains = [train() for _ in range(self.size)]
        for n, st_ in enumerate(trains):
            st_.annotations = {"source_index": n}
        return type("Block", (), {"segments": [type("Segment", (), {"spiketrains": trains})()]})()


# ---- the edits ---------------------------------------------------------------------------------------------------

JSON = st.recursive(st.none() | st.booleans() | st.integers(-10**30, 10**30) | st.floats() | st.text(max_size=4),
                    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=4), inner,
                                                                                max_size=3), max_leaves=6)


def _paths(doc, at=()):
    yield at
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _paths(v, at + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from _paths(v, at + (i,))


def _near(v):
    """Values next to ``v`` that keep its type: boundaries are where checks go wrong."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return st.just(v)
    if isinstance(v, int):
        return st.sampled_from([v - 1, v + 1, 0, -1, 2 * v, v + 10**6])
    return st.sampled_from([-v, 0.0, 2 * v, v / 2, v + 0.5, v * 1e6, 65535.9, 65536.0, 1e-300, float(int(v))])


@st.composite
def edited(draw, docs):
    docs = copy.deepcopy(docs)
    for _ in range(draw(st.integers(1, 3))):
        name = draw(st.sampled_from(sorted(docs)))
        path = draw(st.sampled_from(list(_paths(docs[name]))))
        parent = docs[name]
        for k in path[:-1]:
            parent = parent[k]
        node = parent[path[-1]] if path else parent
        op = draw(st.sampled_from(["near", "near", "replace", "delete", "insert", "copy"]))
        if op == "near" or op == "replace":
            value = draw(_near(node)) if op == "near" else draw(JSON)
            if path:
                parent[path[-1]] = value
            else:
                docs[name] = value
        elif op == "delete" and path:
            del parent[path[-1]]
        elif op == "insert" and isinstance(node, (dict, list)):
            if isinstance(node, dict):
                node[draw(st.text(max_size=6))] = draw(JSON)
            else:
                node.insert(draw(st.integers(0, len(node))), draw(JSON) if not node else copy.deepcopy(node[0]))
        elif op == "copy" and isinstance(node, list) and node:
            node.append(copy.deepcopy(node[-1]))
    return docs


def _try(root, docs, script, run):
    """Write ``docs`` into the bundle and check them as the script does; a pass runs every trial on ``run``."""
    for name, f in FILES.items():
        (root / f).write_text(json.dumps(docs[name], allow_nan=True))
    outcome = []
    for mod in (script, schema):  # the bundle's copy and rankorder's: the same code, the same answer
        try:
            net, stim, size = mod.load(str(root), limits.SPYNNAKER_RANGES)
            mod.check_cost(mod.estimate(net, stim, len(stim["trials"]), size), mod.DEFAULT_MAX_STEPS)
            outcome.append(None)
        except mod.DataError as e:
            said = str(e)
            assert "\n" not in said and said.startswith(tuple(f"{f}: " for f in FILES.values())), said
            outcome.append(said)
    assert outcome[0] == outcome[1]
    if outcome[0] is None and run is not None:
        for trial in stim["trials"]:
            out = run(net, stim, trial)
            assert set(out["spikes"]) == {p["name"] for p in net["populations"]}
    return outcome[0]


def test_the_exported_data_pass(exported):
    root, docs, script = exported
    assert _try(root, docs, script, lambda n, s, t: script.run_trial(FakeSim(), "nest", n, s, t, False)) is None


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                   HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=st.data())
def test_fuzz_edited_data_are_refused_in_one_line_or_run(exported, data):
    root, docs, script = exported
    said = _try(root, data.draw(edited(docs)), script,
                lambda n, s, t: script.run_trial(FakeSim(), "nest", n, s, t, False))
    event("refused" if said else "passed the checks")


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=st.one_of(st.text(max_size=40), st.binary(max_size=40).map(lambda b: b.decode("latin-1")),
                      st.integers(0, 30).map(lambda n: "{\"a\": " * n + "1" + "}" * n)))
def test_fuzz_any_text_as_a_data_file_is_one_line(exported, text):
    root, docs, script = exported
    f = root / schema.NETWORK_FILE
    f.write_text(text, encoding="utf-8")
    with pytest.raises(script.DataError) as e:
        script.load(str(root), limits.SPYNNAKER_RANGES)
    assert str(e.value).startswith("data/network.json: ") and "\n" not in str(e.value)


@pytest.mark.slow
@settings(max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                    HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=st.data())
def test_fuzz_larger_on_nest(exported, data):
    """What passes the checks also runs on pyNN.nest itself, in this process (each trial its own setup)."""
    nest = pytest.importorskip("pyNN.nest")
    root, docs, script = exported
    said = _try(root, data.draw(edited(docs)), script, lambda n, s, t: script.run_trial(nest, "nest", n, s, t, False))
    event("refused" if said else "passed the checks")
