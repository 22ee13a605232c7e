"""Component 4 (paper Section 5.5): evidence accumulator with a learnable lambda."""

from __future__ import annotations

import numpy as np

from rankorder import validation as check


class AdaptiveEvidenceAccumulator:
    """``E <- (1 - lambda) * exp(log_lik) + lambda * E``, then ``E /= sum(E)``.

    ``lambda`` is per class; ``adapt_lambda`` moves the best hypothesis's
    lambda by ``alpha * (0.5 - prediction_error)``, clipped to [0, 1].
    """

    def __init__(self, n_classes: int, initial_lambda: float = 0.5, alpha: float = 0.001):
        n_classes = check.count(n_classes, "n_classes")
        lam = check.in_range(initial_lambda, "initial_lambda", 0.0, 1.0)
        self.alpha = check.in_range(alpha, "alpha", 0.0, 1.0)
        self.lambdas = np.full(n_classes, lam)
        self.evidence = np.zeros(n_classes)

    @property
    def n_classes(self) -> int:
        return self.lambdas.size

    def update(self, log_likelihood_obs: object) -> np.ndarray:
        ll = np.asarray(log_likelihood_obs, dtype=float)
        if ll.shape != (self.n_classes,):
            raise check.RankorderError(f"log_likelihood_obs must have shape ({self.n_classes},), got {ll.shape}")
        if np.any(np.isnan(ll)) or np.any(ll == np.inf):
            raise check.RankorderError(f"log_likelihood_obs must be finite or -inf, got {ll!r}")
        self.evidence = (1.0 - self.lambdas) * np.exp(ll) + self.lambdas * self.evidence
        total = self.evidence.sum()
        if total > 0:
            self.evidence /= total
        return self.evidence

    @property
    def best_hypothesis(self) -> int:
        return int(np.argmax(self.evidence))

    def adapt_lambda(self, class_idx: int, prediction_error: float) -> float:
        if isinstance(class_idx, bool) or not isinstance(class_idx, (int, np.integer)) or not 0 <= class_idx < self.n_classes:
            raise check.RankorderError(f"class_idx must be an integer in [0, {self.n_classes}), got {class_idx!r}")
        pe = check.in_range(prediction_error, "prediction_error", 0.0, 1.0)
        self.lambdas[class_idx] = np.clip(self.lambdas[class_idx] + self.alpha * (0.5 - pe), 0.0, 1.0)
        return float(self.lambdas[class_idx])


def accumulate(log_lik: np.ndarray, lam: float | np.ndarray) -> np.ndarray:
    """Batched, fixed-lambda form of :meth:`AdaptiveEvidenceAccumulator.update` over steps.

    ``log_lik``: (..., steps, C); ``lam``: scalar or (C,). Returns the
    normalised evidence after each step, (..., steps, C).
    """
    ll = np.asarray(log_lik, dtype=float)
    lam = np.broadcast_to(np.asarray(lam, dtype=float), ll.shape[-1:])
    out = np.empty_like(ll)
    e = np.zeros(ll.shape[:-2] + ll.shape[-1:])
    for t in range(ll.shape[-2]):
        e = (1.0 - lam) * np.exp(ll[..., t, :]) + lam * e
        total = e.sum(axis=-1, keepdims=True)
        e = np.where(total > 0, e / np.where(total > 0, total, 1.0), e)
        out[..., t, :] = e
    return out
