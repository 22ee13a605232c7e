"""Populations: current-based LIF neurons and spike sources."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from rankorder import _checks as check
from rankorder.errors import RankorderError


def _arrays_equal(a, b) -> bool:
    if type(a) is not type(b):
        return False
    for f in a.__dataclass_fields__:
        x, y = getattr(a, f), getattr(b, f)
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            if not (isinstance(x, np.ndarray) and isinstance(y, np.ndarray) and x.shape == y.shape
                    and np.array_equal(x, y)):
                return False
        elif x != y:
            return False
    return True


@dataclass(frozen=True, eq=False)
class LIF:
    """CUBA LIF population, Lava 0.10's floating-point LIF (``AbstractPyLifModelFloat``, LIFReset, LIFRefractory).

    One step ``k`` of every neuron, in this order: the contract every backend is
    graded against (docs/semantics.md quotes this block, tests/model/test_contracts.py
    holds the two equal)::

        # a run starts from rest: u = v = 0, refractory_end = -1
        if reset_interval > 0 and k % reset_interval == reset_offset:
            u = 0; v = 0                                   # Lava LIFReset
        u = u * (1 - du) + a_in[k]
        v = v * (1 - dv) + u + bias                        # only where refractory_end < k
        s = v > vth                                        # strict
        v[s] = 0                                           # u is not reset
        refractory_end[s] = k + refractory                 # Lava LIFRefractory

    ``a_in[k]`` is the sum of every projection's weights sent to arrive at
    step ``k`` (:class:`~rankorder.model.Projection`). ``u``, ``v``, ``vth``,
    ``bias`` and the weights share one unit, the model's voltage unit: a spike
    through weight ``w`` adds ``w`` to ``u``. Every value is an IEEE 754
    binary64 number (``float``, float64 arrays) and each operation above is
    rounded once, left to right (``1 - du`` and ``1 - dv`` too). A neuron is
    refractory while ``refractory_end >= k``: ``v`` stays 0 for ``refractory``
    steps after a spike, ``u`` keeps integrating.
    """

    #: identifier (letters, digits, ``_``, ``-``), unique among populations and inputs
    name: str
    #: number of neurons, integer >= 1
    size: int
    #: decay of ``u`` per step, dimensionless, in [0, 1] (0: ``u`` never decays; 1: ``u = a_in[k]``); float64
    du: float
    #: decay of ``v`` per step, dimensionless, in [0, 1] (0: ``v`` never decays; 1: no memory); float64
    dv: float
    #: spike threshold (``v > vth``, strict), voltage unit, any finite number; float64
    vth: float
    #: added to ``v`` every step where not refractory, voltage unit per step, finite; float64, shape (size,)
    #: (a number fills it); a run may replace it
    bias: np.ndarray = field(default=0.0)  # type: ignore[assignment]
    #: steps ``v`` is held at 0 after a spike, integer >= 0 (0: none); not with ``reset_interval``
    refractory: int = 0
    #: steps between scheduled resets of ``u`` and ``v``, integer >= 0 (0: none)
    reset_interval: int = 0
    #: the step within each ``reset_interval`` at which ``u`` and ``v`` are zeroed, integer in [0, reset_interval)
    reset_offset: int = 0

    def __post_init__(self) -> None:
        what = f"population {self.name!r}"
        check.name(self.name, "population")
        object.__setattr__(self, "size", check.integer(self.size, f"{what}: size", 1))
        object.__setattr__(self, "du", check.decay(self.du, f"{what}: du"))
        object.__setattr__(self, "dv", check.decay(self.dv, f"{what}: dv"))
        object.__setattr__(self, "vth", check.real(self.vth, f"{what}: vth"))
        object.__setattr__(self, "bias", check.array(self.bias, f"{what}: bias", (self.size,)))
        object.__setattr__(self, "refractory", check.integer(self.refractory, f"{what}: refractory", 0))
        object.__setattr__(self, "reset_interval", check.integer(self.reset_interval, f"{what}: reset_interval", 0))
        object.__setattr__(self, "reset_offset", check.integer(self.reset_offset, f"{what}: reset_offset", 0))
        if self.reset_interval and self.reset_offset >= self.reset_interval:
            raise RankorderError(f"{what}: reset_offset must be < reset_interval ({self.reset_interval}), "
                                 f"got {self.reset_offset}")
        if self.reset_interval and self.refractory:
            raise RankorderError(f"{what}: refractory and reset_interval cannot be combined (Lava has no such model)")

    @classmethod
    def from_time_constants(cls, name: str, size: int, tau_syn: float, tau_mem: float, dt: float, vth: float,
                            **kwargs) -> "LIF":
        """``du = 1 - exp(-dt / tau_syn)``, ``dv = 1 - exp(-dt / tau_mem)`` (exact exponential decay)."""
        what = f"population {name!r}"
        tau_syn = check.positive(tau_syn, f"{what}: tau_syn")
        tau_mem = check.positive(tau_mem, f"{what}: tau_mem")
        dt = check.positive(dt, f"{what}: dt")
        return cls(name, size, 1.0 - math.exp(-dt / tau_syn), 1.0 - math.exp(-dt / tau_mem), vth, **kwargs)

    def __eq__(self, other: object) -> bool:
        return _arrays_equal(self, other)

    __hash__ = None  # type: ignore[assignment]


@dataclass(frozen=True)
class LatencyInput:
    """Rank-order input: each contact's feature vector -> one spike packet (:mod:`rankorder.latency`'s rule).

    Contact ``t`` starts at ``t * contact_period``; its packet's spikes follow
    at the encoder's rank times (``tau_base * rank / n_active``). Neuron ``i``
    of contact ``t`` spikes at step ``round((t * contact_period + tau_base *
    rank / n_active) / dt)`` when its feature is above ``threshold``.
    """

    #: identifier (letters, digits, ``_``, ``-``), unique among populations and inputs
    name: str
    #: number of neurons (features per contact), integer >= 1
    size: int
    #: time from one contact's packet to the next, seconds, > 0; float64
    contact_period: float = 0.060
    #: the rank code's span: rank r of n active neurons spikes r / n of it after the onset, seconds, in
    #: (0, contact_period); float64
    tau_base: float = 0.010
    #: a neuron is active (spikes) where its feature is > threshold (strict), feature unit, >= 0; float64
    threshold: float = 0.1

    def __post_init__(self) -> None:
        what = f"input {self.name!r}"
        check.name(self.name, "input")
        object.__setattr__(self, "size", check.integer(self.size, f"{what}: size", 1))
        object.__setattr__(self, "contact_period", check.positive(self.contact_period, f"{what}: contact_period"))
        object.__setattr__(self, "tau_base", check.positive(self.tau_base, f"{what}: tau_base"))
        object.__setattr__(self, "threshold", check.real(self.threshold, f"{what}: threshold", 0.0))
        if self.tau_base >= self.contact_period:
            raise RankorderError(f"{what}: tau_base ({self.tau_base}) must be shorter than contact_period "
                                 f"({self.contact_period}) so packets do not overlap")


@dataclass(frozen=True)
class SpikeInput:
    """Explicit spike source: ``spike_times[i]`` are neuron ``i``'s times in seconds (a run may replace them).

    A spike at ``t`` falls on step ``round(t / dt)``; two of one neuron in one step are refused.
    """

    #: identifier (letters, digits, ``_``, ``-``), unique among populations and inputs
    name: str
    #: number of neurons, integer >= 1
    size: int
    #: per neuron, its spike times, seconds, finite and >= 0, float64; one row per neuron, or none (silent)
    spike_times: tuple[tuple[float, ...], ...] = ()

    def __post_init__(self) -> None:
        what = f"input {self.name!r}"
        check.name(self.name, "input")
        object.__setattr__(self, "size", check.integer(self.size, f"{what}: size", 1))
        times = tuple(tuple(float(t) for t in row) for row in self.spike_times)
        if times and len(times) != self.size:
            raise RankorderError(f"{what}: spike_times must have one row per neuron ({self.size}), got {len(times)}")
        for i, row in enumerate(times):
            for t in row:
                if not math.isfinite(t) or t < 0:
                    raise RankorderError(f"{what}: spike_times[{i}] has a spike at {t!r}; spikes must be at t >= 0")
        object.__setattr__(self, "spike_times", times)


Input = LatencyInput | SpikeInput
