"""The methods the predictions compare, behind one call: ``decide(method, train, test)``.

``temporal``  the paper's algorithm: rank-order packets, STDP weight matrix per
              object, causal-alignment score (``TemporalClassifier``). Uses
              features and packet timing; no coordinates.
``dense``     the paper's dense accumulation: summed features, nearest centroid.
``ordered``   nearest neighbour (1-NN, Euclidean) on the ordered sequence of
              contacts: order-aware, no coordinates.
``monty``     Monty-style displacement-aware matching on *sensed coordinates*:
              every object model is the cloud of (location, feature) points
              of its training contacts; a hypothesis is (object, the model
              point where the first contact lies), started at the model points
              whose feature best matches the first contact; every later
              contact is predicted at anchor + displacement and scores the
              best feature match among model points within ``radius``.
``latency``   the same matcher fed the LatencyDecoder's implicit displacement
              ``v * (t_j - t_0) * direction`` (timing, no coordinates), in the
              x-y plane of the motor commands.
``fused``     both signals: the sum of the ``monty`` and ``latency`` matchers'
              evidence (coordinates and timing as two independent cues).
``pipeline``  the paper's condition whole (``PipelineClassifier``): packets, the
              LatencyDecoder's displacement from the contacts' arrival times
              (onsets from path length and speed), STDP causal alignment, and
              the accumulator with per-class lambda learned from the
              prediction error. Features, spike timing and contact timing; no
              coordinates.
``transition`` dense, order-aware, no spikes: the sum of ``x_t (outer) x_{t+1}``
              over a traversal, nearest centroid (pairwise transition statistics).
``transition-normalised`` the same on L2-normalised contacts (``x_t / |x_t|``):
              a gain on a contact's features cancels.
``temporal-normalised`` ``temporal`` scored with each object's weight matrix
              divided by its Frobenius norm (docs/algorithm.md, decision 10).
``network``   the spiking network (``rankorder.experiments.network``), when present.
"""

from __future__ import annotations

import importlib.util

import numpy as np

from rankorder.algorithm import (DenseBaseline, LatencyDecoder, NormalisedTransitionBaseline, PipelineClassifier,
                                 TemporalClassifier, TransitionBaseline, accumulate, log_likelihood)
from rankorder import validation as check
from rankorder.experiments.common import Options
from rankorder.experiments.tasks import Traversals

DEFAULT_METHODS = ("temporal", "temporal-normalised", "pipeline", "dense", "ordered", "transition",
                   "transition-normalised", "monty", "latency", "fused")
METHODS = DEFAULT_METHODS + ("network",)
#: what each method reads besides features
USES = {"temporal": "spike timing (rank order)", "dense": "-", "ordered": "contact order",
        "temporal-normalised": "spike timing (rank order), per-object normalised weights",
        "monty": "sensed coordinates", "latency": "contact timing (LatencyDecoder)",
        "fused": "sensed coordinates + contact timing", "network": "spike timing",
        "pipeline": "spike timing + contact timing (LatencyDecoder)", "transition": "feature transitions (no spikes)",
        "transition-normalised": "transitions of L2-normalised contacts (no spikes)"}
#: the methods that read spikes: a spike-time perturbation (``Traversals.spike_jitter``) reaches only them
SPIKE_METHODS = ("temporal", "temporal-normalised", "pipeline")


def check_methods(methods) -> tuple[str, ...]:
    methods = tuple(methods)
    if not methods:
        raise check.RankorderError("methods must name at least one method, got none")
    for m in methods:
        if m not in METHODS:
            raise check.RankorderError(f"method must be one of {', '.join(METHODS)}, got {m!r}")
    return methods


def method_list(methods, option: str = "methods") -> list[str]:
    """A list of method names from ``"a,b"`` or ``["a", "b"]``, each checked against the methods registry."""
    items = methods.split(",") if isinstance(methods, str) else methods
    if not isinstance(items, list) or not all(isinstance(m, str) for m in items):
        raise check.RankorderError(f"{option} must be a comma-separated string or a list of method names, "
                                   f"got {methods!r}")
    names = [m.strip() for m in items]
    if "" in names:
        raise check.RankorderError(f"{option} has an empty method name at position {names.index('') + 1} "
                                   f"in {methods!r}")
    return list(check_methods(names))


def nearest_neighbour(train_x: np.ndarray, train_y: np.ndarray, test_x: np.ndarray) -> np.ndarray:
    """1-NN on flattened sequences, by the expanded squared distance (one matrix product)."""
    a = test_x.reshape(len(test_x), -1)
    b = train_x.reshape(len(train_x), -1)
    d = (a ** 2).sum(1)[:, None] - 2 * a @ b.T + (b ** 2).sum(1)[None]
    return train_y[np.argmin(d, axis=1)]


class DisplacementMatcher:
    """Monty-style evidence matching of features at displaced locations (translation hypotheses)."""

    def __init__(self, radius: float, feature_scale: float = 0.25, anchors: int = 16, neighbours: int = 4,
                 dims: int = 3):
        self.radius = check.positive(radius, "radius")
        self.feature_scale = check.positive(feature_scale, "feature_scale")
        self.anchors = check.count(anchors, "anchors")
        self.neighbours = check.count(neighbours, "neighbours")
        self.dims = dims

    def fit(self, locations: np.ndarray, features: np.ndarray, labels: np.ndarray) -> "DisplacementMatcher":
        from scipy.spatial import cKDTree

        self.classes_ = np.unique(labels)
        self.models_ = []
        for c in self.classes_:
            pts = locations[labels == c].reshape(-1, 3)[:, :self.dims]
            f = features[labels == c].reshape(-1, features.shape[-1])
            self.models_.append((cKDTree(pts), pts, f))
        return self

    def scores(self, displacement: np.ndarray, features: np.ndarray) -> np.ndarray:
        """``displacement`` (T, k, 3) of each contact from the first; returns (T, C) best-hypothesis evidence."""
        T, k, F = features.shape
        disp = displacement[..., :self.dims]
        out = np.empty((T, len(self.classes_)))
        s2 = 2 * self.feature_scale ** 2
        for ci, (tree, pts, f) in enumerate(self.models_):
            m = min(self.anchors, len(pts))
            fd0 = ((features[:, 0, None, :] - f[None]) ** 2).sum(-1)              # (T, P)
            anchor = np.argpartition(fd0, m - 1, axis=1)[:, :m]                    # (T, M)
            pred = pts[anchor][:, :, None, :] + disp[:, None, 1:, :]              # (T, M, k-1, d)
            nn = min(self.neighbours, len(pts))
            dist, idx = tree.query(pred.reshape(-1, self.dims), k=nn, distance_upper_bound=self.radius)
            dist = dist.reshape(T, m, k - 1, nn)
            idx = np.minimum(idx.reshape(T, m, k - 1, nn), len(pts) - 1)
            fd = ((features[:, None, 1:, None, :] - f[idx]) ** 2).sum(-1)          # (T, M, k-1, nn)
            ev = np.where(np.isfinite(dist), np.exp(-fd / s2), 0.0).max(-1)      # best match per contact
            first = np.exp(-np.take_along_axis(fd0, anchor, axis=1) / s2)          # (T, M)
            out[:, ci] = (first + ev.sum(-1)).max(axis=1)
        return out

    def predict(self, displacement: np.ndarray, features: np.ndarray) -> np.ndarray:
        return self.classes_[np.argmax(self.scores(displacement, features), axis=1)]


def coordinate_displacement(trav: Traversals) -> np.ndarray:
    c = trav.coords
    return c - c[:, :1]


def latency_displacement(trav: Traversals) -> np.ndarray:
    """Sum of the LatencyDecoder's per-move displacements: ``v * dt * [cos, sin, 0]``, from the first contact."""
    steps = LatencyDecoder(trav.velocity).decode_displacement(np.diff(trav.onsets, axis=1), trav.directions)
    return np.concatenate([np.zeros(steps.shape[:1] + (1, 3)), np.cumsum(steps, axis=1)], axis=1)


def dense_evidence(train: Traversals, test: Traversals, lam: float) -> np.ndarray:
    """Order-blind per-contact evidence fed to the same accumulator: (T, k, C).

    Each contact's likelihood under class ``c`` is an isotropic Gaussian around
    the class's mean contact feature (pooled variance): naive Bayes on contacts.
    """
    classes = np.unique(train.labels)
    mu = np.stack([train.features[train.labels == c].reshape(-1, train.features.shape[-1]).mean(0)
                   for c in classes])
    var = np.mean([train.features[train.labels == c].reshape(-1, train.features.shape[-1]).var(0).mean()
                   for c in classes]) + 1e-6
    ll = -((test.features[:, :, None, :] - mu[None, None]) ** 2).sum(-1) / (2 * var)
    ll = ll - ll.max(-1, keepdims=True)
    ll = ll - np.log(np.exp(ll).sum(-1, keepdims=True))
    return accumulate(ll, lam)


def decide(method: str, train: Traversals, test: Traversals, *, options: Options | None = None,
           radius: float = 1.0, lam: float = 0.5, evidence: bool = False, cache: dict | None = None,
           **backend_options) -> dict:
    """Train ``method`` on ``train``, decide on ``test``: ``{"pred": labels[, "evidence": (T, steps, C)]}``.

    ``evidence`` (temporal, temporal-normalised, pipeline and dense) is the accumulator's normalised
    evidence after each contact from the second on: (T, k-1, C). ``cache``,
    a dict the caller keeps for one (train, test) pair, lets ``fused`` reuse
    the ``monty`` and ``latency`` matchers' scores.
    """
    cache = {} if cache is None else cache
    options = options or Options()
    out: dict = {}
    if method in ("temporal", "temporal-normalised"):
        clf = TemporalClassifier(timing=options.timing, lam=lam,
                                 scoring="normalised" if method == "temporal-normalised" else "raw")
        al = clf.fit(train.features, train.labels, train.onsets).alignments(test.features, test.onsets,
                                                                             test.spike_jitter)
        out["pred"] = clf.classes_[np.argmax(al.sum(axis=1), axis=1)]
        if evidence:
            out["evidence"] = accumulate(log_likelihood(al), lam)
    elif method == "dense":
        out["pred"] = DenseBaseline().fit(train.features, train.labels).predict(test.features)
        if evidence:
            out["evidence"] = dense_evidence(train, test, lam)[:, 1:]
    elif method == "pipeline":
        clf = PipelineClassifier(velocity=train.velocity).fit(train.features, train.labels, train.onsets,
                                                              train.directions)
        ev = clf.evidence(test.features, test.onsets, test.directions, test.spike_jitter)
        out["pred"] = clf.classes_[np.argmax(ev[:, -1], axis=1)]
        if evidence:
            out["evidence"] = ev
    elif method in ("transition", "transition-normalised"):
        base = NormalisedTransitionBaseline() if method == "transition-normalised" else TransitionBaseline()
        out["pred"] = base.fit(train.features, train.labels).predict(test.features)
    elif method == "ordered":
        out["pred"] = nearest_neighbour(train.features, train.labels, test.features)
    elif method in ("monty", "latency", "fused"):
        # models are learned from the true training locations (Monty's supervised learning phase is
        # told where the sensor is); only inference sees coordinate estimates or timing
        total = 0.0
        for part, dims, disp in (("monty", 3, coordinate_displacement), ("latency", 2, latency_displacement)):
            if method in (part, "fused"):
                if (part, radius) not in cache:
                    m = DisplacementMatcher(radius, dims=dims).fit(train.locations, train.features, train.labels)
                    cache[(part, radius)] = (m.classes_, m.scores(disp(test), test.features))
                classes, scores = cache[(part, radius)]
                total = total + scores
        out["pred"] = classes[np.argmax(total, axis=1)]
    elif method == "network":
        if importlib.util.find_spec("rankorder.experiments.network") is None:
            raise check.RankorderError("method 'network': the network method needs backend support "
                                       "(rankorder.experiments.network), which this installation does not have")
        if options.backend == "algorithm":
            raise check.RankorderError("method 'network' needs a simulator backend (--backend NAME), got 'algorithm'")
        if test.spike_jitter is not None:
            raise check.RankorderError("method 'network' takes no spike-time perturbation (its spikes are "
                                       "simulated from the features); use another perturbation")
        from rankorder.experiments.network import network_decisions
        from rankorder.synthetic import onsets as regular_onsets

        # the hook takes one onset vector for every traversal: the regular contact period. With the default
        # relative timing the algorithm's decisions do not depend on onsets.
        r = network_decisions(options, train.features, train.labels, test.features, regular_onsets(test.k),
                              **backend_options)
        out["pred"] = np.asarray(r["pred"])
    else:
        check_methods([method])
    return out
