import numpy as np
import pytest

from rankorder.algorithm import (AdaptiveEvidenceAccumulator, DenseBaseline, ExplorationStep, OrderedDenseBaseline,
                                 TemporalClassifier, accumulate, learn_weights, log_likelihood, score,
                                 stdp_update, stdp_window)
from rankorder.synthetic import FEATURES, TRAVERSAL_OBJECTS, onsets
from rankorder.plasticity import STDP


def test_stdp_window_signs_and_magnitudes():
    assert stdp_update(0.0, 0.0, 0.010) == pytest.approx(0.01 * np.exp(-0.5))
    assert stdp_update(0.0, 0.010, 0.0) == pytest.approx(-0.01 * np.exp(-0.5))
    assert stdp_update(0.3, 0.005, 0.005) == 0.3
    assert stdp_window(np.nan) == 0.0
    assert stdp_window(1e-9) == pytest.approx(0.01, rel=1e-6)
    w = stdp_window(np.array([-0.04, -0.01, 0.01, 0.04]))
    assert list(np.sign(w)) == [-1, -1, 1, 1]
    assert abs(w[1]) > abs(w[0]) and w[2] > w[3]


def test_learn_weights_equals_pairwise_updates():
    rng = np.random.default_rng(1)
    times = np.where(rng.random((4, 3, 5)) < 0.2, np.nan, rng.random((4, 3, 5)) * 0.01)
    W = np.zeros((5, 5))
    for tr in times:
        for t in range(1, 3):
            for i in range(5):
                for j in range(5):
                    if not (np.isnan(tr[t - 1, i]) or np.isnan(tr[t, j])):
                        W[i, j] = stdp_update(W[i, j], tr[t - 1, i], tr[t, j])
    assert learn_weights(times) == pytest.approx(W)


def test_dense_sums_identical_section_4_2():
    a = np.stack([FEATURES[c] for c in "SCE"]).sum(0)
    b = np.stack([FEATURES[c] for c in "ECS"]).sum(0)
    assert a == pytest.approx([1.2, 1.2, 1.2]) and b == pytest.approx([1.2, 1.2, 1.2])
    x = np.stack([o.features() for o in TRAVERSAL_OBJECTS])
    # identical sums: the order-blind baseline cannot separate them, the ordered one can
    assert (DenseBaseline().fit(x, [0, 1]).predict(x) == [0, 0]).all()
    assert (OrderedDenseBaseline().fit(x, [0, 1]).predict(x) == [0, 1]).all()


def test_temporal_classifier_separates_clean_traversals():
    x = np.stack([o.features() for o in TRAVERSAL_OBJECTS])
    clf = TemporalClassifier().fit(x, [0, 1], onsets(3))
    assert list(clf.predict(x, onsets(3))) == [0, 1]
    assert not np.allclose(clf.weights_[0], clf.weights_[1])


def test_accumulator_normalises_and_clips_lambda():
    acc = AdaptiveEvidenceAccumulator(3, initial_lambda=0.5, alpha=0.5)
    e = acc.update(np.log([0.2, 0.5, 0.3]))
    assert e.sum() == pytest.approx(1.0) and acc.best_hypothesis == 1
    e = acc.update(np.log([0.9, 0.05, 0.05]))
    assert e == pytest.approx([0.55, 0.275, 0.175])
    for _ in range(10):
        acc.adapt_lambda(0, 0.0)
    assert acc.lambdas[0] == 1.0
    for _ in range(10):
        acc.adapt_lambda(0, 1.0)
    assert acc.lambdas[0] == 0.0


def test_batched_accumulate_matches_class():
    ll = log_likelihood(np.random.default_rng(0).random((4, 3)))
    acc = AdaptiveEvidenceAccumulator(3, initial_lambda=0.3)
    for row in ll:
        acc.update(row)
    assert accumulate(ll, 0.3)[-1] == pytest.approx(acc.evidence)


def test_log_likelihood_of_zero_and_negative_scores_is_finite():
    ll = log_likelihood(np.array([0.0, -1.0, 2.0]))
    assert np.all(np.isfinite(ll)) and np.exp(ll).sum() == pytest.approx(1.0)
    assert np.argmax(ll) == 2 and ll[0] == ll[1]


def test_score_on_dict_packets():
    W = np.zeros((2, 3, 3))
    W[0, 0, 1] = 1.0
    W[1, 1, 0] = 1.0
    ll = score({0: 0.0}, {1: 0.005}, W)
    assert np.argmax(ll) == 0


@pytest.mark.parametrize("call, fragment", [
    (lambda: AdaptiveEvidenceAccumulator(0), "n_classes"),
    (lambda: AdaptiveEvidenceAccumulator(2, initial_lambda=1.5), "initial_lambda"),
    (lambda: AdaptiveEvidenceAccumulator(2, alpha=-0.1), "alpha"),
    (lambda: AdaptiveEvidenceAccumulator(2).adapt_lambda(0, 1.2), "prediction_error"),
    (lambda: AdaptiveEvidenceAccumulator(2).adapt_lambda(5, 0.2), "class_idx"),
    (lambda: AdaptiveEvidenceAccumulator(2).update([0.0]), "log_likelihood_obs"),
    (lambda: TemporalClassifier().fit(np.zeros((0, 3, 3)), [], onsets(3)), "at least one class"),
    (lambda: TemporalClassifier().fit(np.zeros((2, 1, 3)), [0, 1], onsets(1)), "at least 2 contacts"),
    (lambda: TemporalClassifier().fit(np.zeros((2, 0, 3)), [0, 1], onsets(0)), "at least 2 contacts"),
    (lambda: TemporalClassifier(timing="sideways"), "timing"),
    (lambda: DenseBaseline().fit(np.zeros((2, 0, 3)), [0, 1]), "at least one contact"),
    (lambda: STDP(tau_plus=0), "tau_plus"),
])
def test_bad_arguments(call, fragment):
    with pytest.raises(ValueError, match=fragment):
        call()


def test_exploration_step_decodes_learns_and_scores():
    x = np.stack([o.features() for o in TRAVERSAL_OBJECTS])
    clf = TemporalClassifier().fit(x, [0, 1], onsets(3))
    explorer = ExplorationStep(clf.weights_)
    first = explorer.step(x[0, 0], onset=0.0, direction=0.0)
    assert first["displacement"] is None and first["log_lik"] is None
    second = explorer.step(x[0, 1], onset=0.020, direction=np.pi)
    assert second["displacement"] == pytest.approx([-0.020, 0.0, 0.0], abs=1e-12)
    best = explorer.accumulator.best_hypothesis
    assert second["prediction_error"] == pytest.approx(1.0 - np.exp(second["log_lik"][best]))
    assert best == 0 and second["prediction_error"] < 0.5  # S -> C is object A's transition
    assert explorer.step(x[0, 2], onset=0.040)["best"] == 0
    before = explorer.weights.copy()
    explorer.step(x[0, 0], onset=0.060, learn_class=1)
    assert not np.allclose(before[1], explorer.weights[1]) and np.allclose(before[0], explorer.weights[0])
