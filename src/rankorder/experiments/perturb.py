"""Perturbations of the sensor at inference: what a method trained on a calibrated sensor meets in use.

Each acts on test traversals only (training is clean), the same draw for
every method of a seed, so methods are compared on the same perturbed sweeps:

``gain``       the sensor's gain drifts during a sweep: contact ``t`` of ``k``
               is scaled by ``1 + a t / (k - 1)``, ``a ~ U(-size, size)`` per
               sweep (size 0.6: the last contact at 0.4 ... 1.6 times its gain).
``dropout``    each feature (taxel) of each contact reads 0 with probability
               ``size`` (0.2): a dead or unread channel, a lost spike.
``jitter``     every spike is moved by ``N(0, size)`` seconds (1 ms); it reaches
               only the methods that read spikes (``methods.SPIKE_METHODS``).
``intervals``  every interval between contact onsets is scaled by
               ``exp(N(0, size))`` (0.5): an irregular finger; it reaches only
               the methods that read contact timing (``pipeline``, ``latency``,
               ``fused``), as with ``--onset-jitter`` in the traversal experiment.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from rankorder import validation as check
from rankorder.experiments.tasks import Traversals

#: name -> default size
PERTURBATIONS = {"none": 0.0, "gain": 0.6, "dropout": 0.2, "jitter": 0.001, "intervals": 0.5}


def check_perturbation(name: str, size: float | None) -> float:
    """The size to use (the name's default for None); a RankorderError for an unknown name or a bad size."""
    if not isinstance(name, str) or name not in PERTURBATIONS:
        raise check.RankorderError(f"perturbation must be one of {', '.join(PERTURBATIONS)}, got {name!r}")
    if size is None:
        return PERTURBATIONS[name]
    if name == "none":
        raise check.RankorderError(f"perturbation 'none' takes no size, got {size!r}")
    if name in ("gain", "dropout"):  # a gain stays positive; a channel is not always dropped
        return check.in_range(size, f"perturbation size ({name})", 0.0, 1.0, hi_open=True)
    return check.in_range(size, f"perturbation size ({name})", 0.0, np.inf, hi_open=True)


def perturb(trav: Traversals, name: str, size: float | None, rng: np.random.Generator) -> Traversals:
    """``trav`` as the perturbed sensor reports it (see the module docstring)."""
    size = check_perturbation(name, size)
    T, k, F = trav.features.shape
    if name == "gain":
        a = rng.uniform(-size, size, (T, 1, 1))
        return replace(trav, features=trav.features * (1 + a * np.linspace(0.0, 1.0, k)[None, :, None]))
    if name == "dropout":
        return replace(trav, features=np.where(rng.random((T, k, F)) < size, 0.0, trav.features))
    if name == "jitter":
        return replace(trav, spike_jitter=size * rng.standard_normal((T, k, F)))
    if name == "intervals":
        steps = np.diff(trav.onsets, axis=1) * np.exp(size * rng.standard_normal((T, k - 1)))
        return replace(trav, onsets=np.concatenate([trav.onsets[:, :1], trav.onsets[:, :1] + np.cumsum(steps, 1)], 1))
    return trav
