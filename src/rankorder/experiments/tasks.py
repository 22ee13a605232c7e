"""Task generators: object families, spatial arrangements, traversals and noise models.

An *object* is an ordered sequence of feature symbols met along a sweep,
each at a contact location (world units). A *family* holds up to 77 object
instances (the size of Monty's YCB set), their feature prototypes and, for
the arrangement task (prediction H3), which arrangement each instance is.

A :class:`Traversals` batch is what every method sees: the feature vector at
each contact, the true and the sensed contact locations, the contact onsets
(path length travelled divided by the executed velocity) and the commanded
motor direction of each move. Everything is deterministic for a seed.
See docs/tasks.md.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field, replace

import numpy as np

from rankorder import validation as check
from rankorder.synthetic import NOISE_MODELS, add_noise

MAX_OBJECTS = 77  # Monty's YCB benchmark
ARRANGEMENTS = ("line", "jitter", "circle", "grid")


@dataclass(frozen=True)
class Family:
    """Object instances: ``symbols[m]`` met at ``positions[m]``; ``labels[m]`` is the class."""

    name: str
    prototypes: np.ndarray      # (A, F) feature vector of each symbol
    symbols: np.ndarray         # (M, L) int
    positions: np.ndarray       # (M, L, 3) world units
    labels: np.ndarray          # (M,) class of each instance
    arrangement: np.ndarray     # (M,) arrangement index of each instance (0 when there is one)
    closed: bool = False        # traversals wrap around (the circle arrangement)
    class_names: tuple[str, ...] = ()

    @property
    def n_classes(self) -> int:
        return int(self.labels.max()) + 1


@dataclass(frozen=True)
class Traversals:
    """A batch of sweeps, ``T`` trials of ``k`` contacts with ``F`` features."""

    features: np.ndarray        # (T, k, F), non-negative
    locations: np.ndarray       # (T, k, 3) true contact locations, world units
    onsets: np.ndarray          # (T, k) seconds since the first contact, strictly increasing
    directions: np.ndarray      # (T, k-1) commanded motor direction of each move (rad, in the x-y plane)
    labels: np.ndarray          # (T,)
    arrangement: np.ndarray     # (T,)
    velocity: float             # commanded speed, world units per second
    sensed: np.ndarray | None = field(default=None)  # (T, k, 3) coordinate estimates (None: = locations)
    spike_jitter: np.ndarray | None = field(default=None)  # (T, k, F) seconds added to each spike (None: none)

    @property
    def coords(self) -> np.ndarray:
        return self.locations if self.sensed is None else self.sensed

    @property
    def k(self) -> int:
        return self.features.shape[1]

    def take(self, k: int) -> "Traversals":
        """The first ``k`` contacts of every sweep."""
        k = check.count(k, "k", minimum=2)
        if k > self.k:
            raise check.RankorderError(f"k must be <= {self.k} (contacts per sweep), got {k}")
        return replace(self, features=self.features[:, :k], locations=self.locations[:, :k],
                       onsets=self.onsets[:, :k], directions=self.directions[:, :k - 1],
                       sensed=None if self.sensed is None else self.sensed[:, :k],
                       spike_jitter=None if self.spike_jitter is None else self.spike_jitter[:, :k])

    def subset(self, mask: np.ndarray) -> "Traversals":
        return replace(self, features=self.features[mask], locations=self.locations[mask],
                       onsets=self.onsets[mask], directions=self.directions[mask], labels=self.labels[mask],
                       arrangement=self.arrangement[mask],
                       sensed=None if self.sensed is None else self.sensed[mask],
                       spike_jitter=None if self.spike_jitter is None else self.spike_jitter[mask])


def concat(batches: list[Traversals]) -> Traversals:
    if len({b.k for b in batches}) != 1:
        raise check.RankorderError(f"traversal batches must share k, got {[b.k for b in batches]}")
    sensed = None if any(b.sensed is None for b in batches) else np.concatenate([b.sensed for b in batches])
    jitter = None if all(b.spike_jitter is None for b in batches) else np.concatenate(
        [np.zeros(b.features.shape) if b.spike_jitter is None else b.spike_jitter for b in batches])
    return Traversals(
        features=np.concatenate([b.features for b in batches]),
        locations=np.concatenate([b.locations for b in batches]),
        onsets=np.concatenate([b.onsets for b in batches]),
        directions=np.concatenate([b.directions for b in batches]),
        labels=np.concatenate([b.labels for b in batches]),
        arrangement=np.concatenate([b.arrangement for b in batches]),
        velocity=batches[0].velocity, sensed=sensed, spike_jitter=jitter)


# ---------------------------------------------------------------- noise models

def coordinate_noise(trav: Traversals, sigma: float, rng: np.random.Generator) -> Traversals:
    """Sensed coordinates: every contact location plus isotropic Gaussian noise of s.d. ``sigma`` (world units)."""
    sigma = check.in_range(sigma, "sigma", 0.0, np.inf, hi_open=True)
    return replace(trav, sensed=trav.locations + sigma * rng.standard_normal(trav.locations.shape))


def feature_noise(x: np.ndarray, sigma: float, model: str, rng: np.random.Generator) -> np.ndarray:
    """Noise on features: the experiments' ``add_noise`` (``feature``: additive, clipped; ``multiplicative``)."""
    if model not in NOISE_MODELS:
        raise check.RankorderError(f"noise_model must be one of {NOISE_MODELS}, got {model!r}")
    return add_noise(x, sigma, model, rng)


def motor_onsets(path_lengths: np.ndarray, velocity: float, velocity_noise: float,
                 rng: np.random.Generator) -> np.ndarray:
    """Onsets of contacts from the path length of each move (T, k-1): ``cumsum(length / v_executed)``.

    The executed speed of each move is ``velocity * exp(N(0, velocity_noise))``:
    the decoder's uniform-velocity assumption is then wrong by that factor.
    """
    velocity = check.positive(velocity, "velocity")
    velocity_noise = check.in_range(velocity_noise, "velocity_noise", 0.0, np.inf, hi_open=True)
    v = velocity * np.exp(velocity_noise * rng.standard_normal(path_lengths.shape))
    dt = np.maximum(path_lengths, 1e-9) / v
    return np.concatenate([np.zeros(path_lengths.shape[:-1] + (1,)), np.cumsum(dt, axis=-1)], axis=-1)


# ---------------------------------------------------------------- families

def prototypes(alphabet: int, n_features: int, rng: np.random.Generator) -> np.ndarray:
    """``alphabet`` feature vectors over ``n_features`` neurons with distinct rank orders.

    Each symbol's activations are the levels ``linspace(0.95, 0.05, F)``
    assigned to neurons by a random permutation, so symbols differ in which
    neuron fires first (what the rank-order encoder sees) and not in total.
    """
    alphabet = check.count(alphabet, "alphabet")
    n_features = check.count(n_features, "n_features", minimum=2)
    n_perm = int(np.prod(np.arange(1, n_features + 1)))
    if alphabet > n_perm:
        raise check.RankorderError(f"alphabet must be <= {n_perm} (distinct orders of {n_features} features), "
                                   f"got {alphabet}")
    levels = np.linspace(0.95, 0.05, n_features)
    seen: set[tuple[int, ...]] = set()
    out = []
    while len(out) < alphabet:
        perm = tuple(int(i) for i in rng.permutation(n_features))
        if perm in seen:
            continue
        seen.add(perm)
        v = np.empty(n_features)
        v[list(perm)] = levels
        out.append(v)
    return np.stack(out)


def layout(arrangement: str, length: int, spacing: float, rng: np.random.Generator) -> np.ndarray:
    """Contact locations (L, 3) of one object, in sweep order.

    ``line``: evenly spaced along x; ``jitter``: gaps drawn from
    ``spacing * U(0.5, 1.5)``; ``circle``: evenly on a circle (a closed
    loop); ``grid``: a raster of rows ``ceil(sqrt(L))`` wide, swept
    boustrophedon (the motor direction turns at every row end).
    """
    if arrangement not in ARRANGEMENTS:
        raise check.RankorderError(f"arrangement must be one of {ARRANGEMENTS}, got {arrangement!r}")
    spacing = check.positive(spacing, "spacing")
    pos = np.zeros((length, 3))
    if arrangement == "line":
        pos[:, 0] = spacing * np.arange(length)
    elif arrangement == "jitter":
        pos[1:, 0] = np.cumsum(spacing * rng.uniform(0.5, 1.5, length - 1))
    elif arrangement == "circle":
        radius = spacing * length / (2 * np.pi)
        a = 2 * np.pi * np.arange(length) / length
        pos[:, 0], pos[:, 1] = radius * np.cos(a), radius * np.sin(a)
    else:
        w = int(np.ceil(np.sqrt(length)))
        row, col = np.divmod(np.arange(length), w)
        col = np.where(row % 2 == 0, col, w - 1 - col)
        pos[:, 0], pos[:, 1] = spacing * col, spacing * row
    return pos


def make_family(n_objects: int = 20, n_features: int = 6, alphabet: int = 5, length: int = 12,
                arrangement: str = "jitter", spacing: float = 2.0, seed: int = 0) -> Family:
    """``n_objects`` objects, each a random sequence of ``length`` symbols from ``alphabet`` prototypes."""
    n_objects = check.count(n_objects, "n_objects")
    if n_objects > MAX_OBJECTS:
        raise check.RankorderError(f"n_objects must be <= {MAX_OBJECTS}, got {n_objects}")
    length = check.count(length, "length", minimum=2)
    rng = np.random.default_rng([seed, 1])
    protos = prototypes(alphabet, n_features, rng)
    symbols = rng.integers(0, protos.shape[0], (n_objects, length))
    positions = np.stack([layout(arrangement, length, spacing, rng) for _ in range(n_objects)])
    return Family(f"random-{arrangement}", protos, symbols, positions, np.arange(n_objects),
                  np.zeros(n_objects, int), closed=arrangement == "circle",
                  class_names=tuple(f"object {i}" for i in range(n_objects)))


def arrangement_family(n_classes: int = 4, parts: int = 4, part_length: int = 2, n_features: int = 6,
                       spacing: float = 2.0, seed: int = 0) -> Family:
    """Classes that share one feature multiset and differ only in the order *within* their parts.

    The alphabet has ``parts * part_length`` symbols; every class uses each
    symbol once, cut into ``parts`` ordered chunks (its local structure, e.g.
    an edge met just before a curve). An *arrangement* is an order of the
    chunks along the object; there are ``parts!`` of them per class. Summed
    features are identical for every class and arrangement, so an
    order-blind code is at chance by construction.
    """
    n_classes = check.count(n_classes, "n_classes", minimum=2)
    parts = check.count(parts, "parts", minimum=2)
    part_length = check.count(part_length, "part_length", minimum=2)
    rng = np.random.default_rng([seed, 2])
    alphabet = parts * part_length
    protos = prototypes(alphabet, n_features, rng)
    chunks = []
    seen = set()
    while len(chunks) < n_classes:  # distinct within-part structure per class
        c = rng.permutation(alphabet).reshape(parts, part_length)
        key = frozenset(tuple(int(s) for s in row) for row in c)
        if key in seen:
            continue
        seen.add(key)
        chunks.append(c)
    orders = list(itertools.permutations(range(parts)))
    symbols, labels, arr = [], [], []
    for c, ch in enumerate(chunks):
        for a, order in enumerate(orders):
            symbols.append(ch[list(order)].reshape(-1))
            labels.append(c)
            arr.append(a)
    symbols = np.array(symbols)
    positions = np.broadcast_to(layout("line", alphabet, spacing, rng), (len(symbols), alphabet, 3)).copy()
    return Family(f"arrangements-{n_classes}x{parts}x{part_length}", protos, symbols, positions,
                  np.array(labels), np.array(arr), class_names=tuple(f"class {i}" for i in range(n_classes)))


def traverse(family: Family, instances: np.ndarray, k: int, rng: np.random.Generator, *,
             feature_sigma: float = 0.1, noise_model: str = "feature", velocity: float = 10.0,
             velocity_noise: float = 0.05, start: str = "random") -> Traversals:
    """One sweep of ``k`` consecutive contacts over each object instance in ``instances``.

    ``start="random"`` begins at a random contact (any contact on a closed
    loop, else one that leaves ``k`` contacts ahead); ``"first"`` at contact 0.
    """
    instances = np.asarray(instances, dtype=int)
    L = family.symbols.shape[1]
    k = check.count(k, "k", minimum=2)
    if k > L:
        raise check.RankorderError(f"k must be <= {L} (contacts per object), got {k}")
    if start not in ("random", "first"):
        raise check.RankorderError(f"start must be 'random' or 'first', got {start!r}")
    T = instances.size
    if start == "first":
        s = np.zeros(T, int)
    else:
        s = rng.integers(0, L if family.closed else L - k + 1, T)
    idx = (s[:, None] + np.arange(k)) % L
    sym = family.symbols[instances[:, None], idx]
    loc = family.positions[instances[:, None], idx]
    step = np.diff(loc, axis=1)
    feats = feature_noise(family.prototypes[sym], feature_sigma, noise_model, rng)
    onsets = motor_onsets(np.linalg.norm(step, axis=-1), velocity, velocity_noise, rng)
    return Traversals(feats, loc, onsets, np.arctan2(step[..., 1], step[..., 0]), family.labels[instances],
                      family.arrangement[instances], float(velocity))
