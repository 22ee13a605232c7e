"""The paper's synthetic objects (Section 4.2), feature noise, and noisy traversals of the objects."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rankorder import validation as check

#: Section 4.2's surface features: smooth flat, curved junction, sharp edge.
FEATURES = {
    "S": np.array([0.9, 0.2, 0.1]),
    "C": np.array([0.2, 0.8, 0.2]),
    "E": np.array([0.1, 0.2, 0.9]),
}

#: Default time between contact onsets (s): longer than a packet (tau_base = 10 ms),
#: inside the STDP window (tau = 20 ms).
CONTACT_PERIOD = 0.020

NOISE_MODELS = ("feature", "multiplicative")


@dataclass(frozen=True)
class SyntheticObject:
    name: str
    contacts: str  # e.g. "SCE": the features met on a left-to-right sweep

    def features(self) -> np.ndarray:
        try:
            return np.stack([FEATURES[c] for c in self.contacts])
        except KeyError as e:
            raise check.RankorderError(f"unknown feature {e.args[0]!r} in object {self.name!r}; "
                                       f"known: {sorted(FEATURES)}") from None


TRAVERSAL_OBJECTS = (SyntheticObject("A (S-C-E)", "SCE"), SyntheticObject("B (E-C-S)", "ECS"))
LAMBDA_OBJECTS = (SyntheticObject("uniform (S-S-S)", "SSS"), SyntheticObject("moderate (S-C-S)", "SCS"),
                  SyntheticObject("complex (S-C-E)", "SCE"))


def onsets(k: int, period: float = CONTACT_PERIOD) -> np.ndarray:
    return period * np.arange(k, dtype=float)


def add_noise(x: np.ndarray, sigma: float, model: str, rng: np.random.Generator) -> np.ndarray:
    """``feature``: x + N(0, sigma) clipped at 0; ``multiplicative``: x * exp(N(0, sigma))."""
    sigma = check.in_range(sigma, "sigma", 0.0, np.inf, hi_open=True)
    if model not in NOISE_MODELS:
        raise check.RankorderError(f"noise_model must be one of {NOISE_MODELS}, got {model!r}")
    z = rng.standard_normal(x.shape)
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused below, not warned about
        noisy = np.clip(x + sigma * z, 0.0, None) if model == "feature" else x * np.exp(sigma * z)
    if not np.all(np.isfinite(noisy)):
        raise check.RankorderError(f"sigma = {sigma:g} makes the noisy features overflow ({model} noise reaches "
                                   f"inf); use a smaller sigma")
    return noisy


def dataset(objects: tuple[SyntheticObject, ...], sigma: float, trials: int, rng: np.random.Generator,
            noise_model: str = "feature") -> tuple[np.ndarray, np.ndarray]:
    """``trials`` noisy traversals per object: (len(objects) * trials, k, n) and labels."""
    xs = [add_noise(np.broadcast_to(o.features(), (trials,) + o.features().shape), sigma, noise_model, rng)
          for o in objects]
    y = np.repeat(np.arange(len(objects)), trials)
    return np.concatenate(xs), y


#: noisy example traversals per class (feature noise sigma, seed), beside one noise-free one
NOISY_TRIALS, NOISE_SIGMA, NOISE_SEED = 10, 0.05, 0


def example_traversals(n_classes: int, sigma: float = NOISE_SIGMA, noisy_trials: int = NOISY_TRIALS,
                       seed: int = NOISE_SEED) -> tuple[np.ndarray, list[str]]:
    """One noise-free traversal per class of TRAVERSAL_OBJECTS, then ``noisy_trials`` noisy ones per class.

    Returns (features (N, contacts, features), one label per traversal): the example trials of a
    deployment bundle (``rankorder.commands.export.spinnaker_examples``).
    """
    objs = TRAVERSAL_OBJECTS[:n_classes]
    x = np.stack([o.features() for o in objs])
    noisy, y = dataset(objs, sigma, noisy_trials, np.random.default_rng(seed), "feature")
    labels = [o.name for o in objs] + [f"{objs[c].name}, noisy {k % noisy_trials}" for k, c in enumerate(y)]
    return np.concatenate([x, noisy]), labels
