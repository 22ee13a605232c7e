"""The paper's three experiments at reduced trial counts, with the accuracies they must reach."""

import pytest

from rankorder.experiments import lambda_, noise, traversal
from rankorder.experiments.common import Options


def test_traversal_separates_what_dense_cannot():
    r = traversal.run(Options(trials=60, train=20))
    assert r["temporal_accuracy"] >= 0.95
    assert 0.40 <= r["dense_accuracy"] <= 0.60
    assert r["ordered_dense_accuracy"] >= 0.95
    assert set(r["per_object"]) == {"A (S-C-E)", "B (E-C-S)"}
    assert r["paper"]["temporal_accuracy"] == 1.0


def test_traversal_is_deterministic_for_a_seed():
    a = traversal.run(Options(seed=3, trials=20, train=10))
    b = traversal.run(Options(seed=3, trials=20, train=10))
    assert a == b


def test_noise_rows_degrade_and_stay_above_dense():
    r = noise.run(Options(trials=100, train=50), repeats=3)
    acc = [row["temporal_accuracy"] for row in r["rows"]]
    assert [row["sigma"] for row in r["rows"]] == [0.0, 0.05, 0.1, 0.2, 0.35, 0.5]
    assert acc[0] == 1.0
    for a, b, row in zip(acc, acc[1:], r["rows"][1:]):
        assert b <= a + 2 * row["temporal_ci95"] + 0.01  # non-increasing within sampling error
    for row in r["rows"]:
        assert row["temporal_accuracy"] - row["dense_accuracy"] >= 0.10


def test_lambda_moves_only_as_far_as_alpha_allows():
    r = lambda_.run(Options(train=20), steps=300)
    assert r["max_reachable_change"] == pytest.approx(0.15)
    for key in ("uniform", "moderate", "complex"):
        assert 0.35 - 1e-9 <= r["lambdas"][key] <= 0.65 + 1e-9
        assert len(r["curves"][key]) == 300
        assert 0.0 <= r["mean_prediction_error"][key] <= 1.0


def test_lambda_prediction_error_comes_from_the_contacts():
    clean = lambda_.run(Options(train=10), steps=60, sigma=0.0)
    noisy = lambda_.run(Options(train=10), steps=60, sigma=0.3)
    # uniform contacts are predicted by its own model: lower error than the ambiguous ones
    assert clean["mean_prediction_error"]["uniform"] < clean["mean_prediction_error"]["moderate"]
    assert clean["mean_prediction_error"] != noisy["mean_prediction_error"]


@pytest.mark.parametrize("kwargs, fragment", [({"trials": 0}, "trials"), ({"train": -1}, "train"),
                                              ({"noise_model": "x"}, "noise_model"), ({"backend": "x"}, "backend")])
def test_bad_options(kwargs, fragment):
    with pytest.raises(ValueError, match=fragment):
        Options(**kwargs)


def test_bad_lambda_arguments():
    with pytest.raises(ValueError, match="alpha"):
        lambda_.run(Options(train=2), steps=10, alpha=3)
    with pytest.raises(ValueError, match="tail"):
        lambda_.run(Options(train=2), steps=10, tail=20)
