"""Task generators: families, arrangements, traversals and the noise models."""

import numpy as np
import pytest

from rankorder.errors import RankorderError
from rankorder.experiments import methods as M
from rankorder.experiments import tasks


def test_family_is_deterministic_for_a_seed_and_differs_across_seeds():
    a, b, c = (tasks.make_family(12, seed=s) for s in (4, 4, 5))
    assert np.array_equal(a.symbols, b.symbols) and np.array_equal(a.positions, b.positions)
    assert np.array_equal(a.prototypes, b.prototypes)
    assert not np.array_equal(a.symbols, c.symbols)


def test_family_size_is_capped_at_ycb_size():
    assert tasks.make_family(77).symbols.shape[0] == 77
    with pytest.raises(RankorderError, match="n_objects must be <= 77, got 78"):
        tasks.make_family(78)


def test_prototypes_differ_in_rank_order_not_in_total():
    p = tasks.prototypes(7, 4, np.random.default_rng(0))
    orders = {tuple(np.argsort(-row)) for row in p}
    assert len(orders) == 7
    assert np.allclose(p.sum(1), p.sum(1)[0])
    with pytest.raises(RankorderError, match="alphabet must be <= 6"):
        tasks.prototypes(7, 3, np.random.default_rng(0))


def test_arrangement_family_shares_one_multiset_and_keeps_parts():
    fam = tasks.arrangement_family(n_classes=3, parts=3, part_length=2, seed=1)
    assert fam.symbols.shape == (3 * 6, 6)
    assert len(set(map(tuple, np.sort(fam.symbols, axis=1)))) == 1  # identical feature multiset
    for c in range(3):
        chunks = {frozenset(tuple(r) for r in s.reshape(3, 2)) for s in fam.symbols[fam.labels == c]}
        assert len(chunks) == 1  # the same ordered parts, rearranged
    assert sorted(set(fam.arrangement.tolist())) == list(range(6))


def test_traversal_onsets_are_path_length_over_velocity():
    fam = tasks.make_family(5, arrangement="jitter", seed=2)
    tr = tasks.traverse(fam, np.arange(5), 6, np.random.default_rng(0), velocity=4.0, velocity_noise=0.0)
    step = np.linalg.norm(np.diff(tr.locations, axis=1), axis=-1)
    assert np.allclose(np.diff(tr.onsets, axis=1), step / 4.0)
    assert np.all(np.diff(tr.onsets, axis=1) > 0)
    # the LatencyDecoder recovers the true displacement on straight, exact-speed moves
    assert np.allclose(M.latency_displacement(tr), tr.locations - tr.locations[:, :1])


def test_latency_matcher_decides_as_the_coordinate_matcher_when_the_speed_is_exact():
    """Straight moves at the commanded speed, in the x-y plane: the timing-decoded displacement is the true one,
    so ``latency`` (fed the LatencyDecoder) and ``monty`` (fed the coordinates) decide alike, trial by trial. A
    decoded length off by any factor (1.5 anywhere between the decoder and the matcher) breaks it."""
    fam = tasks.make_family(8, arrangement="jitter", seed=2)
    rng = np.random.default_rng(0)
    train = tasks.traverse(fam, np.repeat(np.arange(8), 10), 6, rng, velocity_noise=0.0)
    test = tasks.traverse(fam, np.repeat(np.arange(8), 20), 6, rng, velocity_noise=0.0)
    assert np.all(test.locations[..., 2] == 0)
    latency, monty = (M.decide(m, train, test)["pred"] for m in ("latency", "monty"))
    assert np.array_equal(latency, monty)
    assert np.mean(latency == test.labels) > 0.8  # 0.88 measured: the matcher works, not chance (1/8)


def test_velocity_noise_breaks_the_decoder_by_the_speed_error():
    fam = tasks.make_family(5, arrangement="line", seed=2)
    tr = tasks.traverse(fam, np.arange(5), 6, np.random.default_rng(0), velocity_noise=0.3)
    err = np.abs(M.latency_displacement(tr) - (tr.locations - tr.locations[:, :1]))
    assert err.max() > 0.1


def test_grid_layout_turns_and_circle_wraps():
    pos = tasks.layout("grid", 9, 1.0, np.random.default_rng(0))
    assert pos[:3, 0].tolist() == [0, 1, 2] and pos[3:6, 0].tolist() == [2, 1, 0]
    fam = tasks.make_family(3, length=8, arrangement="circle", seed=0)
    tr = tasks.traverse(fam, np.zeros(50, int), 8, np.random.default_rng(1))
    assert fam.closed and np.all(np.diff(tr.onsets, axis=1) > 0)
    with pytest.raises(RankorderError, match="arrangement must be one of"):
        tasks.layout("spiral", 4, 1.0, np.random.default_rng(0))


def test_coordinate_noise_has_the_requested_spread():
    fam = tasks.make_family(10, seed=0)
    tr = tasks.traverse(fam, np.repeat(np.arange(10), 50), 8, np.random.default_rng(0))
    noisy = tasks.coordinate_noise(tr, 2.0, np.random.default_rng(1))
    assert np.std(noisy.sensed - tr.locations) == pytest.approx(2.0, rel=0.05)
    assert np.array_equal(noisy.locations, tr.locations)
    assert np.array_equal(tasks.coordinate_noise(tr, 0.0, np.random.default_rng(1)).coords, tr.locations)
    with pytest.raises(RankorderError, match="sigma"):
        tasks.coordinate_noise(tr, -1.0, np.random.default_rng(1))


def test_take_and_bad_k():
    fam = tasks.make_family(3, length=6, seed=0)
    tr = tasks.traverse(fam, np.arange(3), 6, np.random.default_rng(0))
    t4 = tr.take(4)
    assert t4.features.shape[1] == 4 and t4.directions.shape[1] == 3
    with pytest.raises(RankorderError, match="k must be <= 6"):
        tr.take(7)
    with pytest.raises(RankorderError, match="k must be <= 6"):
        tasks.traverse(fam, np.arange(3), 7, np.random.default_rng(0))
