"""The traversal network's parameters: :class:`TraversalParams`, the names that depend on a class, and the
parameters written into a network's metadata and read back from it (:func:`params_of`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rankorder import _checks as check
from rankorder.errors import RankorderError
from rankorder.model.network import Network
from rankorder.model.projections import STDP


@dataclass(frozen=True)
class TraversalParams:
    """The network form's constants (docs/network.md explains each)."""

    n_features: int
    n_classes: int
    contacts: int = 3            # contacts per traversal (sets the accumulator's range)
    levels: int = 32             # thresholds per detector: graded evidence
    contact_period: float = 0.060  # mean time between contact onsets (regular stimuli use exactly this)
    rest: float = 0.300          # training: silence between traversals (STDP traces of one fade before the next)
    dt: float = 0.001
    tau_base: float = 0.010      # the encoder's packet length
    w_init: float = 1.0          # initial plastic weight: room for depression above w_min
    w_max: float = 2.0
    lam: float = 1.0             # accumulator retention per contact period (1: no leak)
    ramp: int = 1                # weight of each readout ramp spike: evidence within ramp of the best ties
    shared_teacher: bool = True  # one teach relay per feature for all classes (False: one per class and feature)
    plasticity: STDP | None = None  # default: the paper's window with [0, w_max] bounds

    def __post_init__(self) -> None:
        for f, lo in (("n_features", 1), ("n_classes", 1), ("contacts", 2), ("levels", 1), ("ramp", 1)):
            object.__setattr__(self, f, check.integer(getattr(self, f), f"traversal network {f}", lo))
        if not isinstance(self.shared_teacher, (bool, np.bool_)):
            raise RankorderError(f"traversal network shared_teacher must be true or false, got {self.shared_teacher!r}")
        object.__setattr__(self, "shared_teacher", bool(self.shared_teacher))
        for f in ("contact_period", "rest", "dt", "tau_base"):
            check.positive(getattr(self, f), f"traversal network {f}")
        if self.plasticity is None:
            object.__setattr__(self, "plasticity", STDP(w_min=0.0, w_max=self.w_max))
        if not self.plasticity.w_min <= self.w_init <= self.plasticity.w_max:
            raise RankorderError(f"traversal network w_init must be in [w_min, w_max], got {self.w_init}")
        if self.period_steps < self.min_interval_steps:
            raise RankorderError(f"traversal network contact_period ({self.contact_period} s) is shorter than the "
                                 f"{self.min_interval_steps * self.dt:g} s a packet needs to be paired and cleared")
        if self.rest_steps < 2 * self.settle_steps:
            raise RankorderError(f"traversal network rest ({self.rest} s) must be at least "
                                 f"{2 * self.settle_steps * self.dt:g} s: a traversal's last packet is settled and "
                                 f"forgotten within it")

    @property
    def period_steps(self) -> int:
        return int(round(self.contact_period / self.dt))

    @property
    def slots(self) -> int:
        """K: the steps a packet's spikes can fall on after its first (rank times < tau_base)."""
        return int(round(self.tau_base / self.dt)) + 1

    @property
    def min_interval_steps(self) -> int:
        """Shortest onset-to-onset interval the network handles (docs/network.md, step arithmetic)."""
        return 2 * self.slots - 1

    @property
    def rest_steps(self) -> int:
        return int(round(self.rest / self.dt))

    @property
    def s_max(self) -> float:
        """Largest causal sum a detector can see: every previous-packet synapse at w_max."""
        return self.n_features * self.plasticity.w_max

    @property
    def delta(self) -> float:
        return self.s_max / self.levels

    @property
    def gate(self) -> float:
        return 2.0 * self.s_max + 1.0

    @property
    def strong(self) -> float:
        """Teacher and flush weight: fires a detector whatever its state (v >= -gate)."""
        return 2.0 * self.gate + 1.0

    @property
    def silence(self) -> float:
        """Training bias of the classes not taught (docs/network.md, "Training, confined to one class"): 2 g per
        step outweighs a gate and the arrivals (< 2 g together); a shared teacher's spike (2 g + 1) comes at most
        once per packet, at least 2 K - 1 steps apart, which take 2 g (2 K - 1) away. Loihi 2's bias range at
        the network's fixed-point scale holds 2 g (not 2 (2 g + 1))."""
        return 2.0 * self.gate

    @property
    def teachers(self) -> int:
        """``teach`` relays: one per feature, or one per class and feature."""
        return self.n_features * (1 if self.shared_teacher else self.n_classes)

    @property
    def max_evidence(self) -> int:
        return (self.contacts - 1) * self.n_features * self.levels

    @property
    def readout_steps(self) -> int:
        """Ramp steps until an accumulator with no evidence crosses ``max_evidence + 1/2`` (and its spike is seen)."""
        return self.max_evidence // self.ramp + 2

    @property
    def settle_steps(self) -> int:
        """Steps from a packet's onset until its flush has reached the accumulator."""
        return self.slots + 10

    @property
    def trial_steps(self) -> int:
        """Steps of one regular test trial: the contacts, the last packet's processing, the readout ramp."""
        return (self.contacts - 1) * self.period_steps + self.settle_steps + self.readout_steps


def detector(c: int) -> str:
    """The name of class ``c``'s detector population."""
    return f"detect_{c}"


def plastic(c: int) -> str:
    """The name of class ``c``'s plastic projection (``previous`` -> its detectors)."""
    return f"order_{c}"


#: the parameters a network's metadata records, by type
INT_KEYS = ("n_features", "n_classes", "contacts", "levels", "ramp")
BOOL_KEYS = ("shared_teacher",)
FLOAT_KEYS = ("contact_period", "rest", "tau_base", "w_init", "w_max", "lam")
#: what a network file written before a key existed was built with
EARLIER = {"ramp": 1, "shared_teacher": False}


def metadata(p: TraversalParams) -> dict[str, str]:
    """What ``traversal_network`` writes into its network's metadata, for :func:`params_of` to read back."""
    return {"builder": "traversal_network", **{k: repr(getattr(p, k)) for k in FLOAT_KEYS + INT_KEYS + BOOL_KEYS}}


def params_of(net: Network) -> TraversalParams:
    """Recover the builder's parameters from a traversal network (its metadata)."""
    meta = dict(net.metadata)
    if meta.get("builder") != "traversal_network":
        raise RankorderError(f"network {net.name!r} was not built by traversal_network")
    missing = [k for k in INT_KEYS if k not in meta and k not in EARLIER]
    if missing:
        raise RankorderError(f"network {net.name!r}: its traversal_network metadata lacks {missing[0]!r}")
    kw = {k: int(meta[k]) if k in meta else EARLIER[k] for k in INT_KEYS}
    kw.update({k: float(meta[k]) for k in FLOAT_KEYS if k in meta})
    kw.update({k: meta[k] == "True" if k in meta else EARLIER[k] for k in BOOL_KEYS})
    rule = net.projection(plastic(0)).plasticity
    return TraversalParams(dt=net.dt, plasticity=rule, **kw)
