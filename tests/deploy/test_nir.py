"""NIR export/import: round trip of a trained traversal network, refusals, the CLI."""

import numpy as np
import pytest

nir = pytest.importorskip("nir")

from rankorder.backends.numpy import BACKEND as REFERENCE  # noqa: E402
from rankorder.deploy import nir as dnir  # noqa: E402
from rankorder.errors import RankorderError  # noqa: E402
from rankorder.conformance.scenarios import trained_example  # noqa: E402
from rankorder.traversal import test_stimulus as make_test_stimulus  # noqa: E402


@pytest.fixture(scope="module")
def trained():
    net, test_x, result = trained_example(train=10, test=20, seed=3)
    return net, test_x, result.decisions()


def test_round_trip_reproduces_trained_decisions(trained, tmp_path):
    net, test_x, decisions = trained
    path = dnir.export(net, tmp_path)
    back = dnir.load(path)
    assert back == net
    stim, steps = make_test_stimulus(back, test_x)
    got = REFERENCE.compile(back).run(steps, stim).decisions()
    np.testing.assert_array_equal(got, decisions)
    assert len(set(decisions.tolist())) == 2  # both classes decided: the comparison is not vacuous


def test_graph_is_plain_nir(trained):
    net, _, _ = trained
    g = dnir.to_graph(net)
    w = g.nodes["order_0"].weight
    assert w.shape == (net.size("detect_0"), net.size("previous"))  # NIR's (post, pre)
    np.testing.assert_array_equal(w, net.projection("order_0").weights.T)
    assert np.all(g.nodes["cancel_0"].weight <= 0) and g.nodes["cancel_0"].weight.min() < 0
    assert isinstance(g.nodes["store.delay"], nir.Delay)
    assert np.allclose(g.nodes["store.delay"].delay, (net.projection("store").delay - 1) * net.dt)


def test_foreign_graph_without_metadata(tmp_path):
    """NIR's forward Euler: du = dt / tau_syn, dv = dt / tau_mem; the gain (w_in du) (r dv) goes into the weights."""
    g = nir.NIRGraph(nodes={"in": nir.Input(input_type={"input": np.array([2])}),
                            "w": nir.Linear(weight=np.array([[0.5, 0.0], [0.25, 1.0]])),
                            "lif": nir.CubaLIF(tau_syn=np.full(2, 0.005), tau_mem=np.full(2, 0.02), r=np.full(2, 2.0),
                                               v_leak=np.array([0.0, 0.4]), v_threshold=np.ones(2),
                                               v_reset=np.zeros(2)),
                            "out": nir.Output(output_type={"output": np.array([2])})},
                     edges=[("in", "w"), ("w", "lif"), ("lif", "out")])
    net = dnir.from_graph(g, dt=0.001)
    p = net.population("lif")
    assert p.du == pytest.approx(0.2) and p.dv == pytest.approx(0.05)
    np.testing.assert_allclose(p.bias, [0.0, 0.4 * 0.05])
    pr = net.projection("w")
    assert pr.connector == "explicit" and pr.mask.tolist() == [[True, True], [False, True]]
    np.testing.assert_allclose(pr.weights, np.array([[0.5, 0.25], [0.0, 1.0]]) * 0.2 * 2.0 * 0.05)


def test_encoding_without_metadata_reads_back_the_same_network(trained):
    """The NIR fields alone carry du, dv, vth, bias and the weights: strip the metadata, read it back."""
    net, test_x, decisions = trained
    g = dnir.to_graph(net)
    for node in g.nodes.values():
        node.metadata = {}
    back = dnir.from_graph(g, dt=net.dt)
    for p in net.populations:
        q = back.population(p.name)
        assert (q.du, q.dv, q.vth) == pytest.approx((p.du, p.dv, p.vth), rel=1e-12)
        np.testing.assert_allclose(q.bias, p.bias, rtol=1e-12, atol=1e-15)
    for pr in net.projections:
        q = back.projection(pr.name)
        assert q.delay == pr.delay and q.sign == pr.sign
        np.testing.assert_allclose(q.weights * q.mask, pr.weights * pr.mask, rtol=1e-9)
    assert [i.name for i in back.inputs] == ["input_contacts", "input_forget", "input_readout"]


def test_export_names_inputs_and_output_and_says_what_a_consumer_will_not_see(trained, tmp_path, capsys):
    net, _, _ = trained
    g = nir.read(dnir.export(net, tmp_path))
    assert {"input_contacts", "input_readout", "output"} <= set(g.nodes)
    out = capsys.readouterr().out
    for part in ("STDP on order_0, order_1", "latency code of input contacts"):
        assert part in out
    lif = g.nodes["features"]  # a relay: du = dv = 1
    np.testing.assert_allclose([lif.tau_syn[0], lif.tau_mem[0], lif.w_in[0], lif.r[0]], [net.dt, net.dt, 1, 1])
    acc = g.nodes["accumulator"]  # dv = 0: a finite stand-in for a perfect integrator
    assert np.all(np.isfinite(acc.tau_mem)) and acc.tau_mem[0] / acc.r[0] == pytest.approx(net.dt)
    teach = g.nodes["teach"]  # a bias, with dv = 1: in the node's own v_leak
    np.testing.assert_allclose(teach.v_leak, net.population("teach").bias)


def test_export_says_a_periodic_reset_is_metadata_only(tmp_path, capsys):
    from rankorder.model import LIF, Network, Projection, SpikeInput

    net = Network((LIF("r", 2, du=1.0, dv=0.5, vth=0.5, reset_interval=8),), (SpikeInput("x", 2),),
                  (Projection("w", "x", "r", "one_to_one", 0.25),))
    dnir.export(net, tmp_path)
    assert "reset_interval) of r" in capsys.readouterr().out


def test_unsupported_node_is_refused_by_name():
    g = nir.NIRGraph(nodes={"in": nir.Input(input_type={"input": np.array([2])}),
                            "conv": nir.Scale(scale=np.ones(2)),
                            "out": nir.Output(output_type={"output": np.array([2])})},
                     edges=[("in", "conv"), ("conv", "out")])
    with pytest.raises(RankorderError, match="'conv' is a Scale"):
        dnir.from_graph(g)


def test_cli_export_then_import(trained, tmp_path):
    import subprocess
    import sys

    from rankorder.model import load, save

    net, _, _ = trained
    save(net, tmp_path / "net.json")
    import os
    from pathlib import Path

    import rankorder

    env = {**os.environ, "PYTHONPATH": str(Path(rankorder.__file__).parents[1])}
    run = lambda *a: subprocess.run([sys.executable, "-m", "rankorder", *a], capture_output=True, text=True, env=env)
    p = run("export", "--target", "nir", str(tmp_path / "net.json"), "--out", str(tmp_path / "x"))
    assert p.returncode == 0, p.stderr
    p = run("import", "nir", str(tmp_path / "x" / "network.nir"), "--out", str(tmp_path / "back.json"))
    assert p.returncode == 0, p.stderr
    assert load(tmp_path / "back.json") == net
    p = run("import", "nir", str(tmp_path / "missing.nir"))
    assert p.returncode == 2 and "no such NIR file" in p.stderr
