"""The paper's model as a spiking network: order detectors learn, by STDP, which features follow which.

See docs/network.md for the equations and the step arithmetic. No part of the
network knows when contacts arrive: every contact's packet marks its own
onset (its first spike), and the previous packet is held until the next
packet's onset releases it. In short (K = rank slots of a packet):

- ``contacts`` (latency input) -> ``features`` (relay): packet t's spikes.
- ``features`` -> ``onset`` (one neuron; every feature spike blocks it for
  the K - 1 steps after): fires once per packet, at its first spike, and
  starts ``tick``, K relays that fire 0 .. K-1 steps later: a clock
  *of that packet* (time since its onset). ``echo`` delays the features by
  the same number of neurons.
- ``features`` x ``tick`` -> ``coinc`` (i, d): feature i fired d steps after
  its packet's onset; ``coinc`` sets ``hold`` (i, d), a latch that does not
  leak (``dv = 0``).
- the next packet's ``tick`` (d) releases every ``hold`` (*, d) that is set:
  ``hold`` -> ``previous`` replays packet t-1 on top of packet t with its
  rank times, however long the interval was. ``forget`` (an input: the end of
  a traversal) releases every latch with ``previous`` muted, so that the next
  traversal of a learning run starts with no packet held.
- ``previous`` -> ``detect_c`` (plastic, all-to-all, STDP): detector (j, l)
  integrates the weights of the previous-packet spikes that arrived before
  feature j's gate; ``features`` -> ``detect_c`` gate (+g_l, delay 4) and
  cancel (-g_l, delay 5): detector (j, l) fires iff the causal sum exceeds
  (l + 1/2) delta. At the end of the packet, ``flush`` makes every detector
  fire once (clearing it); ``flush`` -> ``accumulator`` subtracts those spikes.
- ``detect_c`` -> ``accumulator`` neuron c; a ``readout`` ramp after the last
  contact makes the accumulator with most detector spikes fire first
  (decision rule ``first_spike``, ties to the lowest class).

Training a class (``teacher_bias``): the ``teach`` relays (one per feature,
shared by all classes; ``shared_teacher=False``: one per class and feature)
make its detectors fire at every gate, the other classes' detectors are
silenced, ``flush`` is off, STDP on.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from rankorder import _checks as check
from rankorder.algorithm import SpikeEncoder
from rankorder.algorithm import validation as vcheck
from rankorder.errors import RankorderError
from rankorder.model.network import Network, Readout, leak_from_lambda
from rankorder.model.populations import LIF, LatencyInput, SpikeInput
from rankorder.model.projections import STDP, Projection

RELAY = dict(du=1.0, dv=1.0, vth=0.5)  # memoryless: fires in the step an input spike arrives
DETECTOR_LEAK = 2.0 ** -12             # detectors integrate (dv ~ 0); the leak only bounds a silenced v
ECHO = 3                               # relay stages that delay a packet's features (path balance)
SILENT = 1.0                           # bias that keeps a relay (v = u + bias, one input of 1) below threshold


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
    return f"detect_{c}"


def plastic(c: int) -> str:
    return f"order_{c}"


def _block(rows: int, cols: int, pairs) -> np.ndarray:
    m = np.zeros((rows, cols), dtype=bool)
    for r, c in pairs:
        m[r, c] = True
    return m


def _populations(p: TraversalParams) -> list[LIF]:
    n, L, K, C = p.n_features, p.levels, p.slots, p.n_classes
    pops = [LIF("features", n, **RELAY), LIF("echo", ECHO * n, **RELAY), LIF("onset", 1, **RELAY),
            LIF("tick", K, **RELAY), LIF("coinc", n * K, du=1.0, dv=1.0, vth=1.5),
            LIF("hold", n * K, du=1.0, dv=0.0, vth=1.5),
            LIF("previous", n, **RELAY), LIF("teach", p.teachers, **RELAY, bias=-SILENT), LIF("flush", 1, **RELAY)]
    pops += [LIF(detector(c), n * L, du=1.0, dv=DETECTOR_LEAK, vth=p.gate) for c in range(C)]
    pops.append(LIF("accumulator", C, du=1.0, dv=leak_from_lambda(p.lam, p.contact_period, p.dt),
                    vth=p.max_evidence + 0.5))
    return pops


def population_sizes(p: TraversalParams) -> dict[str, int]:
    """Neurons of every population of ``traversal_network`` with parameters ``p``, without building its projections."""
    return {pop.name: pop.size for pop in _populations(p)}


def traversal_network(n_features: int, n_classes: int, **kwargs) -> Network:
    """Build the traversal network (see the module docstring and docs/network.md).

    Paths that must meet in one step (a feature and its packet's tick at
    ``coinc``; the gate and the teacher at a detector) pass through the same
    number of neurons, so a simulator whose neurons each answer a step late
    (PyNN's, docs/backends.md) shifts both alike.
    """
    p = TraversalParams(n_features, n_classes, **kwargs)
    n, L, K, C = p.n_features, p.levels, p.slots, p.n_classes
    slot = np.arange(n * K).reshape(n, K)           # hold / coinc index of (feature i, slot d)
    pops = _populations(p)
    inputs = (LatencyInput("contacts", n, contact_period=p.contact_period, tau_base=p.tau_base),
              SpikeInput("readout", 1), SpikeInput("forget", 1))
    eye = np.eye(n, dtype=bool)
    stage = [np.zeros((ECHO * n, n), dtype=bool) for _ in range(ECHO)]   # echo stage s (1-based s + 1) -> feature
    for s_ in range(ECHO):
        stage[s_][s_ * n:(s_ + 1) * n] = eye
    tick_to_slot = np.kron(np.ones((1, n), dtype=bool), np.eye(K, dtype=bool))        # tick d -> (*, d)
    gate_mask = np.kron(eye, np.ones((1, L), dtype=bool))                             # feature j -> (j, *)
    gate_w = np.tile(p.gate - (np.arange(L) + 0.5) * p.delta, n)[None, :] * gate_mask
    from_stage = lambda s_, m: stage[s_ - 1] @ m  # noqa: E731  (echo stage s's rows of a feature mask)
    projs = [
        Projection("relay", "contacts", "features", "one_to_one", 1.0, delay=1),
        Projection("echo_in", "features", "echo", "explicit", 1.0, delay=1, mask=stage[0].T),
        Projection("echo_next", "echo", "echo", "explicit", 1.0, delay=1,
                   mask=np.eye(ECHO * n, k=n, dtype=bool)),
        Projection("onset_in", "features", "onset", "all_to_all", 1.0, delay=1),
    ]
    # a packet's later spikes must not fire onset again: every feature spike blocks onset for the next K - 1
    # steps, on projections from the features themselves (a path of the same length as onset's input)
    projs += [Projection(f"onset_block_{s_}", "features", "onset", "all_to_all", float(n), delay=s_ + 1,
                         sign="inhibitory") for s_ in range(1, K)]
    projs += [Projection(f"start_{d}", "onset", "tick", "explicit", 1.0, delay=d + 1, mask=_block(1, K, [(0, d)]))
              for d in range(K)]
    projs += [
        Projection("slot_time", "tick", "coinc", "explicit", 1.0, delay=1, mask=tick_to_slot),
        Projection("slot_feature", "echo", "coinc", "explicit", 1.0, delay=1,
                   mask=from_stage(2, np.kron(eye, np.ones((1, K), dtype=bool)))),
        Projection("store", "coinc", "hold", "one_to_one", 1.0, delay=2),
        Projection("keep", "hold", "hold", "one_to_one", 1.0, delay=1),  # a released latch: cancels release_end
        Projection("release", "tick", "hold", "explicit", 1.0, delay=1, mask=tick_to_slot),
        Projection("release_end", "tick", "hold", "explicit", 1.0, delay=2, sign="inhibitory", mask=tick_to_slot),
        Projection("replay", "hold", "previous", "explicit", 1.0, delay=1, mask=slot.reshape(-1, 1) // K == np.arange(n)),
        # the end of a traversal: a release of every latch (the set ones fire and reset, the others get +1 - 1),
        # and previous muted in the step their spikes arrive (at most K latches of one feature are set)
        Projection("forget_release", "forget", "hold", "all_to_all", 1.0, delay=1),
        Projection("forget_end", "forget", "hold", "all_to_all", 1.0, delay=2, sign="inhibitory"),
        Projection("forget_mute", "forget", "previous", "all_to_all", float(K), delay=2, sign="inhibitory"),
        Projection("teach_in", "echo", "teach", "explicit", 1.0, delay=1,
                   mask=from_stage(2, np.kron(np.ones((1, p.teachers // n), dtype=bool), eye))),
        Projection("flush_in", "tick", "flush", "explicit", 1.0, delay=5, mask=_block(K, 1, [(K - 1, 0)])),
        Projection("unflush", "flush", "accumulator", "all_to_all", float(n * L), delay=2, sign="inhibitory"),
    ]
    for c in range(C):
        to_acc = np.zeros((n * L, C), dtype=bool)
        to_acc[:, c] = True
        teach_mask = np.zeros((p.teachers, n * L), dtype=bool)   # shared: relay j teaches (j, *) of every class
        first = 0 if p.shared_teacher else c * n
        teach_mask[first:first + n] = gate_mask
        projs += [
            Projection(plastic(c), "previous", detector(c), "all_to_all", p.w_init, delay=1, plasticity=p.plasticity),
            Projection(f"gate_{c}", "echo", detector(c), "explicit", from_stage(3, gate_w), delay=1,
                       mask=from_stage(3, gate_mask)),
            Projection(f"cancel_{c}", "echo", detector(c), "explicit", from_stage(3, gate_w), delay=2,
                       sign="inhibitory", mask=from_stage(3, gate_mask)),
            Projection(f"teacher_{c}", "teach", detector(c), "explicit", p.strong, delay=1, mask=teach_mask),
            Projection(f"flush_{c}", "flush", detector(c), "all_to_all", p.strong, delay=1),
            Projection(f"evidence_{c}", detector(c), "accumulator", "explicit", 1.0, delay=1, mask=to_acc),
        ]
    projs.append(Projection("ramp", "readout", "accumulator", "all_to_all", float(p.ramp), delay=1))
    meta = {"builder": "traversal_network", **{k: repr(getattr(p, k)) for k in FLOAT_KEYS + INT_KEYS + BOOL_KEYS}}
    return Network(tuple(pops), inputs, tuple(projs), Readout("accumulator", p.lam, p.contact_period),
                   dt=p.dt, name="traversal", metadata=tuple(meta.items()))


def with_leaking_latches(net: Network, hold: float = 0.150) -> Network:
    """``net`` in the form it had before its latches stopped leaking, for comparison: a stored 1 falls to 1/2 (below
    the release threshold) ``hold`` seconds after it was set, and there is no ``forget`` input (the leak clears the
    latches between training traversals, ``rest`` >= 2 ``hold``). Intervals longer than ``hold`` are not paired."""
    dv = 1.0 - 0.5 ** (1.0 / round(check.positive(hold, "hold") / net.dt))
    return dataclasses.replace(
        net, populations=tuple(dataclasses.replace(q, dv=dv) if q.name == "hold" else q for q in net.populations),
        inputs=tuple(i for i in net.inputs if i.name != "forget"),
        projections=tuple(q for q in net.projections if q.pre != "forget"))


INT_KEYS = ("n_features", "n_classes", "contacts", "levels", "ramp")
BOOL_KEYS = ("shared_teacher",)
#: what a network file written before a key existed was built with
EARLIER = {"ramp": 1, "shared_teacher": False}
FLOAT_KEYS = ("contact_period", "rest", "tau_base", "w_init", "w_max", "lam")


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


def jittered_onsets(shape: tuple[int, int], period: float, jitter: float, rng: np.random.Generator,
                    min_interval: float = 0.0) -> np.ndarray:
    """Contact onsets (seconds) whose every interval is ``period * exp(N(0, jitter))``, at least ``min_interval``.

    ``shape`` is (traversals, contacts); the first contact is at 0. ``jitter = 0``
    gives the regular ``t * period``.
    """
    jitter = vcheck.in_range(jitter, "onset jitter", 0.0, np.inf, hi_open=True)
    trials, k = shape
    gaps = period * np.exp(jitter * rng.standard_normal((trials, k - 1))) if jitter > 0 else np.full(
        (trials, k - 1), period)
    gaps = np.maximum(gaps, min_interval)
    return np.concatenate([np.zeros((trials, 1)), np.cumsum(gaps, axis=1)], axis=1)


def check_onsets(net: Network, onsets, trials: int, what: str = "traversal") -> None:
    """Refuse onsets (trials, contacts) the network cannot pair, naming the traversal (``what`` k) and the contact."""
    _onset_steps(params_of(net), onsets, trials, what)


def _onset_steps(p: TraversalParams, onsets, trials: int, what: str = "traversal") -> np.ndarray:
    """(trials, contacts) onset steps: ``round(onset / dt)``; regular ``t * period`` when ``onsets`` is None."""
    if onsets is None:
        return np.broadcast_to(np.arange(p.contacts) * p.period_steps, (trials, p.contacts))
    o = np.asarray(onsets, dtype=float)
    o = np.broadcast_to(o, (trials, p.contacts)) if o.ndim == 1 else o
    if o.shape != (trials, p.contacts) or not np.all(np.isfinite(o)) or np.any(o < 0):
        raise RankorderError(f"onsets must be (trials, {p.contacts}) finite times >= 0, got shape {o.shape}")
    steps = np.rint(o / p.dt).astype(np.int64)
    short = np.argwhere(np.diff(steps, axis=1) < p.min_interval_steps)
    if short.size:
        b, t = (int(v) for v in short[0])
        raise RankorderError(f"{what} {b}, contact {t + 1} comes {o[b, t + 1] - o[b, t]:g} s after contact {t}; "
                             f"the network needs at least {p.min_interval_steps * p.dt:g} s between contacts "
                             f"(2 K - 1 steps, docs/network.md)")
    return steps


def _raster(net: Network, p: TraversalParams, x: np.ndarray, onset_steps: np.ndarray, steps: int) -> np.ndarray:
    """Packets at their onset steps: a spike lands on ``onset_step + round(rank_time / dt)`` (relative timing exact)."""
    inp = net.input("contacts")
    rank = SpikeEncoder(inp.tau_base, inp.threshold).encode_times(x)            # (trials, contacts, n)
    raster = np.zeros((x.shape[0], steps, x.shape[2]), dtype=bool)
    b, t, i = np.nonzero(~np.isnan(rank))
    raster[b, onset_steps[b, t] + np.rint(rank[b, t, i] / p.dt).astype(np.int64), i] = True
    return raster


def _features(p: TraversalParams, features, what: str) -> np.ndarray:
    x = vcheck.features(features, f"{what} features", ndim=3)
    if x.shape[1:] != (p.contacts, p.n_features):
        raise RankorderError(f"{what} features must be (traversals, {p.contacts}, {p.n_features}), got {x.shape}")
    return x


def training_stimulus(net: Network, features: np.ndarray, onsets=None) -> tuple[dict[str, np.ndarray], int]:
    """All traversals of one class back to back in one trial.

    ``features``: (traversals, contacts, n); ``onsets`` (traversals, contacts)
    seconds from each traversal's first contact (default: regular). A
    traversal starts ``rest`` + K steps after the previous one's last contact;
    half way, ``forget`` clears the latches, so the next traversal's first
    packet is not paired with the last one's. Returns (stimulus, steps).
    """
    p = params_of(net)
    x = _features(p, features, "training")
    rel = _onset_steps(p, onsets, x.shape[0])
    span = rel[:, -1] + p.rest_steps + p.slots
    start = np.concatenate([[0], np.cumsum(span)[:-1]])
    steps = int(start[-1] + span[-1])
    flat = x.reshape(1, -1, p.n_features)
    raster = _raster(net, p, flat, (start[:, None] + rel).reshape(1, -1), steps)
    stim = {"contacts": raster, "readout": np.zeros((1, steps, 1), dtype=bool)}
    if _forgets(net):
        forget = np.zeros((1, steps, 1), dtype=bool)
        forget[0, start + rel[:, -1] + p.settle_steps + p.rest_steps // 2, 0] = True
        stim["forget"] = forget
    return stim, steps


def _forgets(net: Network) -> bool:
    """Whether ``net`` has the ``forget`` input (a network file from before it, with leaking latches, has not)."""
    return any(i.name == "forget" for i in net.inputs)


def test_stimulus(net: Network, features: np.ndarray, onsets=None) -> tuple[dict[str, np.ndarray], int]:
    """One trial per traversal: its contacts (``onsets``, default regular), then the readout ramp.

    The ramp (a spike every step) starts once the last packet is processed.
    """
    p = params_of(net)
    x = _features(p, features, "test")
    on = _onset_steps(p, onsets, x.shape[0])
    ramp_start = on[:, -1] + p.settle_steps
    steps = int(ramp_start.max()) + p.readout_steps
    ramp = np.arange(steps)[None, :] >= ramp_start[:, None]
    stim = {"contacts": _raster(net, p, x, on, steps), "readout": ramp[:, :, None]}
    if _forgets(net):  # one traversal per trial, which starts from rest: nothing to forget
        stim["forget"] = np.zeros((x.shape[0], steps, 1), dtype=bool)
    return stim, steps


def teacher_bias(net: Network, cls: int) -> dict[str, np.ndarray]:
    """Biases for training class ``cls``: its ``teach`` relays on (its detectors fire at every gate), the other
    classes' detectors silenced (``TraversalParams.silence``), ``flush`` off."""
    p = params_of(net)
    size = p.n_features * p.levels
    teach = np.full(p.teachers, -SILENT)
    first = 0 if p.shared_teacher else cls * p.n_features
    teach[first:first + p.n_features] = 0.0
    out = {detector(c): np.full(size, 0.0 if c == cls else -p.silence) for c in range(p.n_classes)}
    return {**out, "teach": teach, "flush": np.full(1, -SILENT)}
