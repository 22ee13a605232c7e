"""The pybullet tactile benchmark: normalisation, features, misses, timing, determinism."""

import numpy as np
import pytest

from rankorder.errors import RankorderError
from rankorder.experiments import tactile


def test_object_names():
    names = tactile.object_names(9)
    assert names[:7] == tuple(tactile.MESHES) and names[7:] == ("random000", "random001")
    with pytest.raises(RankorderError, match="objects must be <="):
        tactile.object_names(2000)
    with pytest.raises(RankorderError, match="unknown tactile object 'vase'"):
        tactile.sweep_object("vase", 1, 2, np.random.default_rng(0))


def test_features_of_known_geometry():
    r = 0.3
    ang = np.linspace(0, 2 * np.pi, tactile.RING, endpoint=False)
    ring = np.stack([r * np.cos(ang), r * np.sin(ang)], -1)
    up = np.array([0.0, 0.0, 1.0])
    hit = np.ones(tactile.RING, bool)
    flat = tactile.surface_features(np.zeros(3), up, hit, np.column_stack([ring, np.zeros(6)]), r)
    assert flat == pytest.approx([1, 0, 0, 0, 0])
    dome = tactile.surface_features(np.zeros(3), up, hit, np.column_stack([ring, np.full(6, -0.05)]), r)
    assert dome[1] > 0.5 and dome[2] == 0 and dome[3] == pytest.approx(0, abs=1e-9)
    bowl = tactile.surface_features(np.zeros(3), up, hit, np.column_stack([ring, np.full(6, 0.05)]), r)
    assert bowl[2] > 0.5 and bowl[1] == 0
    # half the ring misses: a silhouette edge
    edge = tactile.surface_features(np.zeros(3), up, np.array([1, 1, 1, 0, 0, 0], bool),
                                    np.column_stack([ring, np.zeros(6)]), r)
    assert edge[3] > 0.9 and edge[0] < 0.1
    tilted = tactile.surface_features(np.zeros(3), np.array([0.0, 0.6, 0.8]), hit,
                                      np.column_stack([ring, -0.75 * ring[:, 1]]), r)
    assert tilted[4] == pytest.approx(0.2) and tilted[0] == pytest.approx(1.0)


def test_sweeps_are_deterministic_normalised_and_timed():
    a = tactile.sweep_object("mug", 6, 5, np.random.default_rng(3))
    b = tactile.sweep_object("mug", 6, 5, np.random.default_rng(3))
    assert np.array_equal(a.features, b.features) and np.array_equal(a.onsets, b.onsets)
    assert a.features.shape == (6, 5, 5) and np.all((a.features >= 0) & (a.features <= 1))
    assert np.all(np.diff(a.onsets, axis=1) > 0)
    for name in ("mug", "random000"):  # metres vs ~7-unit meshes: both normalised to SIZE
        t = tactile.sweep_object(name, 20, 6, np.random.default_rng(0))
        assert np.all(np.abs(t.locations) <= tactile.SIZE / 2 + 1e-6)
        span = t.locations.reshape(-1, 3).max(0) - t.locations.reshape(-1, 3).min(0)
        assert span[:2].max() > 0.4 * tactile.SIZE


def test_onsets_follow_the_surface_so_latency_overestimates_planar_moves():
    sensor = tactile.Sensor(velocity_noise=0.0)
    t = tactile.sweep_object("soccerball", 10, 6, np.random.default_rng(1), sensor)
    travelled = np.diff(t.onsets, axis=1) * sensor.velocity
    planar = np.linalg.norm(np.diff(t.locations[..., :2], axis=1), axis=-1)
    assert np.all(travelled >= planar - 1e-6)
    assert np.mean(travelled - planar) > 0.01  # a curved surface: path longer than the planar displacement


def test_shapes_give_different_features():
    ball = tactile.sweep_object("soccerball", 10, 6, np.random.default_rng(0)).features.mean((0, 1))
    lego = tactile.sweep_object("lego", 10, 6, np.random.default_rng(0)).features.mean((0, 1))
    assert ball[1] > lego[1] + 0.1   # convexity
    assert lego[0] > ball[0] + 0.1   # flatness


def test_direction_sectors_and_too_many_contacts():
    t = tactile.sweep_object("torus", 8, 3, np.random.default_rng(0), directions=[(0.0, 0.5), (3.0, 3.5)])
    th = t.directions[:, 0]
    assert np.all(((th >= 0) & (th <= 0.5)) | ((th >= 3.0) & (th <= 3.5)))
    with pytest.raises(RankorderError, match="'mug' gives fewer than k=40 contacts"):
        tactile.sweep_object("mug", 2, 40, np.random.default_rng(0))
    with pytest.raises(RankorderError, match="spacing must be a multiple"):
        tactile.Sensor(spacing=0.65)
