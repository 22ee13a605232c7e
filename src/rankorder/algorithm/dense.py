"""Baselines: the paper's dense accumulation and an order-aware dense baseline.

``DenseBaseline`` sums each traversal's feature vectors and classifies by the
nearest class centroid (Euclidean), as in the paper's tables. It is blind to
contact order by construction. ``OrderedDenseBaseline`` concatenates the
contacts in order before the same nearest-centroid rule: the fair, order-aware
dense comparison. ``TransitionBaseline`` sums ``x_t (outer) x_{t+1}``;
``NormalisedTransitionBaseline`` does the same on L2-normalised contacts, so a
gain that scales each contact's features (a drifting sensor) cancels.
"""

from __future__ import annotations

import numpy as np

from rankorder import validation as check


class _NearestCentroid:
    def _embed(self, traversals: np.ndarray) -> np.ndarray:  # (trials, k, n) -> (trials, d)
        raise NotImplementedError

    @staticmethod
    def _checked(traversals: object) -> np.ndarray:
        x = check.features(traversals, "traversals", ndim=3)
        if x.shape[1] == 0:
            raise check.RankorderError(f"traversals must have at least one contact, got shape {x.shape}")
        return x

    def fit(self, traversals: object, labels: object) -> "_NearestCentroid":
        x = self._checked(traversals)
        y = np.asarray(labels)
        if y.shape != (x.shape[0],):
            raise check.RankorderError(f"labels must have shape ({x.shape[0]},), got {y.shape}")
        self.classes_ = np.unique(y)
        if self.classes_.size == 0:
            raise check.RankorderError("labels must name at least one class, got none")
        z = self._embed(x)
        self.centroids_ = np.stack([z[y == c].mean(axis=0) for c in self.classes_])
        return self

    def predict(self, traversals: object) -> np.ndarray:
        z = self._embed(self._checked(traversals))
        d = ((z[:, None, :] - self.centroids_[None]) ** 2).sum(-1)
        return self.classes_[np.argmin(d, axis=1)]


class DenseBaseline(_NearestCentroid):
    """Summed feature vectors, nearest centroid (the paper's dense accumulation)."""

    def _embed(self, traversals: np.ndarray) -> np.ndarray:
        return traversals.sum(axis=1)


class OrderedDenseBaseline(_NearestCentroid):
    """Contacts concatenated in order, nearest centroid: dense, but order-aware."""

    def _embed(self, traversals: np.ndarray) -> np.ndarray:
        return traversals.reshape(traversals.shape[0], -1)


class TransitionBaseline(_NearestCentroid):
    """Sum over the traversal's transitions of ``x_t (outer) x_{t+1}``, nearest centroid.

    Dense and order-aware without positions: it keeps which features follow
    which (pairwise transition statistics), not where in the sequence they
    occur, and uses no spikes.
    """

    def _embed(self, traversals: np.ndarray) -> np.ndarray:
        if traversals.shape[1] < 2:
            raise check.RankorderError(f"a transition needs at least 2 contacts, got {traversals.shape[1]}")
        pairs = np.einsum("tki,tkj->tij", traversals[:, :-1], traversals[:, 1:])
        return pairs.reshape(traversals.shape[0], -1)


def unit_contacts(traversals: np.ndarray) -> np.ndarray:
    """Every contact's feature vector divided by its L2 norm (an all-zero contact stays zero)."""
    norm = np.linalg.norm(traversals, axis=-1, keepdims=True)
    return np.divide(traversals, norm, out=np.zeros_like(traversals, dtype=float), where=norm > 0)


class NormalisedTransitionBaseline(TransitionBaseline):
    """``TransitionBaseline`` on L2-normalised contacts: the transition statistics of feature *directions*.

    Any positive gain per contact (``g_t x_t``) leaves the embedding, and so
    the decision, unchanged; what remains is which feature pattern follows which.
    """

    def _embed(self, traversals: np.ndarray) -> np.ndarray:
        return super()._embed(unit_contacts(traversals))
