"""RankOrderLM: STDP and lambda learned in training, normalised alignment evidence, the leak, the latency rule."""

import io

import numpy as np
import pytest
import torch
from tbp.monty.frameworks.models.evidence_matching.learning_module import EvidenceGraphLM

from rankorder.algorithm import alignment, learn_weights
from rankorder.algorithm.scoring import log_likelihood, normalised_weights
from rankorder.errors import RankorderError
from rankorder.monty import features as F
from rankorder.monty.learning import RankOrderLM
from rankorder.plasticity import STDP

N = len(F.NEURONS)


def make_lm(**kw):
    return RankOrderLM(max_match_distance=0.01, tolerances={"patch": {"rank_times": np.full(N, 0.0025)}},
                       feature_weights={"patch": {"rank_times": np.ones(N)}}, **kw)


class FakeBuffer:
    """What _update_memory reads from Monty's buffer at the end of a training episode."""

    def __init__(self, times):
        self.times = times
        self.stats = {"detected_location_rel_body": None, "detected_location_on_model": None}

    def get_all_features_on_object(self):
        return {"patch": {"rank_times": self.times}}

    def get_all_locations_on_object(self):
        return np.zeros((len(self.times), 3))

    def get_infos_for_graph_update(self):
        return {"locations": self.get_all_locations_on_object(), "features": self.get_all_features_on_object()}


def sequence(rng, order, k, jitter=0.2):
    """``k`` packets cycling through the activation patterns of ``order`` (an object's traversal), with noise."""
    return np.stack([F.packet(np.clip(order[i % len(order)] + rng.normal(0, jitter, N), 0, 1)) for i in range(k)])


def two_objects(rng):
    """Two traversals sharing two of their transitions; ``large`` has 40 packets an episode, ``small`` 6."""
    a = [rng.uniform(0, 1, N) for _ in range(4)]
    return {"small": (a[:3], 6), "large": (a, 40)}


def train(lm, monkeypatch, episodes):
    monkeypatch.setattr(lm.graph_memory, "update_memory", lambda **kw: None)
    for label, times in episodes:
        lm.buffer = FakeBuffer(times)
        lm.detected_object, lm.detected_rotation_r = label, None
        lm._update_memory()


def identify(weights: dict, seq: np.ndarray) -> str:
    names = sorted(weights)
    w = np.stack([weights[n] for n in names])
    ll = sum(log_likelihood(alignment(p, c, w)) for p, c in zip(seq[:-1], seq[1:]))
    return names[int(np.argmax(ll))]


def test_training_learns_stdp_and_lambda_which_survive_save_and_load_and_identify_each_object(monkeypatch):
    rng = np.random.default_rng(2)
    objects = two_objects(rng)
    episodes = [(label, F.silent_as_nan(sequence(rng, order, k, jitter=0.1))) for _ in range(10)
                for label, (order, k) in objects.items()]
    lm = make_lm(stdp_evidence=True, leak=True)
    train(lm, monkeypatch, episodes)
    for label in objects:  # STDP: the sum of every episode's learn_weights
        want = np.zeros((N, N))
        for lab, t in episodes:
            if lab == label:
                want = learn_weights(t[None], STDP(), want)
        assert np.allclose(lm.stdp_weights[label], want)
    # lambda moved from its initial value, by the paper's rule at a rate that can move it
    assert all(abs(lm.lambdas[o] - 0.5) > 0.02 for o in objects)
    assert len(lm.lambda_history["large"]) == sum(len(t) - 1 for lab, t in episodes if lab == "large")
    buf = io.BytesIO()
    torch.save(lm.state_dict(), buf)
    buf.seek(0)
    other = make_lm(stdp_evidence=True, leak=True)
    other.load_state_dict(torch.load(buf, weights_only=False))
    assert other.lambdas == lm.lambdas and other.lambda_for("small") == lm.lambdas["small"]
    for o in objects:
        assert np.array_equal(other.stdp_weights[o], lm.stdp_weights[o])
        assert len(other.sequences[o]) == 10
    # each object is identified from its own training sequences by normalised evidence (chance: 1/2) ...
    names = sorted(objects)
    normalised = dict(zip(names, normalised_weights(np.stack([other.stdp_weights[o] for o in names]))))
    for o in objects:
        assert np.mean([identify(normalised, t) == o for t in other.sequences[o]]) >= 0.9
    # ... while raw sums hand the short object's sequences to the object with the larger weights
    assert np.mean([identify(other.stdp_weights, t) == "small" for t in other.sequences["small"]]) <= 0.5


def test_alignment_bonus_is_the_normalised_likelihood_and_needs_its_switch(monkeypatch):
    monkeypatch.setattr(EvidenceGraphLM, "_update_possible_matches", lambda self, ctx, query: None)
    rng = np.random.default_rng(2)
    seq = F.silent_as_nan(sequence(rng, [rng.uniform(0, 1, N) for _ in range(2)], 2, jitter=0))
    weights = {"duck": learn_weights(seq[None]), "mug": 5 * learn_weights(seq[::-1][None])}
    ll = log_likelihood(alignment(seq[0], seq[1], normalised_weights(np.stack([weights["duck"], weights["mug"]]))))
    for on in (True, False):
        lm = make_lm(stdp_evidence=on)
        lm.stdp_weights = weights
        lm.get_all_known_object_ids = lambda: ["mug", "duck"]
        for t in seq:
            lm._update_possible_matches(None, [{"patch": {"rank_times": np.nan_to_num(t, nan=F.TAU_BASE),
                                                          "packet_step": 1.0}}])
        if on:  # the seen order wins although the other object's weights are five times larger
            assert lm.bonus == pytest.approx({"duck": np.exp(ll[0]), "mug": np.exp(ll[1])})
            assert lm.bonus["duck"] > lm.bonus["mug"]
        else:
            assert lm.bonus == {}


def test_leak_sets_lambda_as_past_weight_only_when_switched_on(monkeypatch):
    seen = {}

    def stock_update(self, features, displacement, graph_id):
        seen[graph_id] = (self._displacer.past_weight, self._displacer.present_weight)

    monkeypatch.setattr(EvidenceGraphLM, "_update_evidence", stock_update)
    lm = make_lm(leak=True, initial_lambda=0.3)
    lm.lambdas = {"a": 0.8, "b": 0.25}
    for g in ("a", "b", "unknown"):
        lm._update_evidence({}, None, g)
    assert seen == {"a": (0.8, pytest.approx(0.2)), "b": (0.25, 0.75), "unknown": (0.3, 0.7)}
    seen.clear()
    lm = make_lm(leak=False)
    lm.lambdas = {"a": 0.8}
    lm._update_evidence({}, None, "a")
    assert seen == {"a": (1, 1)}  # Monty's own weights


def test_latency_rule_decodes_length_from_step_timing_keeps_jumps_and_decides_once_per_step():
    lm = make_lm(displacement="latency", jump_factor=3.0)
    d = np.array([0.003, 0.004, 0.0])   # 5 mm
    lm.step = 1
    assert np.allclose(lm._rewrite_displacement(d), d)     # no speed estimate yet: sensed, and it is learned
    assert lm._speed() == pytest.approx(0.005)
    lm.step = 3                                            # two steps since: 2 x 5 mm
    short = np.array([0.0, 0.002, 0.0])
    assert np.allclose(lm._rewrite_displacement(short), [0.0, 0.010, 0.0])
    assert np.allclose(lm._rewrite_displacement(short), [0.0, 0.010, 0.0])  # a second object, same step
    assert lm.path_steps == 3.0 and lm.path_length == pytest.approx(0.007)
    lm.step = 4
    jump = np.array([0.05, 0.0, 0.0])                      # 50 mm > 3 x the decoded length
    assert np.array_equal(lm._rewrite_displacement(jump), jump) and lm.jumps == 1
    assert lm.path_steps == 3.0                            # a jump does not enter the speed
    lm.step = 5
    assert np.allclose(lm._rewrite_displacement(d), d / 0.005 * 0.007 / 3)
    assert make_lm(displacement="sensed")._rewrite_displacement(d) is d
    with pytest.raises(RankorderError, match="displacement"):
        make_lm(displacement="teleport")


def test_the_learning_module_pickles_as_monty_saves_it_with_the_config():
    import pickle

    lm = make_lm(displacement="latency", leak=True, stdp_evidence=True)
    lm.stdp_weights = {"mug": np.eye(N)}
    assert np.array_equal(pickle.loads(pickle.dumps(lm)).stdp_weights["mug"], np.eye(N))
