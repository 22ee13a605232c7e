"""The declarative network: populations, inputs, projections, and how a decision is read."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from rankorder import _checks as check
from rankorder.errors import RankorderError
from rankorder.model.populations import LIF, Input, LatencyInput, SpikeInput
from rankorder.model.projections import Projection

RULES = ("first_spike", "most_spikes")
TIES = ("lowest_index", "none")


def leak_from_lambda(lam: float, contact_period: float, dt: float) -> float:
    """``dv`` such that the voltage keeps the fraction ``lam`` of itself over one contact period."""
    return 1.0 - lam ** (dt / contact_period)


@dataclass(frozen=True)
class Readout:
    """Declares the accumulator population (one neuron per class) and its decision rule.

    ``first_spike``: the class whose neuron fires first; ``most_spikes``: the
    class with most spikes. ``tie``: ``lowest_index`` picks the lowest class
    among the tied ones, ``none`` returns -1. No spike at all gives -1.
    The accumulator's voltage keeps the fraction ``lam`` over each
    ``contact_period`` (its ``dv`` must equal ``leak_from_lambda``).
    """

    #: the accumulator: a population of the network, one neuron per class
    population: str
    #: the fraction of its voltage the accumulator keeps over one contact period, in [0, 1]; float64
    lam: float = 1.0
    #: the period over which ``lam`` holds, seconds, > 0; float64
    contact_period: float = 0.060
    #: ``first_spike`` or ``most_spikes``
    rule: str = "first_spike"
    #: ``lowest_index`` or ``none`` (a tie gives -1)
    tie: str = "lowest_index"

    def __post_init__(self) -> None:
        object.__setattr__(self, "lam", check.real(self.lam, "readout lam", 0.0, 1.0))
        object.__setattr__(self, "contact_period", check.positive(self.contact_period, "readout contact_period"))
        if self.rule not in RULES:
            raise RankorderError(f"readout rule must be one of {RULES}, got {self.rule!r}")
        if self.tie not in TIES:
            raise RankorderError(f"readout tie must be one of {TIES}, got {self.tie!r}")


@dataclass(frozen=True, eq=False)
class Network:
    """A spiking network as pure data. ``dt`` in seconds (default 1 ms).

    Each step ``k`` (docs/semantics.md): inputs emit their step-``k`` spikes, every
    population takes one :class:`LIF` step, every projection sends its pre spikes
    (:class:`Projection`), every plastic projection learns (:class:`STDP`).
    """

    #: the LIF populations, names unique among populations and inputs
    populations: tuple[LIF, ...]
    #: the spike sources, ``LatencyInput`` or ``SpikeInput``: no state, they only send
    inputs: tuple[Input, ...] = ()
    #: from a population or input to a population; each one's ``shape`` is filled in from the sizes
    projections: tuple[Projection, ...] = ()
    #: how a decision is read, or None
    readout: Readout | None = None
    #: the step, seconds, > 0; float64
    dt: float = 0.001
    #: a label, written to files
    name: str = "network"
    #: (key, value) strings, unique keys, carried through files
    metadata: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "dt", check.positive(self.dt, "network dt"))
        object.__setattr__(self, "populations", tuple(self.populations))
        object.__setattr__(self, "inputs", tuple(self.inputs))
        object.__setattr__(self, "metadata", tuple((str(k), str(v)) for k, v in dict(self.metadata).items()))
        for p in self.populations:
            if not isinstance(p, LIF):
                raise RankorderError(f"populations must be LIF, got {type(p).__name__} {getattr(p, 'name', p)!r}")
        for i in self.inputs:
            if not isinstance(i, (LatencyInput, SpikeInput)):
                raise RankorderError(f"inputs must be LatencyInput or SpikeInput, got {type(i).__name__}")
        names = [p.name for p in self.populations] + [i.name for i in self.inputs]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise RankorderError(f"population and input names must be unique, got duplicates {sorted(dup)}")
        sizes = {p.name: p.size for p in self.populations} | {i.name: i.size for i in self.inputs}
        lif = {p.name for p in self.populations}
        projs, seen = [], set()
        for pr in self.projections:
            if pr.name in seen:
                raise RankorderError(f"projection names must be unique, got {pr.name!r} twice")
            seen.add(pr.name)
            if pr.pre not in sizes:
                raise RankorderError(f"projection {pr.name!r}: unknown population or input {pr.pre!r} (pre); known: {names}")
            if pr.post not in lif:
                raise RankorderError(f"projection {pr.name!r}: unknown population {pr.post!r} (post; inputs only send); "
                                     f"known: {sorted(lif)}")
            shape = (sizes[pr.pre], sizes[pr.post])
            if pr.shape is None:
                pr = pr.placed(shape)
            elif pr.shape != shape:
                raise RankorderError(f"projection {pr.name!r}: weights have shape {pr.shape}, but {pr.pre!r} -> "
                                     f"{pr.post!r} needs {shape}")
            projs.append(pr)
        object.__setattr__(self, "projections", tuple(projs))
        if self.readout is not None:
            r = self.readout
            if r.population not in lif:
                raise RankorderError(f"readout: unknown population {r.population!r}; known: {sorted(lif)}")
            dv = leak_from_lambda(r.lam, r.contact_period, self.dt)
            got = self.population(r.population).dv
            if not math.isclose(got, dv, rel_tol=1e-12, abs_tol=1e-15):
                raise RankorderError(f"readout: population {r.population!r} has dv = {got!r}, but lam = {r.lam} "
                                     f"per contact period {r.contact_period} s needs dv = {dv!r}")
        for i in self.inputs:
            if isinstance(i, SpikeInput):
                for row in i.spike_times:
                    steps = [self.step_of(t) for t in row]
                    if len(set(steps)) != len(steps):
                        raise RankorderError(f"input {i.name!r}: two spikes of one neuron fall in one step "
                                             f"(dt = {self.dt} s)")

    # lookup ---------------------------------------------------------------------------------------------
    def _find(self, items: tuple, name: str, what: str):
        for x in items:
            if x.name == name:
                return x
        raise RankorderError(f"unknown {what} {name!r}; known: {[x.name for x in items]}")

    def population(self, name: str) -> LIF:
        return self._find(self.populations, name, "population")

    def input(self, name: str) -> Input:
        return self._find(self.inputs, name, "input")

    def projection(self, name: str) -> Projection:
        return self._find(self.projections, name, "projection")

    def size(self, name: str) -> int:
        return self._find(self.populations + self.inputs, name, "population or input").size

    @property
    def plastic_projections(self) -> tuple[Projection, ...]:
        """The projections whose ``plasticity`` is set, in network order."""
        return tuple(p for p in self.projections if p.plasticity is not None)

    def step_of(self, t: float) -> int:
        """The step of a spike at time ``t`` (seconds): ``round(t / dt)``."""
        return int(round(t / self.dt))

    def with_weights(self, weights: dict[str, np.ndarray]) -> "Network":
        """A copy whose named projections carry the given (e.g. trained) weights: each a dense (pre, post)
        matrix, one weight per synapse, or a number (:meth:`Projection.with_weights`)."""
        unknown = set(weights) - {p.name for p in self.projections}
        if unknown:
            raise RankorderError(f"with_weights: unknown projections {sorted(unknown)}")
        projs = tuple(p.with_weights(weights[p.name]) if p.name in weights else p for p in self.projections)
        return dataclasses.replace(self, projections=projs)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Network):
            return False
        return (self.dt == other.dt and self.name == other.name and self.readout == other.readout
                and self.metadata == other.metadata and self.inputs == other.inputs
                and len(self.populations) == len(other.populations)
                and all(a == b for a, b in zip(self.populations, other.populations))
                and len(self.projections) == len(other.projections)
                and all(a == b for a, b in zip(self.projections, other.projections)))

    __hash__ = None  # type: ignore[assignment]
