"""Loihi 2: quantisation, the reference's fixed-point mode, hardware limits, the bundle and its round trip."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rankorder.backends.numpy import BACKEND as REFERENCE
from rankorder.deploy.loihi2 import export
from rankorder.commands.export import loihi2_training, target_options
from rankorder.fixed_point import quantise
from rankorder.fixed_point import formats as F
from rankorder.errors import RankorderError
from rankorder.model import LIF, Network, Projection, SpikeInput
from rankorder.traversal import traversal_network
from rankorder.traversal import teacher_bias, training_stimulus
from rankorder.traversal import test_stimulus as traversal_test_stimulus
from rankorder.runs import write_network
from rankorder.conformance import scenarios

SRC = str(Path(__file__).resolve().parents[1] / "src")  # this checkout's package, in the child process too


def test_quantise_reports_every_parameter_within_half_a_step():
    net, _ = scenarios.random_network(5, plastic=True)
    q = quantise(net)
    rows = {(e["name"], e["parameter"]) for e in q.errors}
    for p in net.populations:
        assert {(p.name, k) for k in ("du", "dv", "vth", "bias")} <= rows
    for pr in net.projections:
        assert (pr.name, "weights") in rows
        qp = q.projs[pr.name]
        got = q.weights_to_model(pr.name, np.abs(qp.weights))
        assert np.abs(got - pr.weights).max() <= 0.5 / qp.gain + 1e-12
        assert np.abs(qp.weights).max() <= F.MAX_WEIGHT
        if pr.plasticity is not None:
            assert {(pr.name, k) for k in ("A_plus", "A_minus", "tau_plus", "w_max")} <= rows
    for name, qp in q.pops.items():
        assert 0 <= qp.du < F.DECAY_UNITY and 0 <= qp.dv < F.DECAY_UNITY and 0 <= qp.vth <= F.MAX_VTH
        assert np.abs(qp.bias).max() <= F.MAX_BIAS_MANT


def test_quantise_known_values():
    q = quantise(traversal_network(3, 2, levels=8))
    f = q.pops["features"]
    assert (f.du, f.dv) == (4095, 4095)            # du = dv = 1: Lava adds 1 to du, not to dv
    d = q.pops["detect_0"]
    assert (d.du, d.dv) == (4095, 1) and d.vth * 64 == 13 * d.scale  # du = 1; dv = 2^-12 is one unit
    c = q.pops["coinc"]
    assert c.vth * 64 == 1.5 * c.scale
    err = {(e["name"], e["parameter"]): e for e in q.errors}
    assert err[("detect_0", "dv")]["max_abs_error"] == pytest.approx(0.0)
    assert err[("gate_0", "weights")]["max_abs_error"] == 0.0


def test_fixed_reference_close_to_float_on_representable_network():
    """Fixed point with every parameter representable and no decay residue gives the float reference's spikes."""
    net = Network((LIF("n", 2, du=1.0, dv=0.5, vth=1.0),), (SpikeInput("in", 2),),
                  (Projection("p", "in", "n", "all_to_all", np.array([[0.75, 0.25], [0.5, 1.0]])),))
    stim = np.zeros((1, 40, 2), bool)
    stim[0, [1, 2, 3, 9, 20, 21], [0, 1, 0, 1, 0, 1]] = True
    a = REFERENCE.compile(net).run(40, {"in": stim})
    b = REFERENCE.compile(net, precision="fixed").run(40, {"in": stim})
    assert a.spike_set() == b.spike_set() and len(a.spikes["n"]) > 0


def test_reference_precision_setting():
    net, _ = scenarios.single_lif()
    with pytest.raises(RankorderError, match=r"precision must be one of \['floating', 'fixed'\]"):
        REFERENCE.compile(net, precision="half")


def _trained(tmp_path):
    from rankorder.synthetic import TRAVERSAL_OBJECTS, add_noise

    rng = np.random.default_rng(3)
    net = traversal_network(3, 2, levels=8)
    c = REFERENCE.compile(net, precision="fixed", seed=1)
    for k, o in enumerate(TRAVERSAL_OBJECTS):
        stim, steps = training_stimulus(net, add_noise(np.broadcast_to(o.features(), (3, 3, 3)), 0.05, "feature",
                                                       rng))
        c.run(steps, stim, learning=True, bias=teacher_bias(net, k))
    trained = net.with_weights(c.weights)
    run_dir = tmp_path / "run"
    write_network(run_dir, trained)
    x = np.stack([o.features() for o in TRAVERSAL_OBJECTS])
    return trained, run_dir, x


def _export(tmp_path, run_dir):
    p = subprocess.run([sys.executable, "-m", "rankorder", "export", "--target", "loihi2", str(run_dir), "--out",
                        str(tmp_path / "bundle")], capture_output=True, text=True,
                       env={**os.environ, "PYTHONPATH": SRC})
    assert p.returncode == 0, p.stderr
    return tmp_path / "bundle"


def _load(bundle, *args, cwd=None, **kw):
    return subprocess.run([sys.executable, str(bundle / "load_bundle.py"), str(bundle), *args],
                          capture_output=True, text=True, cwd=cwd, **kw)


def test_bundle_round_trip_in_a_fresh_process(tmp_path):
    """Export a trained run, load the bundle in a fresh process from its own files, run several trials in one
    runtime: the fixed-point reference's spikes, trial by trial."""
    pytest.importorskip("lava")
    trained, run_dir, x = _trained(tmp_path)
    bundle = _export(tmp_path, run_dir)
    m = json.loads((bundle / "manifest.json").read_text())
    g = m["graph"]
    assert m["trained_weights"] and {e["name"] for e in g["projections"]} == {pr.name for pr in trained.projections}
    assert {e["process"] for e in g["projections"] if e["name"].startswith("order_")} == {"LearningDense"}
    assert set(m["files"]) == {"load_bundle.py", "lava_graph.py", "resources.json"}
    res = json.loads((bundle / "resources.json").read_text())
    assert res["total"]["neurons"] == sum(p.size for p in trained.populations)
    assert res["total"]["synapses"] == sum(pr.n_synapses for pr in trained.projections)
    assert not list(bundle.glob("*.pkl"))
    stim, steps = traversal_test_stimulus(trained, np.concatenate([x, x[::-1]]))
    ref = REFERENCE.compile(trained, precision="fixed").run(steps, stim)
    np.savez(tmp_path / "stim.npz", **stim)
    q = _load(bundle, "--stimulus", str(tmp_path / "stim.npz"), "--steps", str(steps), "--out",
              str(tmp_path / "spikes.npz"), "--copies", "3", cwd=tmp_path)
    assert q.returncode == 0, q.stderr[-2000:]
    got = np.load(tmp_path / "spikes.npz")
    assert ref.counts("accumulator").sum() > 0
    for pop in trained.populations:
        np.testing.assert_array_equal(got[pop.name], ref.raster(pop.name), err_msg=pop.name)


@pytest.mark.slow
def test_bundle_learns_on_chip_as_the_lava_backend_does(tmp_path):
    """``--learn``: LearningDense from the trained weights, the bundle's training schedule (one trial per class
    with its teacher biases); spikes and learned mantissas equal the lava backend's fixed-point training (same
    builder, same rule, same rng_seed), trial after trial from rest."""
    pytest.importorskip("lava")
    from rankorder import backends

    trained, run_dir, x = _trained(tmp_path)
    bundle = _export(tmp_path, run_dir)
    runs = [training_stimulus(trained, x[k:k + 1]) for k in range(2)]
    steps = runs[0][1]
    np.savez(tmp_path / "stim.npz", **{k: np.concatenate([r[0][k] for r in runs]) for k in runs[0][0]})
    q = _load(bundle, "--stimulus", str(tmp_path / "stim.npz"), "--out", str(tmp_path / "o.npz"), "--learn")
    assert q.returncode == 0, q.stderr[-2000:]
    got = np.load(tmp_path / "o.npz")
    c = backends.get("lava").compile(trained, precision="fixed")
    for k, (stim, n) in enumerate(runs):
        ref = c.run(n, stim, learning=True, bias=teacher_bias(trained, k))
        for pop in trained.populations:
            np.testing.assert_array_equal(got[pop.name][k], ref.raster(pop.name)[0], err_msg=f"{pop.name} {k}")
    m = json.loads((bundle / "manifest.json").read_text())
    start = {e["name"]: np.asarray(e["weights"]) for e in m["graph"]["projections"]}
    for pr in trained.plastic_projections:
        np.testing.assert_array_equal(got[f"weights:{pr.name}"], c._w[pr.name])
    assert any(not np.array_equal(got[f"weights:{pr.name}"], start[pr.name]) for pr in trained.plastic_projections)


def _bad(m, path, value):
    *head, last = path
    obj = m
    for k in head:
        obj = obj[k]
    obj[last] = value


def _index(m, name):
    return next(k for k, p in enumerate(m["graph"]["projections"] + m["graph"]["populations"]) if p["name"] == name)


@pytest.mark.parametrize("edit, fragment", [
    (lambda m: _bad(m, ["graph", "projections", _index(m, "order_0"), "weights", 5, 1], 300),
     r"projections\[\d+\] 'order_0'.weights\[5\]\[1\] = 300: outside the 8-bit weight mantissa"),
    (lambda m: _bad(m, ["graph", "projections", _index(m, "gate_0"), "weights", 0, 0], 256), "= 256: outside"),
    (lambda m: _bad(m, ["graph", "projections", _index(m, "gate_0"), "weights", 0, 0], 1000), "= 1000: outside"),
    (lambda m: _bad(m, ["graph", "projections", _index(m, "gate_0"), "weights", 0, 0], 12.7),
     "= 12.7: the 8-bit weight mantissa must be an integer"),
    (lambda m: _bad(m, ["graph", "projections", _index(m, "relay"), "weight_exp"], 20), "weight_exp = 20: outside"),
    (lambda m: _bad(m, ["graph", "projections", _index(m, "replay"), "delay"], 100),
     "'replay'.delay = 100: outside Loihi 2's delay range"),
    (lambda m: _bad(m, ["graph", "populations", 0, "vth"], 2 ** 20), "vth = 1048576: outside the 17-bit"),
    (lambda m: _bad(m, ["graph", "populations", 0, "du"], 4096), "du = 4096: outside the 12-bit decay"),
    (lambda m: _bad(m, ["graph", "populations", 2, "bias_mant", 0], 5000), "bias_mant\\[0\\] = 5000: outside"),
    (lambda m: _bad(m, ["version"], 99), "version = 99, this loader reads version"),
    (lambda m: _bad(m, ["format"], "x"), "format = 'x'"),
])
def test_bad_bundle_is_one_line_and_exit_2_at_check_and_at_load(tmp_path, edit, fragment):
    _assert_refused(traversal_network(3, 2, levels=8), edit, fragment, tmp_path)


def test_bad_reset_interval_is_one_line_and_exit_2(tmp_path):
    """The traversal network has no periodic reset: a small network with one (a stock LIFReset)."""
    from rankorder.model import LIF, Network, Projection, SpikeInput

    net = Network((LIF("r", 3, du=1.0, dv=0.5, vth=0.5, reset_interval=8),), (SpikeInput("contacts", 3),),
                  (Projection("w", "contacts", "r", "one_to_one", 0.25),))
    _assert_refused(net, lambda m: _bad(m, ["graph", "populations", 0, "reset_interval"], 0),
                    "reset_interval = 0: outside LIFReset", tmp_path)


def _assert_refused(net, edit, fragment, tmp_path):
    import re

    bundle = export(net, tmp_path / "b", **target_options("loihi2", net))
    bundle = bundle.parent
    m = json.loads((bundle / "manifest.json").read_text())
    edit(m)
    (bundle / "manifest.json").write_text(json.dumps(m))
    np.savez(tmp_path / "stim.npz", contacts=np.zeros((1, 5, 3), bool))
    for args in (["--check"], ["--stimulus", str(tmp_path / "stim.npz"), "--steps", "5", "--out",
                               str(tmp_path / "o.npz")]):
        p = _load(bundle, *args, timeout=120)
        assert p.returncode == 2, (args, p.stdout, p.stderr)
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("load_bundle: error: manifest.json: "), p.stderr
        assert re.search(fragment, lines[0]), lines[0]
    assert not (tmp_path / "o.npz").exists()


@pytest.mark.parametrize("name", ["load_bundle.py", "lava_graph.py", "resources.json"])
def test_a_changed_byte_in_any_listed_file_fails_the_check(tmp_path, name):
    net = traversal_network(3, 2, levels=8)
    bundle = export(net, tmp_path / "b", training=loihi2_training(net)).parent
    assert _load(bundle, "--check").returncode == 0
    bare = subprocess.run([sys.executable, "-S", str(bundle / "load_bundle.py"), str(bundle), "--check"],
                          capture_output=True, text=True)  # no site-packages: the check needs neither numpy nor lava
    assert bare.returncode == 0, bare.stderr
    data = bytearray((bundle / name).read_bytes())
    data[100] ^= 1  # within the .py files' docstrings: a loader Python cannot parse cannot check itself
    (bundle / name).write_bytes(bytes(data))
    p = _load(bundle, "--check")
    assert p.returncode == 2 and p.stderr.strip() == p.stderr.strip().splitlines()[0]
    assert p.stderr.startswith(f"load_bundle: error: {name}: sha256"), p.stderr


@pytest.mark.slow
def test_interrupted_load_leaves_no_lava_worker(tmp_path):
    """SIGINT during a long run: the loader stops its runtime (exit 130) and no forked worker outlives it."""
    import signal
    import time

    pytest.importorskip("lava")
    net = traversal_network(3, 2, levels=8)
    bundle = export(net, tmp_path / "uniq-bundle-dir", training=loihi2_training(net)).parent
    np.savez(tmp_path / "stim.npz", contacts=np.zeros((1, 200000, 3), bool))
    p = subprocess.Popen([sys.executable, str(bundle / "load_bundle.py"), str(bundle), "--stimulus",
                          str(tmp_path / "stim.npz"), "--steps", "200000", "--out", str(tmp_path / "o.npz")],
                         stderr=subprocess.PIPE, text=True)
    time.sleep(15)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err[-2000:]
    time.sleep(2)
    left = subprocess.run(["pgrep", "-f", str(bundle)], capture_output=True, text=True).stdout.split()
    assert left == [], left


@pytest.mark.parametrize("net, fragment", [
    (lambda: Network((LIF("big", 128 * 8192 + 1, du=1.0, dv=1.0, vth=1.0),)), "cores_per_chip"),
    (lambda: Network((LIF("hub", 1, du=1.0, dv=1.0, vth=1.0),), (SpikeInput("in", 140_000),),
                     (Projection("p", "in", "hub", "all_to_all", 1e-4),)), "population 'hub': fan-in 140000"),
    (lambda: Network((LIF("loud", 1, du=1.0, dv=1.0, vth=1.0),), (SpikeInput("in", 2),),
                     (Projection("p", "in", "loud", "all_to_all", 1e8),)), "population 'loud'.*weight_bits"),
    (lambda: Network((LIF("slow", 1, du=1.0, dv=1.0, vth=1.0),), (SpikeInput("in", 1),),
                     (Projection("p", "in", "slow", "all_to_all", 1.0, delay=65),)), "max_delay_steps"),
])
def test_over_limit_network_fails_export_naming_the_limit(tmp_path, net, fragment):
    with pytest.raises(RankorderError, match=fragment):
        export(net(), tmp_path / "out")
    assert not (tmp_path / "out" / "manifest.json").exists()
