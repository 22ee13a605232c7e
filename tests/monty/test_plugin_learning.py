"""RankOrderLM: STDP in _update_memory, causal-alignment evidence, lambda as past/present weight, state_dict."""

import io

import numpy as np
import pytest
import torch
from tbp.monty.frameworks.models.evidence_matching.learning_module import EvidenceGraphLM

from rankorder.algorithm import alignment, learn_weights
from rankorder.plasticity import STDP
from rankorder.algorithm.scoring import log_likelihood
from rankorder.errors import RankorderError
from rankorder.monty import features as F
from rankorder.monty.learning import RankOrderLM

N = len(F.NEURONS)


def make_lm(**kw):
    return RankOrderLM(max_match_distance=0.01, tolerances={"patch": {"rank_times": np.full(N, 0.0025)}},
                       feature_weights={"patch": {"rank_times": np.ones(N)}}, **kw)


class FakeBuffer:
    """What _update_memory reads from Monty's buffer at the end of a training episode."""

    def __init__(self, times, steps, locations):
        self.times, self.steps, self.locations = times, steps, locations
        self.stats = {"detected_location_rel_body": None, "detected_location_on_model": None}

    def get_all_features_on_object(self):
        return {"patch": {"rank_times": self.times, "packet_step": self.steps}}

    def get_all_locations_on_object(self):
        return self.locations

    def get_infos_for_graph_update(self):
        return {"locations": self.locations, "features": self.get_all_features_on_object()}


def packets(rng, k):
    return np.stack([F.packet(rng.uniform(0, 1, N)) for _ in range(k)])


def test_update_memory_adds_the_episodes_stdp_weights_to_the_labelled_object(monkeypatch):
    rng = np.random.default_rng(1)
    lm = make_lm()
    stored = []
    monkeypatch.setattr(lm.graph_memory, "update_memory", lambda **kw: stored.append(kw["graph_id"]))
    expected = np.zeros((N, N))
    for episode in range(3):
        times = packets(rng, 6)
        locs = np.cumsum(rng.normal(0, 0.003, (6, 3)), axis=0)
        steps = np.array([1.0, 3, 4, 7, 9, 10])
        lm.buffer = FakeBuffer(times, steps, locs)
        lm.detected_object, lm.detected_rotation_r = "mug", None
        lm._update_memory()
        expected = learn_weights(F.silent_as_nan(times)[None], STDP(), expected)
    assert stored == ["mug"] * 3  # Monty's own graph update still runs
    assert np.allclose(lm.stdp_weights["mug"], expected)
    assert lm.velocity > 0


def test_alignment_evidence_favours_the_object_whose_transitions_were_seen():
    rng = np.random.default_rng(2)
    lm = make_lm()
    seq = packets(rng, 2)
    lm.stdp_weights = {"duck": learn_weights(F.silent_as_nan(seq)[None]),
                       "mug": learn_weights(F.silent_as_nan(seq[::-1])[None])}
    lm.get_all_known_object_ids = lambda: ["mug", "duck"]
    lm._score_packet(F.silent_as_nan(seq[0]))
    assert lm.bonus == {}  # one packet: nothing to pair yet
    lm._score_packet(F.silent_as_nan(seq[1]))
    ll = log_likelihood(alignment(F.silent_as_nan(seq[0]), F.silent_as_nan(seq[1]),
                                  np.stack([lm.stdp_weights["duck"], lm.stdp_weights["mug"]])))
    assert lm.objects == ["duck", "mug"]
    assert np.isclose(lm.bonus["duck"], np.exp(ll[0])) and lm.bonus["duck"] > lm.bonus["mug"]
    assert lm.accumulator.best_hypothesis == 0
    # the best hypothesis's lambda moved by alpha * (0.5 - prediction error)
    assert np.isclose(lm.lambda_for("duck"), 0.5 + 0.001 * (0.5 - (1 - np.exp(ll[0]))))
    assert lm.lambda_for("mug") == 0.5


def test_lambda_is_monty_past_weight_and_one_minus_lambda_its_present_weight(monkeypatch):
    lm = make_lm(initial_lambda=0.3)
    seen = {}

    def stock_update(self, features, displacement, graph_id):
        seen[graph_id] = (self._displacer.past_weight, self._displacer.present_weight)

    monkeypatch.setattr(EvidenceGraphLM, "_update_evidence", stock_update)
    lm.get_all_known_object_ids = lambda: ["a", "b"]
    lm._score_packet(np.full(N, np.nan))
    lm.accumulator.lambdas[:] = [0.8, 0.25]
    lm._update_evidence({}, None, "a")
    lm._update_evidence({}, None, "b")
    lm._update_evidence({}, None, "unknown")
    assert seen == {"a": (0.8, pytest.approx(0.2)), "b": (0.25, 0.75), "unknown": (0.3, 0.7)}


def test_latency_displacement_replaces_or_joins_the_sensed_one():
    d = np.array([0.003, 0.004, 0.0])
    for mode, want in (("sensed", d), ("latency", d / 0.005 * 0.002), ("both", (d + d / 0.005 * 0.002) / 2)):
        lm = make_lm(displacement=mode)
        lm.path_length, lm.path_steps = 0.02, 10.0  # 2 mm per sensor step
        assert np.allclose(lm._rewrite_displacement(d), want)
        assert lm._rewrite_displacement(None) is None
    with pytest.raises(RankorderError, match="displacement"):
        make_lm(displacement="teleport")


def test_state_dict_round_trips_through_torch_save():
    rng = np.random.default_rng(3)
    lm = make_lm()
    lm.learn_packets("mug", F.silent_as_nan(packets(rng, 5)))
    lm.learn_packets("duck", F.silent_as_nan(packets(rng, 4)))
    lm.path_length, lm.path_steps = 0.5, 100.0
    buf = io.BytesIO()
    torch.save(lm.state_dict(), buf)
    buf.seek(0)
    other = make_lm()
    other.load_state_dict(torch.load(buf, weights_only=False))
    assert set(other.stdp_weights) == {"mug", "duck"}
    for k in other.stdp_weights:
        assert np.array_equal(other.stdp_weights[k], lm.stdp_weights[k])
    assert other.velocity == lm.velocity == 0.005
    assert other.state_dict()["rankorder"]["path_steps"] == 100.0
