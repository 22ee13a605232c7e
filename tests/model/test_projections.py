"""Projections store synapses: the synapse list of every connector, dense views only on request, strict checks,
schema 1 files still read, and a one-to-one network that builds, saves, loads and runs with no dense matrix."""

import dataclasses
import json
import pickle
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rankorder import budget
from rankorder.backends import get
from rankorder.errors import RankorderError
from rankorder.model import LIF, STDP, Network, Projection, SpikeInput, from_dict, load, save, to_dict
from rankorder.traversal import training_stimulus, traversal_network, with_leaking_latches

DATA = Path(__file__).parent / "data"


def _net(*projs, n_in=3, n_post=3):
    return Network((LIF("a", n_post, du=0.5, dv=0.5, vth=1.0),), (SpikeInput("in", n_in),), projs)


@pytest.fixture
def no_dense(monkeypatch):
    """Fail the test if anything asks a projection for a dense (pre, post) view."""
    def refuse(self, kind):
        raise AssertionError(f"dense {kind} of projection {self.name!r} was asked for")
    monkeypatch.setattr(Projection, "_dense_view", refuse)


def test_synapse_lists_of_every_connector_match_the_dense_views():
    w = np.arange(12.0).reshape(3, 4) / 10
    mask = np.array([[0, 1, 0, 1], [0, 0, 0, 0], [1, 0, 0, 1]], bool)
    cases = [Projection("a", "in", "a", "all_to_all", w), Projection("o", "in", "a", "one_to_one", [0.1, 0.2, 0.3]),
             Projection("x", "in", "a", "explicit", w, mask=mask, sign="inhibitory")]
    for pr in cases:
        pre, post, ww = pr.synapses()
        assert pre.dtype == post.dtype == np.int64 and ww.dtype == np.float64
        assert np.array_equal(np.stack([pre, post], 1), np.argwhere(pr.mask))  # sorted as np.nonzero
        assert np.array_equal(ww, pr.weights[pr.mask]) and pr.n_synapses == pr.mask.sum() == len(pre)
        assert np.array_equal(pr.fan_in(), pr.mask.sum(0)) and np.array_equal(pr.fan_out(), pr.mask.sum(1))
        assert not (pre.flags.writeable or ww.flags.writeable or pr.weights.flags.writeable)
    assert np.array_equal(cases[1].weights, np.diag([0.1, 0.2, 0.3]))
    assert np.array_equal(cases[2].synapses(signed=True)[2], -w[mask])


def test_listed_synapses_are_sorted_and_equal_the_same_mask():
    pre, post, w = [2, 0, 0, 1], [1, 2, 0, 1], [0.4, 0.3, 0.2, 0.1]
    listed = _net(Projection("x", "in", "a", "explicit", w, synapses=(pre, post))).projection("x")
    mask = np.zeros((3, 3), bool)
    mask[pre, post] = True
    dense = np.zeros((3, 3))
    dense[pre, post] = w
    assert listed == Projection("x", "in", "a", "explicit", dense, mask=mask)
    p, q, ww = listed.synapses()
    assert p.tolist() == [0, 0, 1, 2] and q.tolist() == [0, 2, 1, 1] and ww.tolist() == [0.2, 0.3, 0.1, 0.4]
    assert listed != Projection("x", "in", "a", "explicit", dense * 2, mask=mask)
    assert listed != Projection("x", "in", "a", "explicit", dense, mask=mask, delay=2)
    assert listed.__hash__ is None


@pytest.mark.parametrize("build, fragment", [
    (lambda: Projection("x", "in", "a", "explicit", 1.0, synapses=([0.5], [1])), "pre indices must be integers"),
    (lambda: Projection("x", "in", "a", "explicit", 1.0, synapses=([0], [True])), "post indices must be integers"),
    (lambda: Projection("x", "in", "a", "explicit", 1.0, synapses=([0, 1], [1])), "1 post indices"),
    (lambda: Projection("x", "in", "a", "explicit", 1.0, synapses=([0, 0], [1, 1])), "(pre 0, post 1) is listed twice"),
    (lambda: Projection("x", "in", "a", "explicit", 1.0, synapses=([-1], [0])), "must be >= 0"),
    (lambda: Projection("x", "in", "a", "explicit", [1.0, 2.0], synapses=([0], [0])), "one per synapse (1)"),
    (lambda: Projection("x", "in", "a", "explicit", [-0.5], synapses=([0], [0])), "must be >= 0"),
    (lambda: Projection("x", "in", "a", "explicit", [np.nan], synapses=([0], [0])), "must be finite"),
    (lambda: Projection("x", "in", "a", "explicit", [0.9], synapses=([0], [0]), plasticity=STDP(w_max=0.5)),
     "initial weights must lie in [w_min, w_max]"),
    (lambda: Projection("x", "in", "a", "explicit", 1.0, synapses=([0], [0]), mask=np.eye(3, dtype=bool)),
     "a mask or synapses, not both"),
    (lambda: Projection("x", "in", "a", "explicit", 1.0), "needs a mask or synapses"),
    (lambda: Projection("x", "in", "a", "one_to_one", 1.0, synapses=([0], [0])), "only for connector 'explicit'"),
    (lambda: Projection("x", "in", "a", "one_to_one", np.ones((2, 3))), "one_to_one needs equal sizes"),
    (lambda: Projection("x", "in", "a", "one_to_one", [1.0, 2.0], shape=(3, 3)), "must have shape (3,)"),
    (lambda: _net(Projection("x", "in", "a", "explicit", 1.0, synapses=([0], [3]))), "lies outside the shape (3, 3)"),
    (lambda: _net(Projection("x", "in", "a", "one_to_one", [1.0, 2.0])), "needs (3, 3)"),
])
def test_invalid_synapses_name_the_projection(build, fragment):
    with pytest.raises(RankorderError) as e:
        build()
    assert fragment in str(e.value) and "'x'" in str(e.value)


def test_a_dense_view_beyond_the_budget_is_refused_in_one_line():
    pr = _net(Projection("big", "in", "a", "one_to_one", 0.5), n_in=10**6, n_post=10**6).projection("big")
    assert pr.n_synapses == 10**6 and len(pr.synapses()[0]) == 10**6
    budget.set_limit("1G")
    try:
        with pytest.raises(RankorderError) as e:
            pr.weights  # noqa: B018
    finally:
        budget.set_limit(None)
    msg = str(e.value)
    assert "projection 'big'" in msg and "1,000,000 x 1,000,000" in msg and "7.28 TiB" in msg and "\n" not in msg


def test_with_weights_takes_dense_per_synapse_or_scalar():
    net = _net(Projection("x", "in", "a", "explicit", 0.5, synapses=([0, 2], [1, 0])),
               Projection("o", "in", "a", "one_to_one", 0.5))
    dense = np.full((3, 3), 0.7)
    a = net.with_weights({"x": dense, "o": [0.1, 0.2, 0.3]})
    assert a.projection("x").synapses()[2].tolist() == [0.7, 0.7]
    assert a.projection("o").synapses()[2].tolist() == [0.1, 0.2, 0.3]
    assert net.with_weights({"x": [0.7, 0.7]}) == net.with_weights({"x": 0.7}) == a.with_weights({"o": 0.5})


@pytest.mark.parametrize("pr", [
    Projection("x", "in", "a", "explicit", [0.3, 0.1], synapses=([2, 0], [1, 1]), shape=(3, 3)),
    Projection("x", "in", "a", "all_to_all", np.arange(9.0).reshape(3, 3)),
    Projection("x", "in", "a", "one_to_one", [0.1, 0.2, 0.3], plasticity=STDP()),
    Projection("x", "in", "a", "one_to_one", 0.5)])
def test_copies_keep_the_synapses_and_immutability(pr):
    back = pickle.loads(pickle.dumps(pr))
    assert back == pr and back.shape == pr.shape
    with pytest.raises(AttributeError):
        back.delay = 3
    later = dataclasses.replace(pr, delay=4)
    assert later.delay == 4 and later != pr and dataclasses.replace(later, delay=1) == pr
    if pr.shape is not None:
        assert np.array_equal(later.synapses()[2], pr.synapses()[2])
        doubled = dataclasses.replace(pr, weights=2 * pr.weights)  # dense, read at the synapses
        assert np.array_equal(doubled.synapses()[2], 2 * pr.synapses()[2])
        assert np.array_equal(doubled.synapses()[0], pr.synapses()[0])


def _sparse_net():
    pre = [0, 0, 1, 2, 2]
    return _net(Projection("x", "in", "a", "explicit", [0.1, 0.2, 0.3, 0.4, 0.5], synapses=(pre, [0, 2, 1, 0, 2])),
                Projection("o", "in", "a", "one_to_one", [0.6, 0.7, 0.8], delay=2, sign="inhibitory"),
                Projection("s", "in", "a", "explicit", 0.25, synapses=([1], [1])))


def test_schema_2_writes_what_is_stored(tmp_path):
    d = to_dict(_sparse_net())
    assert d["schema_version"] == 2
    x, o, s = d["projections"]
    assert x["synapses"] == [[0, 0], [0, 2], [1, 1], [2, 0], [2, 2]] and x["weights"] == [0.1, 0.2, 0.3, 0.4, 0.5]
    assert o["weights"] == [0.6, 0.7, 0.8] and "synapses" not in o and s["weights"] == 0.25
    save(_sparse_net(), tmp_path / "n.json")
    assert load(tmp_path / "n.json") == _sparse_net()
    bad = json.loads(json.dumps(d))
    bad["projections"][0]["weights"] = [[0.1, 0.2, 0.3]] * 3  # schema 1's dense form in a schema 2 file
    with pytest.raises(RankorderError, match=r"projections\[0\].weights must be a list of 5 items, got 3"):
        from_dict(bad)
    bad["projections"][0]["weights"] = [0.1] * 5
    bad["projections"][0]["synapses"][1] = [0, 0]
    with pytest.raises(RankorderError, match=r"\(pre 0, post 0\) is listed twice"):
        from_dict(bad)


def test_schema_1_files_still_load():
    """Written by rankorder before schema 2 (dense weights for every connector)."""
    old = load(DATA / "connectors-v1.json")
    x = old.projection("x")
    assert json.loads((DATA / "connectors-v1.json").read_text())["schema_version"] == 1
    assert old.projection("d").synapses()[2].tolist() == [0.1, 0.2, 0.3]
    assert x.synapses()[0].tolist() == [0, 1, 1, 2] and x.synapses()[2].tolist() == [0.1, 0.3, 0.5, 0.8]
    back = load(DATA / "traversal-3x2-levels4-v1.json")
    net = with_leaking_latches(traversal_network(3, 2, levels=4, shared_teacher=False))  # as it was built then
    w = {p.name: p.weights * np.linspace(0.2, 0.9, p.weights.size).reshape(p.weights.shape)
         for p in net.plastic_projections}
    assert back == dataclasses.replace(net.with_weights(w), metadata=back.metadata)  # metadata: the builder's keys
    assert back.projection("gate_0").n_synapses == 3 * 4 and back.projection("order_0").n_synapses == 9 * 4
    stim, _ = training_stimulus(back, np.full((2, 3, 3), 0.5))  # trained as then: no forget to send
    assert set(stim) == {"contacts", "readout"}


@st.composite
def sparse_networks(draw):
    n_in, n = draw(st.integers(1, 5)), draw(st.integers(1, 5))
    pairs = draw(st.lists(st.tuples(st.integers(0, n_in - 1), st.integers(0, n - 1)), unique=True, max_size=12))
    w = draw(st.lists(st.floats(0, 1), min_size=len(pairs), max_size=len(pairs)))
    projs = [Projection("x", "in", "a", "explicit", w, delay=draw(st.integers(1, 4)),
                        synapses=([p for p, _ in pairs], [q for _, q in pairs]))]
    if n_in == n:
        projs.append(Projection("o", "in", "a", "one_to_one", draw(st.lists(st.floats(0, 1), min_size=n, max_size=n)),
                                plasticity=STDP() if draw(st.booleans()) else None))
    return _net(*projs, n_in=n_in, n_post=n)


@settings(max_examples=30, deadline=None)
@given(sparse_networks())
def test_sparse_networks_round_trip_and_match_their_dense_form(net):
    assert from_dict(json.loads(json.dumps(to_dict(net)))) == net
    x = net.projection("x")
    assert x == Projection("x", "in", "a", "explicit", x.weights, delay=x.delay, mask=x.mask)


def _spikes(result):
    return {k: v.tolist() for k, v in result.spikes.items()}


@pytest.mark.parametrize("engine", ["c", "numpy"])
def test_one_to_one_network_builds_saves_loads_and_runs_without_a_dense_matrix(tmp_path, no_dense, engine):
    n, steps = 20_000, 6
    net = Network((LIF("a", n, du=1.0, dv=1.0, vth=0.5), LIF("b", n, du=1.0, dv=1.0, vth=0.5)), (SpikeInput("in", n),),
                  (Projection("in_a", "in", "a", "one_to_one", 1.0),
                   Projection("a_b", "a", "b", "one_to_one", np.linspace(0.0, 1.0, n), delay=2),
                   Projection("b_a", "b", "a", "explicit", 0.75, synapses=([5, n - 1], [n - 1, 5]), delay=1)))
    save(net, tmp_path / "n.json")
    back = load(tmp_path / "n.json")
    assert back == net
    stim = np.zeros((1, steps, n), dtype=bool)
    stim[0, 0, ::997] = True
    stim[0, 1, [3, n - 1]] = True
    r = get("numpy").compile(back, engine=engine).run(steps, {"in": stim})
    a, b = r.spikes["a"], r.spikes["b"]
    # a copies the input one step later; b copies a two steps later where its weight exceeds vth
    assert sorted(map(tuple, a[:, 1:])) == sorted({(k + 1, i) for k, i in np.argwhere(stim[0])} | {(5, 5)})
    w = np.linspace(0.0, 1.0, n)
    assert sorted(map(tuple, b[:, 1:])) == sorted((k + 2, i) for k, i in a[:, 1:] if w[i] > 0.5 and k + 2 < steps)
    assert (4, n - 1) in set(map(tuple, b[:, 1:]))  # so b_a reaches neuron 5 of a at step 5


def test_the_reference_gives_the_same_spikes_from_synapse_lists_as_from_dense_masks():
    rng = np.random.default_rng(3)
    n = 40
    mask = rng.random((n, n)) < 0.1
    w = rng.uniform(0.3, 1.2, (n, n))
    pre, post = np.nonzero(mask)
    ref = (LIF("a", n, du=0.3, dv=0.2, vth=0.6),)
    listed = Network(ref, (SpikeInput("in", n),), (Projection("o", "in", "a", "one_to_one", w[0, :], delay=3),
                                                   Projection("x", "in", "a", "explicit", w[pre, post],
                                                              synapses=(pre, post), sign="inhibitory")))
    dense = Network(ref, (SpikeInput("in", n),), (Projection("o", "in", "a", "all_to_all", np.diag(w[0, :]), delay=3),
                                                  Projection("x", "in", "a", "all_to_all", w * mask,
                                                             sign="inhibitory")))
    stim = rng.random((3, 30, n)) < 0.2
    for engine in ("c", "numpy"):
        got = get("numpy").compile(listed, engine=engine).run(30, {"in": stim})
        want = get("numpy").compile(dense, engine=engine).run(30, {"in": stim})
        assert _spikes(got) == _spikes(want) and len(got.spikes["a"])
