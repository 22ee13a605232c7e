"""Brian2 backend specifics: settings, chunked runs, per-trial biases, caches, the registry and `rankorder backends`."""

import numpy as np
import pytest

from rankorder import backends
from rankorder.backends.numpy import BACKEND as REFERENCE
from rankorder.errors import RankorderError
from rankorder.conformance import scenarios
from rankorder.conformance.matrix import run_all
from tests.conformance.compare import assert_exact

brian2 = pytest.importorskip("brian2")
B2 = backends.get("brian2")


def _no_history(runs):
    return [dict(r, record_weights=False) for r in runs]


@pytest.mark.parametrize("bad, fragment", [
    ({"target": "gpu"}, "target must be one of"),
    ({"speed": 1}, "takes settings"),
    ({"target": "numpy", "chunk_steps": 0}, "chunk_steps must be a positive integer"),
])
def test_bad_settings(bad, fragment):
    net, _ = scenarios.single_lif()
    with pytest.raises(RankorderError, match=fragment):
        B2.compile(net, **bad)


def test_bad_run_arguments():
    net, runs = scenarios.stdp_pairs()
    c = B2.compile(net, target="numpy")
    with pytest.raises(RankorderError, match="steps must be a positive integer"):
        c.run(0)
    two = {k: np.concatenate([v, v]) for k, v in runs[0]["stimulus"].items()}
    with pytest.raises(RankorderError, match="learning runs take one trial"):
        c.run(40, two, learning=True)
    with pytest.raises(RankorderError, match="not a plastic projection"):
        c.set_weights({"t": np.zeros((2, 2))})


def test_chunks_per_trial_bias_and_weight_history_numpy_target():
    """A run cut into 15-step chunks, trials with different biases, and weights recorded every step."""
    net, runs = scenarios.stdp_pairs()
    ref = REFERENCE.compile(net)
    got = B2.compile(net, target="numpy", chunk_steps=15)
    for r in runs:
        a, b = ref.run(**r), got.run(**r)
        assert_exact(a, b, "stdp_pairs chunked")
    hist_ref, hist_got = ref.run(**runs[0]).weight_history, got.run(**runs[0]).weight_history
    np.testing.assert_allclose(hist_got["w"], hist_ref["w"], rtol=1e-9, atol=1e-12)
    assert np.ptp(hist_ref["w"][:, 0, 0]) > 0  # the history really moves
    net, runs = scenarios.delays_and_inhibition()
    bias = {"b": np.array([[0.0, 0.05], [0.3, 0.0], [0.0, 0.05]])}  # trial 1 differs
    a = REFERENCE.compile(net).run(**runs[0], bias=bias)
    b = B2.compile(net, target="numpy", chunk_steps=50).run(**runs[0], bias=bias)
    assert_exact(a, b, "per-trial bias")
    assert a.counts("b")[1].sum() != a.counts("b")[0].sum()  # the biases matter


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["delays_and_inhibition", "stdp_pairs"])
def test_standalone_chunk_boundaries(scenario):
    """State, delayed spikes and learning carried across executions of the standalone binary."""
    net, runs = scenarios.ALL[scenario]()
    runs = _no_history(runs)
    refs = run_all(REFERENCE, {}, net, runs)
    gots = run_all(B2, {"target": "cpp_standalone", "chunk_steps": 16}, net, runs)
    for r, g in zip(refs, gots):
        assert_exact(r, g, f"{scenario} in 16-step chunks")


def test_standalone_build_lives_in_the_project_cache():
    net, runs = scenarios.single_lif()
    c = B2.compile(net, target="cpp_standalone")
    project = c._bins[False].project
    root = _cache_root()
    assert root in project.parents and (project / "main").exists()
    again = B2.compile(net, target="cpp_standalone")  # the same network: the cached binary
    assert again._bins[False].project == project and again._bins[False].cached
    assert_exact(c.run(**runs[0]), again.run(**runs[0]), "cached binary")


def _cache_root():
    from rankorder.backends.brian2.simulator import cache_root

    return cache_root() / "brian2"


def _resting():
    """Populations at rest most of the time (no bias): a delay-2 path into a refractory population, a periodic
    reset, STDP learned, then frozen over three trials with spikes at the trial boundaries, then learned again
    (the traces a frozen run leaves must not reach the next one)."""
    from rankorder.model import LIF, STDP, Network, Projection, SpikeInput

    stdp = STDP(A_plus=0.1, A_minus=0.12, tau_plus=0.004, tau_minus=0.006, w_min=0.0, w_max=0.8)
    net = Network((LIF("a", 2, du=1.0, dv=1.0, vth=0.5),
                   LIF("r", 2, du=0.5, dv=0.3, vth=0.6, refractory=4),
                   LIF("z", 2, du=1.0, dv=0.5, vth=0.9, reset_interval=6, reset_offset=1),
                   LIF("p", 2, du=1.0, dv=1.0, vth=0.5)),
                  (SpikeInput("in", 2),),
                  (Projection("ar", "in", "a", "one_to_one", 1.0),
                   Projection("late", "in", "r", "one_to_one", 1.0, delay=2),
                   Projection("az", "a", "z", "all_to_all", 0.6),
                   Projection("w", "a", "p", "all_to_all", 0.3, plasticity=stdp),
                   Projection("t", "in", "p", "one_to_one", 0.3)))
    spikes = [(1, 0), (2, 1), (3, 0), (12, 0), (13, 0), (14, 1), (27, 1), (38, 0), (39, 1)]
    learn = {"in": _raster(40, 2, spikes)}
    frozen = {"in": _raster(40, 2, spikes + [(0, 0), (0, 1)], trials=3)}
    frozen["in"][1:, 30:] = False  # trials 1 and 2 end quietly: their neurons rest across the boundary
    return net, [dict(steps=40, stimulus=learn, learning=True), dict(steps=40, stimulus=frozen),
                 dict(steps=40, stimulus=learn, learning=True)]


def _raster(steps, n, spikes, trials=1):
    r = np.zeros((trials, steps, n), dtype=bool)
    for k, i in spikes:
        r[:, k, i] = True
    return r


def test_neurons_at_rest_are_skipped_and_change_nothing():
    """Neurons whose update would leave them unchanged are not updated: the spikes and weights are the
    reference's, and such neurons exist at the end of a frozen run."""
    net, runs = _resting()
    ref = REFERENCE.compile(net)
    got = B2.compile(net, target="numpy", chunk_steps=25)
    for k, r in enumerate(runs):
        a, b = ref.run(**r), got.run(**r)
        assert_exact(a, b, f"resting run {k}")
        assert all(len(s) for s in a.spikes.values()), "every population spikes"
        if k == 1:
            resting = ~np.asarray(got._build.group.act[:])
            assert resting.sum() >= 4, resting  # a, z and p (not r: u = 0.5^n) rest at the frozen run's end


@pytest.mark.slow
def test_neurons_at_rest_standalone():
    net, runs = _resting()
    refs = run_all(REFERENCE, {}, net, runs)
    gots = run_all(B2, {"target": "cpp_standalone", "chunk_steps": 25}, net, runs)
    for k, (r, g) in enumerate(zip(refs, gots)):
        assert_exact(r, g, f"resting run {k} on cpp_standalone in 25-step chunks")
