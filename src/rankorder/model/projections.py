"""Projections between populations; ``plasticity`` (a :class:`rankorder.plasticity.STDP` rule) makes one plastic."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rankorder import _checks as check
from rankorder.errors import RankorderError
from rankorder.model.populations import _arrays_equal
from rankorder.plasticity import STDP

CONNECTORS = ("one_to_one", "all_to_all", "explicit")
SIGNS = ("excitatory", "inhibitory")


@dataclass(frozen=True, eq=False)
class Projection:
    """Synapses from ``pre`` (a population or input) to ``post`` (a population).

    ``weights`` are magnitudes (>= 0), shape (pre.size, post.size); ``sign``
    applies to all of them. ``connector`` says which synapses exist:
    ``one_to_one`` (the diagonal), ``all_to_all`` (every pair), ``explicit``
    (where ``mask`` is true). A scalar weight fills every existing synapse.
    ``delay`` is in steps (>= 1): a spike at step k reaches ``post`` at k + delay.
    """

    name: str
    pre: str
    post: str
    connector: str
    weights: np.ndarray
    delay: int = 1
    sign: str = "excitatory"
    plasticity: STDP | None = None
    mask: np.ndarray | None = field(default=None)
    shape: tuple[int, int] | None = None  # (pre size, post size); Network fills it in for a scalar weight

    def __post_init__(self) -> None:
        what = f"projection {self.name!r}"
        check.name(self.name, "projection")
        if self.connector not in CONNECTORS:
            raise RankorderError(f"{what}: connector must be one of {CONNECTORS}, got {self.connector!r}")
        if self.sign not in SIGNS:
            raise RankorderError(f"{what}: sign must be one of {SIGNS}, got {self.sign!r}")
        object.__setattr__(self, "delay", check.integer(self.delay, f"{what}: delay", 1))
        if self.plasticity is not None and self.sign != "excitatory":
            raise RankorderError(f"{what}: plasticity is only supported on excitatory projections")
        if self.shape is None:
            w = np.asarray(self.weights, dtype=float)
            if w.ndim == 0 and self.mask is None:
                return  # a scalar weight: the network fills in the shape (see Network)
            if w.ndim != 2 and self.mask is not None:
                w = np.broadcast_to(w, np.shape(self.mask))
            if w.ndim != 2:
                raise RankorderError(f"{what}: weights must be a scalar or a (pre, post) matrix, got shape {w.shape}")
            object.__setattr__(self, "shape", tuple(int(s) for s in w.shape))
        n_pre, n_post = self.shape
        if self.connector == "one_to_one" and n_pre != n_post:
            raise RankorderError(f"{what}: one_to_one needs equal sizes, got pre {n_pre} and post {n_post}")
        if self.connector == "explicit":
            if self.mask is None:
                raise RankorderError(f"{what}: an explicit connector needs a mask")
            mask = check.array(self.mask, f"{what}: mask", (n_pre, n_post), dtype=bool)
        elif self.connector == "one_to_one":
            mask = check.array(np.eye(n_pre, dtype=bool), f"{what}: mask", (n_pre, n_post), dtype=bool)
        else:
            mask = check.array(True, f"{what}: mask", (n_pre, n_post), dtype=bool)
        object.__setattr__(self, "mask", mask)
        w = np.asarray(check.array(self.weights, f"{what}: weights", (n_pre, n_post))) * mask
        if np.any(w < 0):
            raise RankorderError(f"{what}: weights are magnitudes and must be >= 0 (use sign='inhibitory'), "
                                 f"got {w.min()!r}")
        if self.plasticity is not None:
            p = self.plasticity
            bad = mask & ((w < p.w_min) | (w > p.w_max))
            if np.any(bad):
                raise RankorderError(f"{what}: initial weights must lie in [w_min, w_max] = [{p.w_min}, {p.w_max}], "
                                     f"got {w[bad].flat[0]!r}")
        w.setflags(write=False)
        object.__setattr__(self, "weights", w)

    @property
    def signed_weights(self) -> np.ndarray:
        return self.weights if self.sign == "excitatory" else -self.weights

    @property
    def n_synapses(self) -> int:
        return int(self.mask.sum())

    def __eq__(self, other: object) -> bool:
        return _arrays_equal(self, other)

    __hash__ = None  # type: ignore[assignment]
