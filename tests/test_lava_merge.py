"""The merged Lava graph (populations of one kind in one LIF, projections that share their ends in one connection)
gives exactly the spikes and weights of the graph with a process per population and per projection."""

import numpy as np
import pytest

from rankorder import backends
from rankorder.model import LIF, STDP, Network, Projection, SpikeInput
from rankorder.traversal import train_and_test, traversal_network

lava = pytest.importorskip("lava")
LAVA = backends.get("lava")


def _same(a, b, label):
    assert a.spikes.keys() == b.spikes.keys()
    for name in a.spikes:  # (trial, step, neuron) rows
        np.testing.assert_array_equal(a.spikes[name], b.spikes[name], err_msg=f"{label}: {name}")
    assert a.weights.keys() == b.weights.keys()
    for name in a.weights:
        np.testing.assert_array_equal(a.weights[name], b.weights[name], err_msg=f"{label}: {name}")


@pytest.fixture
def compile_lava(request):
    """``LAVA.compile`` whose graphs are stopped when the test ends, passed or not."""
    def make(net, **settings):
        c = LAVA.compile(net, **settings)
        request.addfinalizer(c.close)
        return c
    return make


def _kinds(compiled):
    return [type(p).__name__ for p in compiled.processes()]


@pytest.mark.slow
def test_traversal_network_merged_equals_unmerged(compile_lava):
    """Train 3 classes, test 6 trials in batches of 4: the 3 detector banks share one LIF."""
    net = traversal_network(3, 3, levels=4)
    rng = np.random.default_rng(3)
    base = rng.random((3, 3, 3))
    x, y = np.repeat(base, 1, axis=0), np.arange(3)
    test = np.clip(np.repeat(base, 2, axis=0) + 0.03 * rng.standard_normal((6, 3, 3)), 0, 1)
    merged, alone = compile_lava(net, max_batch=4), compile_lava(net, max_batch=4, merge="none")
    runs = [[], []]
    got = [train_and_test(c, x, y, test, training=r) for c, r in ((merged, runs[0]), (alone, runs[1]))]
    for k, (a, b) in enumerate(zip(*runs)):
        _same(a, b, f"learning run {k}")
    _same(got[0], got[1], "test")
    assert np.any(got[0].weights["order_0"] != net.projection("order_0").weights)  # it learned
    assert _kinds(merged).count("LIF") == len(net.populations) - 2  # detect_0..2 as one
    # per class beyond the first: a LIF and its Extractor, 6 connections (order, gate, cancel, teacher, flush,
    # evidence)
    assert len(_kinds(merged)) == len(_kinds(alone)) - 2 * 8


def _replicated(seed: int) -> Network:
    """Three populations of one kind, each learning from one input and feeding a common one, with random
    weights, masks and delays, recurrent and inhibitory projections."""
    rng = np.random.default_rng(seed)
    stdp = STDP(A_plus=0.05, A_minus=0.06, tau_plus=0.004, tau_minus=0.005, w_min=0.0, w_max=4.0)
    pops = [LIF(f"a{k}", 4, du=0.5, dv=0.25, vth=1.0, bias=rng.uniform(0, 0.2, 4)) for k in range(3)]
    pops.append(LIF("b", 5, du=0.3, dv=0.5, vth=0.8))
    projs = []
    for k in range(3):
        mask = rng.random((4, 5)) < 0.6
        projs += [Projection(f"learn{k}", "x", f"a{k}", "all_to_all", rng.uniform(0.2, 0.8, (6, 4)),
                             plasticity=stdp),
                  Projection(f"self{k}", f"a{k}", f"a{k}", "explicit", rng.uniform(0, 0.3, (4, 4)), delay=2,
                             mask=rng.random((4, 4)) < 0.5),
                  Projection(f"inh{k}", "y", f"a{k}", "all_to_all", rng.uniform(0, 0.5, (2, 4)), sign="inhibitory"),
                  Projection(f"out{k}", f"a{k}", "b", "explicit", rng.uniform(0.1, 0.9, (4, 5)) * mask, mask=mask,
                             delay=3)]
    return Network(tuple(pops), (SpikeInput("x", 6), SpikeInput("y", 2)), tuple(projs))


@pytest.mark.parametrize("sparse_min", [None, 0])
@pytest.mark.parametrize("seed", [0, pytest.param(1, marks=pytest.mark.slow)])
def test_random_plastic_network_merged_equals_unmerged(seed, sparse_min, monkeypatch, compile_lava):
    """Learning runs then a batched test run; ``sparse_min`` 0 makes every merged static matrix a Sparse."""
    from rankorder.backends.lava import merge

    if sparse_min is not None:
        monkeypatch.setattr(merge, "SPARSE_MIN", sparse_min)
        monkeypatch.setattr(merge, "SPARSE_DENSITY", 1.0)
    net = _replicated(seed)
    rng = np.random.default_rng(100 + seed)
    learn = {"x": rng.random((1, 60, 6)) < 0.15, "y": rng.random((1, 60, 2)) < 0.1}
    test = {"x": rng.random((3, 40, 6)) < 0.15, "y": rng.random((3, 40, 2)) < 0.1}
    bias = {"a1": np.full(4, 0.3)}
    out = []
    for merge_setting in ("kind", "none"):
        c = compile_lava(net, merge=merge_setting, max_batch=2)
        out.append([c.run(60, learn, learning=True, bias=bias, record_weights=True),
                    c.run(60, learn, learning={"learn0": True}),
                    c.run(40, test, learning=False)])
        kinds = _kinds(c)
        if merge_setting == "kind":
            assert kinds.count("LIF") == 2 and kinds.count("LearningDense") == 1, kinds
            assert ("Sparse" in kinds) == (sparse_min == 0), kinds
    for k, (a, b) in enumerate(zip(*out)):
        _same(a, b, f"run {k}")
        for name in a.weight_history or {}:
            np.testing.assert_array_equal(a.weight_history[name], b.weight_history[name])
    assert all(len(s) for s in out[0][2].spikes.values())  # every population spiked in the test run
    assert any(np.any(out[0][0].weights[n] != net.projection(n).weights) for n in out[0][0].weights)
