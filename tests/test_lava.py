"""The Lava backend beyond the conformance suite: batching, run-to-run state, learning switches, settings."""

import numpy as np
import pytest

from rankorder import backends
from rankorder.backends.numpy import BACKEND as REFERENCE
from rankorder.errors import RankorderError
from tests.conformance import scenarios
from tests.conformance.compare import assert_exact

lava = pytest.importorskip("lava")
LAVA = backends.get("lava")


def test_batches_and_repeated_runs_start_from_rest():
    """3 trials in batches of 2 (one padded), twice on one compiled network: each run equals the reference."""
    net, runs = scenarios.delays_and_inhibition()
    ref = REFERENCE.compile(net).run(**runs[0])
    compiled = LAVA.compile(net, max_batch=2)
    for _ in range(2):
        assert_exact(ref, compiled.run(**runs[0]), "batched")
    assert set(compiled._graphs) == {2}  # one graph, reused: nothing rebuilt per run


def test_learning_switch_per_projection_and_weight_history():
    net, runs = scenarios.stdp_pairs()
    run = dict(runs[0], learning={"w": False})
    ref, got = REFERENCE.compile(net).run(**run), LAVA.compile(net).run(**run)
    assert_exact(ref, got, "learning off")
    np.testing.assert_array_equal(got.weights["w"], net.projection("w").weights)
    on = dict(runs[0], learning=True)
    ref, got = REFERENCE.compile(net).run(**on), LAVA.compile(net).run(**on)
    assert not np.allclose(got.weights["w"], net.projection("w").weights)
    np.testing.assert_allclose(got.weight_history["w"], ref.weight_history["w"], rtol=1e-9, atol=1e-12)


def test_set_weights_round_trip_and_mask():
    net, runs = scenarios.stdp_pairs()
    c = LAVA.compile(net)
    w = np.full((3, 2), 0.3)
    c.set_weights({"w": w})
    np.testing.assert_array_equal(c.weights["w"], w)
    ref = REFERENCE.compile(net)
    ref.set_weights({"w": w})
    assert_exact(ref.run(**runs[1]), c.run(**runs[1]), "set_weights")
    with pytest.raises(RankorderError, match="'t' is not a plastic projection"):
        c.set_weights({"t": np.ones((2, 2))})


@pytest.mark.parametrize("settings, fragment", [({"precision": "double"}, "precision must be one of"),
                                                ({"target": "x"}, "takes settings")])
def test_bad_settings(settings, fragment):
    net, _ = scenarios.single_lif()
    with pytest.raises(RankorderError, match=fragment):
        LAVA.compile(net, **settings)


def test_fixed_point_weights_are_the_quantised_ones():
    net, runs = scenarios.stdp_pairs()
    c = LAVA.compile(net, precision="fixed")
    gain = c.quantised.projs["w"].gain
    np.testing.assert_allclose(c.weights["w"] * gain, np.rint(net.projection("w").weights * gain))
    r = c.run(**runs[0])
    assert r.settings == {"precision": "fixed"}
    np.testing.assert_allclose(r.weights["w"] * gain, np.rint(r.weights["w"] * gain), atol=1e-9)
