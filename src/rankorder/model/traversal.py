"""The paper's model as a spiking network: order detectors learn, by STDP, which features follow which.

See docs/network.md for the equations. In short, with T = one contact period:

- ``contacts`` (latency input) -> ``features`` (relay LIF): packet t's spikes.
- ``features`` -> ``previous`` (relay LIF), delay T + 1: packet t-1 replayed
  on top of packet t, so a pre spike of rank time r_p arrives where a current
  spike of rank time r_p would.
- ``previous`` -> ``detect_c`` (plastic, all-to-all, STDP) for each class c:
  detector (j, l) integrates the weights of the previous-packet spikes that
  arrived before feature j fires in the current packet.
- ``features`` -> ``detect_c`` gate (+g, delay 1) and cancel (-g, delay 2):
  detector (j, l) can fire only in the step feature j's gate arrives, and
  fires iff that causal sum exceeds its level (l + 1/2) * delta. Its spike
  count over the levels is the causal alignment sum, quantised.
- ``detect_c`` -> ``accumulator`` neuron c (weight 1); a ``readout`` ramp
  after the last contact makes the accumulator with most detector spikes
  fire first (decision rule ``first_spike``, ties to the lowest class).

Training a class: its detectors get a teacher bias (every level fires at every
gate), the other classes' detectors are silenced, STDP on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rankorder.errors import RankorderError
from rankorder.model import _checks as check
from rankorder.model.network import Network, Readout, leak_from_lambda
from rankorder.model.populations import LIF, LatencyInput, SpikeInput
from rankorder.model.projections import STDP, Projection
from rankorder.model.stimulus import latency_raster

RELAY = dict(du=1.0, dv=1.0, vth=0.5)  # memoryless: fires in the step after an input spike


@dataclass(frozen=True)
class TraversalParams:
    """The network form's constants (docs/network.md explains each)."""

    n_features: int
    n_classes: int
    contacts: int = 3            # contacts per traversal (sets the accumulator's range)
    levels: int = 32             # thresholds per detector: graded evidence
    contact_period: float = 0.060
    dt: float = 0.001
    w_init: float = 1.0          # initial plastic weight: room for depression above w_min
    w_max: float = 2.0
    lam: float = 1.0             # accumulator retention per contact period (1: no leak)
    stdp: STDP | None = None     # default: the paper's window with [0, w_max] bounds

    def __post_init__(self) -> None:
        for f, lo in (("n_features", 1), ("n_classes", 1), ("contacts", 2), ("levels", 1)):
            object.__setattr__(self, f, check.integer(getattr(self, f), f"traversal network {f}", lo))
        check.positive(self.contact_period, "traversal network contact_period")
        check.positive(self.dt, "traversal network dt")
        if self.stdp is None:
            object.__setattr__(self, "stdp", STDP(w_min=0.0, w_max=self.w_max))
        if not self.stdp.w_min <= self.w_init <= self.stdp.w_max:
            raise RankorderError(f"traversal network w_init must be in [w_min, w_max], got {self.w_init}")
        if self.period_steps * self.dt < 0.010 + 4 * self.dt + 0.010:
            raise RankorderError(f"traversal network contact_period ({self.contact_period} s) is too short for "
                                 f"10 ms packets to be paired and cleared")

    @property
    def period_steps(self) -> int:
        return int(round(self.contact_period / self.dt))

    @property
    def s_max(self) -> float:
        """Largest causal sum a detector can see: every previous-packet synapse at w_max."""
        return self.n_features * self.stdp.w_max

    @property
    def delta(self) -> float:
        return self.s_max / self.levels

    @property
    def gate(self) -> float:
        return 2.0 * self.s_max + 1.0

    @property
    def max_evidence(self) -> int:
        return (self.contacts - 1) * self.n_features * self.levels

    @property
    def readout_steps(self) -> int:
        return self.max_evidence + 2

    @property
    def trial_steps(self) -> int:
        """Steps of one test trial: the contacts, then the readout ramp."""
        return self.contacts * self.period_steps + self.readout_steps


def detector(c: int) -> str:
    return f"detect_{c}"


def plastic(c: int) -> str:
    return f"order_{c}"


def traversal_network(n_features: int, n_classes: int, **kwargs) -> Network:
    """Build the traversal network (see the module docstring and docs/network.md)."""
    p = TraversalParams(n_features, n_classes, **kwargs)
    n, L, T = p.n_features, p.levels, p.period_steps
    level_bias = -(np.arange(L) + 0.5) * p.delta
    pops = [LIF("features", n, **RELAY), LIF("previous", n, **RELAY)]
    pops += [LIF(detector(c), n * L, du=0.0, dv=1.0, vth=p.gate, bias=np.tile(level_bias, n),
                 reset_interval=T, reset_offset=1) for c in range(p.n_classes)]
    pops.append(LIF("accumulator", p.n_classes, du=1.0, dv=leak_from_lambda(p.lam, p.contact_period, p.dt),
                    vth=p.max_evidence + 0.5))
    inputs = (LatencyInput("contacts", n, contact_period=p.contact_period), SpikeInput("readout", 1))
    gate_mask = np.kron(np.eye(n, dtype=bool), np.ones((1, L), dtype=bool))  # feature j -> detector (j, *)
    projs = [Projection("relay", "contacts", "features", "one_to_one", 1.0, delay=1),
             Projection("replay", "features", "previous", "one_to_one", 1.0, delay=T + 1)]
    for c in range(p.n_classes):
        to_acc = np.zeros((n * L, p.n_classes), dtype=bool)
        to_acc[:, c] = True
        projs += [
            Projection(plastic(c), "previous", detector(c), "all_to_all", p.w_init, delay=1, plasticity=p.stdp),
            Projection(f"gate_{c}", "features", detector(c), "explicit", p.gate, delay=1, mask=gate_mask),
            Projection(f"cancel_{c}", "features", detector(c), "explicit", p.gate, delay=2, sign="inhibitory",
                       mask=gate_mask),
            Projection(f"evidence_{c}", detector(c), "accumulator", "explicit", 1.0, delay=1, mask=to_acc),
        ]
    projs.append(Projection("ramp", "readout", "accumulator", "all_to_all", 1.0, delay=1))
    meta = {"builder": "traversal_network", **{k: repr(getattr(p, k)) for k in
            ("n_features", "n_classes", "contacts", "levels", "contact_period", "w_init", "w_max", "lam")}}
    return Network(tuple(pops), inputs, tuple(projs), Readout("accumulator", p.lam, p.contact_period),
                   dt=p.dt, name="traversal", metadata=tuple(meta.items()))


def params_of(net: Network) -> TraversalParams:
    """Recover the builder's parameters from a traversal network (its metadata)."""
    meta = dict(net.metadata)
    if meta.get("builder") != "traversal_network":
        raise RankorderError(f"network {net.name!r} was not built by traversal_network")
    ints = ("n_features", "n_classes", "contacts", "levels")
    kw = {k: (int(meta[k]) if k in ints else float(meta[k])) for k in ints + ("contact_period", "w_init", "w_max",
                                                                             "lam")}
    stdp = net.projection(plastic(0)).plasticity
    return TraversalParams(dt=net.dt, stdp=stdp, **kw)


def training_stimulus(net: Network, features: np.ndarray) -> tuple[dict[str, np.ndarray], int]:
    """All traversals of one class back to back in one trial, an empty contact after each.

    ``features``: (traversals, contacts, n). Returns (stimulus, steps).
    """
    p = params_of(net)
    x = np.asarray(features, dtype=float)
    if x.ndim != 3 or x.shape[1] != p.contacts:
        raise RankorderError(f"training features must be (traversals, {p.contacts}, {p.n_features}), got {x.shape}")
    padded = np.concatenate([x, np.zeros((x.shape[0], 1, x.shape[2]))], axis=1).reshape(1, -1, x.shape[2])
    raster = latency_raster(net.input("contacts"), padded, net.dt)
    steps = raster.shape[1]
    return {"contacts": raster, "readout": np.zeros((1, steps, 1), dtype=bool)}, steps


def test_stimulus(net: Network, features: np.ndarray) -> tuple[dict[str, np.ndarray], int]:
    """One trial per traversal: its contacts, then the readout ramp (a spike every step)."""
    p = params_of(net)
    x = np.asarray(features, dtype=float)
    if x.ndim != 3 or x.shape[1] != p.contacts:
        raise RankorderError(f"test features must be (trials, {p.contacts}, {p.n_features}), got {x.shape}")
    steps = p.trial_steps
    raster = latency_raster(net.input("contacts"), x, net.dt, steps)
    ramp = np.zeros((x.shape[0], steps, 1), dtype=bool)
    ramp[:, p.contacts * p.period_steps:, 0] = True
    return {"contacts": raster, "readout": ramp}, steps


def teacher_bias(net: Network, cls: int) -> dict[str, np.ndarray]:
    """Biases for training class ``cls``: its detectors fire at every gate, the others never."""
    p = params_of(net)
    size = p.n_features * p.levels
    return {detector(c): np.full(size, 0.5 * p.delta if c == cls else -(p.gate + p.s_max + 1.0))
            for c in range(p.n_classes)}
