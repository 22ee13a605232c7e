"""The paper's condition whole (Section 5.6): encoder, LatencyDecoder, STDP alignment, adaptive accumulator.

``PipelineClassifier`` runs all four components on every transition of a
traversal (packet t-1 -> packet t):

1. ``SpikeEncoder`` packets; a packet's arrival time is its contact's onset
   plus its first rank time (0), so arrival times are the contact onsets.
2. ``LatencyDecoder``: displacement ``v * (arrival_t - arrival_{t-1}) *
   [cos theta, sin theta, 0]`` from the motor direction of the move.
3. STDP causal alignment of the two packets under every object's ``W_c``
   (relative timing), turned into a distribution over objects
   (``log_likelihood``).
4. Each object also predicts the displacement of the transition: the
   kernel-weighted mean of its training transitions' decoded displacements,
   weighted by how alike their packets (features of t-1 and t) are. The
   decoded displacement's Gaussian log-likelihood under that prediction is
   the displacement cue.
5. The two cues are independent evidence about the object, so their
   log-likelihoods add; the sum, renormalised over objects, is the
   transition's ``log_lik``. ``AdaptiveEvidenceAccumulator`` accumulates it
   with per-class lambda; the lambdas are learned on the training
   traversals from the paper's prediction error ``1 - exp(log_lik[best])``
   (``adapt_lambda``, one exploration over all of them) and then fixed.

The decision is the class of largest evidence after the last contact (ties:
lowest class index). docs/algorithm.md explains the combination.
"""

from __future__ import annotations

import numpy as np

from rankorder import validation as check
from rankorder.algorithm.accumulator import AdaptiveEvidenceAccumulator, accumulate
from rankorder.algorithm.decoder import LatencyDecoder
from rankorder.algorithm.scoring import alignment, log_likelihood
from rankorder.plasticity import STDP
from rankorder.algorithm.temporal import TemporalClassifier


def _log_normalise(ll: np.ndarray) -> np.ndarray:
    ll = ll - ll.max(axis=-1, keepdims=True)
    return ll - np.log(np.exp(ll).sum(axis=-1, keepdims=True))


class PipelineClassifier:
    """All four components of the paper in one classifier (see the module docstring).

    ``fit(traversals, labels, onsets, directions)`` and ``predict(...)`` take
    per-traversal ``onsets`` (T, k) in seconds and motor ``directions``
    (T, k-1) in radians; ``velocity`` is the LatencyDecoder's assumed speed.
    """

    def __init__(self, velocity: float = 1.0, plasticity: STDP = STDP(), initial_lambda: float = 0.5,
                 alpha: float = 0.001, feature_scale: float = 0.25):
        self.decoder = LatencyDecoder(velocity)
        self.temporal = TemporalClassifier(plasticity=plasticity, timing="relative")
        self.initial_lambda = check.in_range(initial_lambda, "initial_lambda", 0.0, 1.0)
        self.alpha = check.in_range(alpha, "alpha", 0.0, 1.0)
        self.feature_scale = check.positive(feature_scale, "feature_scale")

    def _prepare(self, traversals, onsets, directions):
        x = check.features(traversals, "traversals", ndim=3)
        if x.shape[1] < 2:
            raise check.RankorderError(f"a traversal needs at least 2 contacts, got {x.shape[1]}")
        on = np.broadcast_to(np.asarray(onsets, dtype=float), x.shape[:2])
        d = np.broadcast_to(np.asarray(directions, dtype=float), (x.shape[0], x.shape[1] - 1))
        if not np.all(np.isfinite(on)) or np.any(np.diff(on, axis=1) <= 0):
            raise check.RankorderError("onsets must be finite and strictly increasing within every traversal")
        disp = self.decoder.decode_displacement(np.diff(on, axis=1), d)[..., :2]        # (T, k-1, 2)
        pairs = np.concatenate([x[:, :-1], x[:, 1:]], axis=-1)                          # (T, k-1, 2n)
        return x, on, disp, pairs

    def fit(self, traversals, labels, onsets, directions=0.0) -> "PipelineClassifier":
        x, on, disp, pairs = self._prepare(traversals, onsets, directions)
        y = np.asarray(labels)
        self.temporal.fit(x, y, on)
        self.classes_ = self.temporal.classes_
        self._pairs = [pairs[y == c].reshape(-1, pairs.shape[-1]) for c in self.classes_]
        self._disp = [disp[y == c].reshape(-1, 2) for c in self.classes_]
        # displacement spread: residual of each training displacement around its class's prediction
        # from the other training transitions (leave one out)
        resid = [((self._predict_disp(p[None], ci, leave_out=True)[0] - dd) ** 2).sum(-1).mean()
                 for ci, (p, dd) in enumerate(zip(self._pairs, self._disp))]
        scale = float(np.mean([(dd ** 2).sum(-1).mean() for dd in self._disp]))
        self.disp_var_ = float(np.mean(resid)) + 1e-4 * scale + 1e-12
        self.lambdas_ = self._learn_lambdas(self.log_likelihoods(x, on, directions))
        return self

    def _predict_disp(self, pairs: np.ndarray, ci: int, leave_out: bool = False) -> np.ndarray:
        """Class ``ci``'s predicted displacement for transitions ``pairs`` (T, m, 2n) -> (T, m, 2).

        ``leave_out``: ``pairs`` are class ``ci``'s own training transitions; each is predicted from the others.
        """
        ref, d = self._pairs[ci], self._disp[ci]
        q = pairs.reshape(-1, pairs.shape[-1])
        d2 = np.maximum((q ** 2).sum(1)[:, None] - 2 * q @ ref.T + (ref ** 2).sum(1)[None], 0.0)
        if leave_out and len(ref) > 1:
            np.fill_diagonal(d2, np.inf)
        w = np.exp(-(d2 - d2.min(axis=1, keepdims=True)) / (2 * self.feature_scale ** 2))
        return ((w @ d) / w.sum(axis=1, keepdims=True)).reshape(pairs.shape[:-1] + (2,))

    def cue_log_likelihoods(self, traversals, onsets, directions=0.0,
                            spike_jitter=None) -> tuple[np.ndarray, np.ndarray]:
        """The two cues apart, each normalised over classes: (alignment, displacement), each (T, k-1, C).

        ``spike_jitter`` (T, k, n) seconds moves the spikes the alignment pairs; the contacts' arrival
        times (their onsets) are left as given.
        """
        x, on, disp, pairs = self._prepare(traversals, onsets, directions)
        ll_align = log_likelihood(self.temporal.alignments(x, on, spike_jitter))
        ll_disp = np.stack([-((disp - self._predict_disp(pairs, ci)) ** 2).sum(-1) / (2 * self.disp_var_)
                            for ci in range(len(self.classes_))], axis=-1)
        return ll_align, _log_normalise(ll_disp)

    def log_likelihoods(self, traversals, onsets, directions=0.0, spike_jitter=None) -> np.ndarray:
        """Per transition and class, the combined log-likelihood (T, k-1, C), normalised over classes."""
        ll_align, ll_disp = self.cue_log_likelihoods(traversals, onsets, directions, spike_jitter)
        return _log_normalise(ll_align + ll_disp)

    def _learn_lambdas(self, ll: np.ndarray) -> np.ndarray:
        """One exploration over every training traversal: evidence restarts per traversal, lambdas carry on."""
        acc = AdaptiveEvidenceAccumulator(len(self.classes_), self.initial_lambda, self.alpha)
        for trav in ll:
            acc.evidence = np.zeros(acc.n_classes)
            for step in trav:
                acc.update(step)
                best = acc.best_hypothesis
                acc.adapt_lambda(best, float(np.clip(1.0 - np.exp(step[best]), 0.0, 1.0)))
        return acc.lambdas.copy()

    def evidence(self, traversals, onsets, directions=0.0, spike_jitter=None) -> np.ndarray:
        """Accumulated evidence after every transition, with the learned lambdas: (T, k-1, C)."""
        return accumulate(self.log_likelihoods(traversals, onsets, directions, spike_jitter), self.lambdas_)

    def predict(self, traversals, onsets, directions=0.0) -> np.ndarray:
        return self.classes_[np.argmax(self.evidence(traversals, onsets, directions)[:, -1], axis=1)]
