"""Loihi 2 on-chip learning: the bundle's training schedule (each phase's run-time biases, the trial order), the
learning bound w_max held by the chip's own saturation, and ``load_bundle.py --learn`` running the training on
the stock graph as the reference's fixed-point mode trains."""

import json
import subprocess
import sys

import numpy as np
import pytest

from rankorder.backends.numpy import BACKEND as REFERENCE
from rankorder.deploy.loihi2 import export
from rankorder.commands.export import loihi2_training
from rankorder.errors import RankorderError
from rankorder.synthetic import TRAVERSAL_OBJECTS, dataset
from rankorder.fixed_point import formats as F
from rankorder.fixed_point import quantise
from rankorder.model import LIF, STDP, Network, Projection, SpikeInput
from rankorder.traversal import params_of, teacher_bias, training_stimulus, traversal_network


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    net = traversal_network(3, 2, levels=4, contacts=2)
    return net, export(net, tmp_path_factory.mktemp("learn") / "B", training=loihi2_training(net)).parent


def _manifest(b):
    return json.loads((b / "manifest.json").read_text())


def _load(b, *args, cwd=None):
    return subprocess.run([sys.executable, str(b / "load_bundle.py"), str(b), *args], capture_output=True, text=True,
                          cwd=cwd, timeout=900)


def test_the_schedule_carries_every_phase_bias_and_the_class_order(small):
    """One phase per class, in class order, holding the quantised teacher biases of every population the training
    sets: teach on, the other classes' detectors silenced, flush off."""
    net, b = small
    t = _manifest(b)["training"]
    q = quantise(net)
    classes = params_of(net).n_classes
    assert t["order"] == list(range(classes)) and len(t["phases"]) == classes
    for c, phase in enumerate(t["phases"]):
        want = teacher_bias(net, c)
        assert sorted(phase["bias"]) == sorted(want) == sorted(["teach", "flush", *(f"detect_{k}" for k in
                                                                                     range(classes))])
        for name, value in want.items():
            mant, exp = q.bias_to_lava(name, np.broadcast_to(value, (net.population(name).size,)))
            assert phase["bias"][name] == {"bias_mant": mant.tolist(), "bias_exp": exp.tolist()}, (c, name)
    # the phases differ where the training does: the trained class's detectors on, the other's silenced
    d0 = [ph["bias"]["detect_0"]["bias_mant"][0] for ph in t["phases"]]
    assert d0[0] == 0 and d0[1] < 0


def test_a_network_without_a_training_schedule_has_none(tmp_path):
    net = Network((LIF("n", 2, du=1.0, dv=1.0, vth=0.5),), (SpikeInput("in", 2),),
                  (Projection("p", "in", "n", "one_to_one", 0.75),))
    assert _manifest(export(net, tmp_path / "B").parent)["training"] is None


def test_a_traversal_network_needs_its_training_phases(tmp_path):
    net = traversal_network(3, 2, levels=4, contacts=2)
    with pytest.raises(RankorderError, match=r"loihi2 bundle: a traversal network needs its training phases"):
        export(net, tmp_path / "B")
    assert not (tmp_path / "B").exists()


def _plastic(w_max: float, w0: float = 0.875) -> Network:
    """pre -> post plastic (all-to-all 1 x 1), post driven one step after every pre spike: potentiation only."""
    return Network((LIF("post", 1, du=1.0, dv=1.0, vth=0.5),), (SpikeInput("pre", 1), SpikeInput("drive", 1)),
                   (Projection("w", "pre", "post", "all_to_all", w0,
                               plasticity=STDP(A_plus=0.05, A_minus=0.0, w_max=w_max)),
                    Projection("d", "drive", "post", "one_to_one", 1.0)))


def test_w_max_a_power_of_two_is_the_mantissas_top_where_lava_saturates():
    for w_max in (2.0, 1.0, 0.25):
        q = quantise(traversal_network(3, 2, levels=4, w_max=w_max, w_init=w_max / 2)).projs["order_0"]
        assert q.w_hi == F.MAX_WEIGHT and q.gain * w_max == 256, w_max
    assert quantise(_plastic(1.0)).projs["w"].w_hi == F.MAX_WEIGHT


def test_a_w_max_the_chip_cannot_enforce_is_refused_at_export(tmp_path):
    with pytest.raises(RankorderError, match=r"plastic projection 'w': w_max = 1.5 is 192 mantissa steps, but the "
                                             r"stock LearningDense saturates learned weights at 255 only.*w_max = 2 "
                                             r"\(held at 255 steps\) or 1 would be"):
        export(_plastic(1.5, 0.5), tmp_path / "B")
    assert not (tmp_path / "B").exists()


def test_learn_with_a_stimulus_that_does_not_match_the_schedule_is_one_line(small, tmp_path):
    net, b = small
    stim, _ = training_stimulus(net, np.full((1, 2, 3), 0.5))
    np.savez(tmp_path / "S.npz", **stim)  # one trial; the schedule has two
    p = _load(b, "--learn", "--stimulus", str(tmp_path / "S.npz"), "--out", str(tmp_path / "W.npz"))
    assert p.returncode == 2 and p.stderr.strip().splitlines() == [
        "load_bundle: error: --learn: the stimulus has 1 trial(s), the bundle's training schedule 2 (class 0, "
        "class 1, in this order)"], p.stderr
    assert not (tmp_path / "W.npz").exists()


def _reference_training(net, runs, seed=0):
    c = REFERENCE.compile(net, precision="fixed", seed=seed)
    results = [c.run(steps, stim, learning=True, bias=teacher_bias(net, k)) for k, (stim, steps) in enumerate(runs)]
    return c, results


@pytest.mark.slow
def test_learn_runs_the_training_schedule_as_the_reference_trains(small, tmp_path):
    """Two training trials (one traversal per object) through the loader on the stock graph: every population's
    spikes and every learned mantissa are the reference's fixed-point training, class by class with its teacher
    biases; the teacher fires in each trial and the other class's detectors stay silent."""
    pytest.importorskip("lava")
    net, b = small
    x, y = dataset(TRAVERSAL_OBJECTS, 0.05, 1, np.random.default_rng(0), "feature")
    x = x[:, :2]
    runs = [training_stimulus(net, x[y == c]) for c in range(2)]
    np.savez(tmp_path / "S.npz", **{k: np.concatenate([r[0][k] for r in runs]) for k in runs[0][0]})
    p = _load(b, "--learn", "--stimulus", str(tmp_path / "S.npz"), "--out", str(tmp_path / "W.npz"), cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-3000:]
    got = np.load(tmp_path / "W.npz")
    c, results = _reference_training(net, runs)
    for k, r in enumerate(results):
        for pop in net.populations:
            np.testing.assert_array_equal(got[pop.name][k], r.raster(pop.name)[0], err_msg=f"{pop.name}, trial {k}")
        assert got["teach"][k].sum() > 0 and got[f"detect_{k}"][k].sum() > 0
        assert got[f"detect_{1 - k}"][k].sum() == 0 and got["flush"][k].sum() == 0
    start = {e["name"]: np.asarray(e["weights"]) for e in _manifest(b)["graph"]["projections"]}
    for pr in net.plastic_projections:
        w = got[f"weights:{pr.name}"]
        np.testing.assert_array_equal(w, c.quantised.weights_to_lava(pr.name, c.weights[pr.name]).T)
        assert not np.array_equal(w, start[pr.name]), pr.name


def test_w_max_holds_on_chip(tmp_path):
    """Potentiation past w_max: the loader's learned mantissa stops at the declared bound (255 steps, w_max held at
    the mantissa's top), as the reference's fixed point clips it, step for step."""
    pytest.importorskip("lava")
    net = _plastic(1.0)
    b = export(net, tmp_path / "B").parent
    assert [e["learning"]["w_max"] for e in _manifest(b)["graph"]["projections"] if e["learning"]] == [255]
    steps = 60
    pre = np.zeros((1, steps, 1), bool)
    pre[0, 2:steps - 2:4] = True
    stim = {"pre": pre, "drive": np.roll(pre, 1, axis=1)}
    np.savez(tmp_path / "S.npz", **stim)
    p = _load(b, "--learn", "--stimulus", str(tmp_path / "S.npz"), "--out", str(tmp_path / "W.npz"), cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-3000:]
    got = np.load(tmp_path / "W.npz")
    ref = REFERENCE.compile(net, precision="fixed")
    r = ref.run(steps, stim, learning=True, record_weights=True)
    hist = ref.quantised.weights_to_lava("w", r.weight_history["w"][:, 0, 0])
    assert hist.max() == 255 and (hist == 255).sum() > 5  # the bound is reached early and held
    np.testing.assert_array_equal(got["post"][0], r.raster("post")[0])
    assert int(got["weights:w"][0, 0]) == 255 == int(hist[-1])


def test_learn_gives_each_trial_the_biases_of_its_phase_in_the_schedules_order(tmp_path):
    """A schedule of two phases run in the order [1, 0, 1]: phase 1 lifts 'n' above threshold with its bias alone,
    phase 0 leaves the bundle's bias (0): 'n' fires in trials 0 and 2 only, every step from the first."""
    pytest.importorskip("lava")
    net = Network((LIF("n", 2, du=1.0, dv=1.0, vth=0.5), LIF("m", 1, du=1.0, dv=1.0, vth=0.5)),
                  (SpikeInput("in", 2),), (Projection("p", "in", "n", "one_to_one", 0.25),
                                           Projection("q", "in", "m", "all_to_all", 0.25)))
    b = export(net, tmp_path / "B").parent
    m = _manifest(b)
    on = quantise(net).bias_to_lava("n", np.full(2, 1.0))
    m["training"] = {"phases": [{"name": "rest", "bias": {}},
                                {"name": "lifted", "bias": {"n": {"bias_mant": on[0].tolist(),
                                                                  "bias_exp": on[1].tolist()}}}],
                     "order": [1, 0, 1]}
    (b / "manifest.json").write_text(json.dumps(m))
    np.savez(tmp_path / "S.npz", **{"in": np.zeros((3, 12, 2), bool)})
    p = _load(b, "--learn", "--stimulus", str(tmp_path / "S.npz"), "--out", str(tmp_path / "W.npz"), cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-3000:]
    got = np.load(tmp_path / "W.npz")
    assert got["n"].sum(axis=(1, 2)).tolist() == [24, 0, 24] and got["m"].sum() == 0
