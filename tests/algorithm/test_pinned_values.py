"""Hand-computed values where a plausible slip (a swapped factor, a flipped tie, a floor) changes the result."""

import numpy as np
import pytest

from rankorder.algorithm import AdaptiveEvidenceAccumulator, SpikeEncoder, TemporalClassifier, accumulate
from rankorder.model import LatencyInput, latency_raster


def test_accumulator_update_weights_history_by_lambda():
    """lambda = 0.8: E <- 0.2 p + 0.8 E. Swapping lambda and 1 - lambda gives [0.2, 0.8] at the second step."""
    acc = AdaptiveEvidenceAccumulator(2, initial_lambda=0.8)
    assert acc.update(np.log([0.6, 0.4])) == pytest.approx([0.6, 0.4])
    # 0.2 [0.1, 0.9] + 0.8 [0.6, 0.4] = [0.5, 0.5]
    assert acc.update(np.log([0.1, 0.9])) == pytest.approx([0.5, 0.5])
    # 0.2 [0.3, 0.7] + 0.8 [0.5, 0.5] = [0.46, 0.54]
    assert acc.update(np.log([0.3, 0.7])) == pytest.approx([0.46, 0.54])


def test_batched_accumulate_uses_per_class_lambda_on_history():
    """lambda = [0.8, 0.2]: step 1 gives [0.2 * 0.6, 0.8 * 0.4] / 0.44 = [3/11, 8/11]; then, unnormalised,
    [0.2 * 0.5 + 0.8 * 3/11, 0.8 * 0.5 + 0.2 * 8/11] (the swap would give [6/7, 1/7] at step 1)."""
    ll = np.log([[[0.6, 0.4], [0.5, 0.5]]])
    out = accumulate(ll, np.array([0.8, 0.2]))
    assert out[0, 0] == pytest.approx([3 / 11, 8 / 11])
    second = np.array([0.2 * 0.5 + 0.8 * 3 / 11, 0.8 * 0.5 + 0.2 * 8 / 11])
    assert out[0, 1] == pytest.approx(second / second.sum())
    scalar = accumulate(ll, 0.8)
    acc = AdaptiveEvidenceAccumulator(2, initial_lambda=0.8)
    np.testing.assert_allclose(np.stack([acc.update(s) for s in ll[0]]), scalar[0], rtol=1e-12)


def test_temporal_classifier_breaks_ties_towards_the_lowest_class():
    """Two classes trained on the same traversals have the same weights: every score ties."""
    x = np.tile(np.array([[0.9, 0.2, 0.1], [0.2, 0.8, 0.2], [0.1, 0.2, 0.9]]), (4, 1, 1))
    clf = TemporalClassifier().fit(x, [5, 3, 5, 3], np.arange(3) * 0.02)
    s = clf.scores(x[:1], np.arange(3) * 0.02)
    assert s[0, 0] == s[0, 1]
    assert clf.predict(x[:2], np.arange(3) * 0.02).tolist() == [3, 3]


def test_latency_raster_puts_the_encoder_example_on_rounded_steps():
    """encode([0.2, 0.9, 0.1, 0.7]) = {1: 0, 3: 3.33 ms, 0: 6.67 ms}; at dt = 1 ms: steps 0, 3 and 7 (floor: 6)."""
    x = np.array([0.2, 0.9, 0.1, 0.7])
    assert list(SpikeEncoder().encode(x)) == [1, 3, 0]
    raster = latency_raster(LatencyInput("c", 4), x[None, None], 0.001)
    on = {int(i): int(k) for k, i in np.argwhere(raster[0])}
    assert on == {1: 0, 3: 3, 0: 7}


def test_normalised_weights_divide_each_object_by_its_frobenius_norm():
    from rankorder.algorithm.scoring import alignment, normalised_weights

    w = np.array([[[3.0, 4.0], [0.0, 0.0]], [[0.0, 0.0], [0.0, 0.0]], [[0.0, 30.0], [0.0, 40.0]]])
    n = normalised_weights(w)
    assert np.allclose(n[0], [[0.6, 0.8], [0.0, 0.0]]) and np.all(n[1] == 0)  # an empty model stays empty
    assert np.allclose(n[2], [[0.0, 0.6], [0.0, 0.8]])
    # the same transition pattern at ten times the mass scores the same once normalised
    prev, cur = np.array([0.0, np.nan]), np.array([np.nan, 0.001])
    raw = alignment(prev, cur, np.stack([w[0], 10 * w[0]]))
    assert raw[1] == 10 * raw[0] and np.allclose(alignment(prev, cur, normalised_weights(np.stack([w[0], 10 * w[0]]))),
                                                 [0.8, 0.8])


def test_latency_displacement_is_speed_times_interval_along_each_move():
    """v = 10, intervals 0.1 s and 0.25 s along 0 and 120 degrees: moves (1, 0) and 2.5 (-1/2, sqrt(3)/2), summed
    from the first contact to (0, 0), (1, 0), (-0.25, 2.165). A factor on the decoded length (1.5 gives
    (1.5, 0) at the second contact) or a swapped cos / sin moves these points."""
    from rankorder.algorithm import LatencyDecoder
    from rankorder.experiments.methods import latency_displacement
    from rankorder.experiments.tasks import Traversals

    steps = LatencyDecoder(10.0).decode_displacement([0.1, 0.25], [0.0, 2 * np.pi / 3])
    np.testing.assert_allclose(steps, [[1.0, 0.0, 0.0], [-1.25, 2.5 * np.sqrt(3) / 2, 0.0]], atol=1e-12)
    trav = Traversals(features=np.zeros((1, 3, 2)), locations=np.zeros((1, 3, 3)), onsets=np.array([[0.0, 0.1, 0.35]]),
                      directions=np.array([[0.0, 2 * np.pi / 3]]), labels=np.zeros(1, int),
                      arrangement=np.zeros(1, int), velocity=10.0)
    np.testing.assert_allclose(latency_displacement(trav)[0], [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0],
                                                               [-0.25, 2.5 * np.sqrt(3) / 2, 0.0]], atol=1e-12)
