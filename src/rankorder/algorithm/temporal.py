"""The paper's temporal pipeline as a classifier, and its exploration step (Section 5.6)."""

from __future__ import annotations

import numpy as np

from rankorder import validation as check
from rankorder.algorithm.accumulator import AdaptiveEvidenceAccumulator, accumulate
from rankorder.algorithm.decoder import LatencyDecoder
from rankorder.algorithm.encoder import SpikeEncoder
from rankorder.algorithm.scoring import alignment, log_likelihood, normalised_weights
from rankorder.algorithm.stdp import learn_weights, packet_times, stdp_window
from rankorder.plasticity import STDP


def _onsets(onsets: object, k: int) -> np.ndarray:
    o = np.asarray(onsets, dtype=float)
    if o.shape[-1:] != (k,) or not np.all(np.isfinite(o)) or np.any(np.diff(o, axis=-1) <= 0):
        raise check.RankorderError(f"onsets must be {k} strictly increasing finite times, got {onsets!r}")
    return o


class TemporalClassifier:
    """One STDP weight matrix per object, classified by causal-alignment score.

    ``fit`` learns ``W[c]`` from the training traversals of class ``c``
    (additive STDP over consecutive packets). ``predict`` sums, over the
    traversal's transitions, the causal alignment of each pair of consecutive
    packets under every ``W[c]`` and returns the class of largest total
    (ties: lowest class index). This is the paper's "classify by causal
    alignment score"; the evidence accumulator (``evidence``) is the on-line
    form used by the exploration loop.

    ``scoring="raw"`` scores with the learned sums, as the paper states;
    ``"normalised"`` with each object's matrix divided by its Frobenius norm
    (``scoring.normalised_weights``, docs/algorithm.md decision 10).
    """

    SCORINGS = ("raw", "normalised")

    def __init__(self, encoder: SpikeEncoder | None = None, plasticity: STDP = STDP(),
                 timing: str = "relative", lam: float = 0.5, scoring: str = "raw"):
        self.encoder = encoder or SpikeEncoder()
        self.plasticity = plasticity
        self.timing = timing
        packet_times(np.zeros((1, 1)), np.zeros(1), timing)  # validates timing
        self.lam = check.in_range(lam, "lam", 0.0, 1.0)
        if scoring not in self.SCORINGS:
            raise check.RankorderError(f"scoring must be one of {', '.join(self.SCORINGS)}, got {scoring!r}")
        self.scoring = scoring

    def _times(self, traversals: object, onsets: object, spike_jitter: object = None) -> np.ndarray:
        x = check.features(traversals, "traversals", ndim=3)
        if x.shape[1] < 2:
            raise check.RankorderError(f"a traversal needs at least 2 contacts, got {x.shape[1]}")
        rank = self.encoder.encode_times(x)
        if spike_jitter is not None:  # seconds added to every spike (NaN, a silent neuron, stays silent)
            jitter = np.asarray(spike_jitter, dtype=float)
            if jitter.shape != rank.shape or not np.all(np.isfinite(jitter)):
                raise check.RankorderError(f"spike_jitter must be finite with shape {rank.shape}, got "
                                           f"shape {jitter.shape}")
            rank = rank + jitter
        return packet_times(rank, _onsets(onsets, x.shape[1]), self.timing)

    def fit(self, traversals: object, labels: object, onsets: object) -> "TemporalClassifier":
        times = self._times(traversals, onsets)
        y = np.asarray(labels)
        if y.shape != (times.shape[0],):
            raise check.RankorderError(f"labels must have shape ({times.shape[0]},), got {y.shape}")
        self.classes_ = np.unique(y)
        if self.classes_.size == 0:
            raise check.RankorderError("labels must name at least one class, got none")
        self.weights_ = np.stack([learn_weights(times[y == c], self.plasticity) for c in self.classes_])
        return self

    def scoring_weights(self) -> np.ndarray:
        """The matrices the score reads: the learned ones, or each divided by its Frobenius norm."""
        return normalised_weights(self.weights_) if self.scoring == "normalised" else self.weights_

    def alignments(self, traversals: object, onsets: object, spike_jitter: object = None) -> np.ndarray:
        """Causal alignment of every transition under every model, (trials, k-1, C).

        ``spike_jitter`` (trials, k, n) seconds, optional: added to every spike
        time before pairing (a perturbation at inference; training is clean).
        """
        times = self._times(traversals, onsets, spike_jitter)
        return alignment(times[:, :-1], times[:, 1:], self.scoring_weights())

    def scores(self, traversals: object, onsets: object) -> np.ndarray:
        """Total causal-alignment score per class, (trials, C)."""
        return self.alignments(traversals, onsets).sum(axis=1)

    def evidence(self, traversals: object, onsets: object) -> np.ndarray:
        """Accumulator evidence after the last contact (fixed ``lam``), (trials, C)."""
        return accumulate(log_likelihood(self.alignments(traversals, onsets)), self.lam)[:, -1]

    def predict(self, traversals: object, onsets: object) -> np.ndarray:
        return self.classes_[np.argmax(self.scores(traversals, onsets), axis=1)]


class ExplorationStep:
    """Section 5.6, one contact at a time: encode, decode displacement, learn, score, accumulate.

    ``weights`` (C, n, n) are the object models. A packet's spikes sit at the
    contact's ``onset`` plus their rank times; ``delta_t`` between arrival
    times is therefore the inter-contact interval the decoder turns into a
    displacement. STDP and scoring pair spikes by ``timing`` (see
    :func:`~rankorder.algorithm.stdp.packet_times`). Step 4 (STDP) runs only
    when ``learn_class`` is given: inference does not rewrite the models it
    scores against.
    """

    def __init__(self, weights: np.ndarray, encoder: SpikeEncoder | None = None,
                 decoder: LatencyDecoder | None = None, accumulator: AdaptiveEvidenceAccumulator | None = None,
                 plasticity: STDP = STDP(), timing: str = "relative"):
        self.weights = np.array(weights, dtype=float)
        if self.weights.ndim != 3 or self.weights.shape[1] != self.weights.shape[2]:
            raise check.RankorderError(f"weights must have shape (C, n, n), got {self.weights.shape}")
        self.encoder = encoder or SpikeEncoder()
        self.decoder = decoder or LatencyDecoder()
        self.accumulator = accumulator or AdaptiveEvidenceAccumulator(self.weights.shape[0])
        self.plasticity = plasticity
        self.timing = timing
        packet_times(np.zeros((1, 1)), np.zeros(1), timing)  # validates timing
        self._prev: tuple[float, np.ndarray] | None = None  # (arrival time, pairing times)

    def step(self, features: object, onset: float, direction: float = 0.0,
             learn_class: int | None = None) -> dict:
        n = self.weights.shape[1]
        rank = self.encoder.encode_times(check.features(features, "features", n=n))  # 1. encode
        pair = packet_times(rank, np.asarray(onset, float), self.timing)
        arrival = onset + float(np.nanmin(rank)) if np.any(~np.isnan(rank)) else None
        out: dict = {"displacement": None, "log_lik": None, "prediction_error": None}
        if self._prev is not None and self._prev[0] is not None and arrival is not None:
            delta_t = arrival - self._prev[0]                                       # 2. latency
            out["displacement"] = self.decoder.decode_displacement(delta_t, direction)  # 3.
            pre = self._prev[1]
            if learn_class is not None:                                             # 4. STDP
                self.weights[learn_class] += stdp_window(pair[None, :] - pre[:, None], self.plasticity)
            log_lik = log_likelihood(alignment(pre, pair, self.weights))            # 5. score
            self.accumulator.update(log_lik)                                        # 6.
            best = self.accumulator.best_hypothesis
            pe = float(np.clip(1.0 - np.exp(log_lik[best]), 0.0, 1.0))
            self.accumulator.adapt_lambda(best, pe)                                 # 7.
            out.update(log_lik=log_lik, prediction_error=pe)
        self._prev = (arrival, pair)
        out["best"] = self.accumulator.best_hypothesis                              # 8.
        return out
