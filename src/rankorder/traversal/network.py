"""Building the traversal network: its populations and projections (docs/network.md), and the earlier form
whose latches leak, for comparison."""

from __future__ import annotations

import dataclasses

import numpy as np

from rankorder import _checks as check
from rankorder.model.network import Network, Readout, leak_from_lambda
from rankorder.model.populations import LIF, LatencyInput, SpikeInput
from rankorder.model.projections import Projection
from rankorder.traversal.parameters import TraversalParams, detector, metadata, plastic

RELAY = dict(du=1.0, dv=1.0, vth=0.5)  # memoryless: fires in the step an input spike arrives
DETECTOR_LEAK = 2.0 ** -12             # detectors integrate (dv ~ 0); the leak only bounds a silenced v
ECHO = 3                               # relay stages that delay a packet's features (path balance)
SILENT = 1.0                           # bias that keeps a relay (v = u + bias, one input of 1) below threshold


def _mask_at(rows: int, cols: int, pairs) -> np.ndarray:
    """A (rows, cols) connection mask, true at the (row, column) ``pairs`` only."""
    mask = np.zeros((rows, cols), dtype=bool)
    for r, c in pairs:
        mask[r, c] = True
    return mask


def _populations(p: TraversalParams) -> list[LIF]:
    n, L, K, C = p.n_features, p.levels, p.slots, p.n_classes  # docs/network.md's symbols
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
    """Build the traversal network (see :mod:`rankorder.traversal` and docs/network.md).

    Paths that must meet in one step (a feature and its packet's tick at
    ``coinc``; the gate and the teacher at a detector) pass through the same
    number of neurons, so a simulator whose neurons each answer a step late
    (PyNN's, docs/backends.md) shifts both alike.
    """
    p = TraversalParams(n_features, n_classes, **kwargs)
    n, L, K, C = p.n_features, p.levels, p.slots, p.n_classes  # docs/network.md's symbols
    slot = np.arange(n * K).reshape(n, K)           # hold / coinc index of (feature i, slot d)
    pops = _populations(p)
    inputs = (LatencyInput("contacts", n, contact_period=p.contact_period, tau_base=p.tau_base),
              SpikeInput("readout", 1), SpikeInput("forget", 1))
    eye = np.eye(n, dtype=bool)
    stage = [np.zeros((ECHO * n, n), dtype=bool) for _ in range(ECHO)]   # echo stage s (1-based s + 1) -> feature
    for s in range(ECHO):
        stage[s][s * n:(s + 1) * n] = eye
    tick_to_slot = np.kron(np.ones((1, n), dtype=bool), np.eye(K, dtype=bool))        # tick d -> (*, d)
    gate_mask = np.kron(eye, np.ones((1, L), dtype=bool))                             # feature j -> (j, *)
    gate_w = np.tile(p.gate - (np.arange(L) + 0.5) * p.delta, n)[None, :] * gate_mask

    def from_stage(s: int, feature_mask: np.ndarray) -> np.ndarray:
        """Echo stage ``s``'s (1-based) rows of a mask or weights whose rows are features."""
        return stage[s - 1] @ feature_mask

    projs = [
        Projection("relay", "contacts", "features", "one_to_one", 1.0, delay=1),
        Projection("echo_in", "features", "echo", "explicit", 1.0, delay=1, mask=stage[0].T),
        Projection("echo_next", "echo", "echo", "explicit", 1.0, delay=1,
                   mask=np.eye(ECHO * n, k=n, dtype=bool)),
        Projection("onset_in", "features", "onset", "all_to_all", 1.0, delay=1),
    ]
    # a packet's later spikes must not fire onset again: every feature spike blocks onset for the next K - 1
    # steps, on projections from the features themselves (a path of the same length as onset's input)
    projs += [Projection(f"onset_block_{s}", "features", "onset", "all_to_all", float(n), delay=s + 1,
                         sign="inhibitory") for s in range(1, K)]
    projs += [Projection(f"start_{d}", "onset", "tick", "explicit", 1.0, delay=d + 1, mask=_mask_at(1, K, [(0, d)]))
              for d in range(K)]
    projs += [
        Projection("slot_time", "tick", "coinc", "explicit", 1.0, delay=1, mask=tick_to_slot),
        Projection("slot_feature", "echo", "coinc", "explicit", 1.0, delay=1,
                   mask=from_stage(2, np.kron(eye, np.ones((1, K), dtype=bool)))),
        Projection("store", "coinc", "hold", "one_to_one", 1.0, delay=2),
        Projection("keep", "hold", "hold", "one_to_one", 1.0, delay=1),  # a released latch: cancels release_end
        Projection("release", "tick", "hold", "explicit", 1.0, delay=1, mask=tick_to_slot),
        Projection("release_end", "tick", "hold", "explicit", 1.0, delay=2, sign="inhibitory", mask=tick_to_slot),
        Projection("replay", "hold", "previous", "explicit", 1.0, delay=1,
                   mask=slot.reshape(-1, 1) // K == np.arange(n)),
        # the end of a traversal: a release of every latch (the set ones fire and reset, the others get +1 - 1),
        # and previous muted in the step their spikes arrive (at most K latches of one feature are set)
        Projection("forget_release", "forget", "hold", "all_to_all", 1.0, delay=1),
        Projection("forget_end", "forget", "hold", "all_to_all", 1.0, delay=2, sign="inhibitory"),
        Projection("forget_mute", "forget", "previous", "all_to_all", float(K), delay=2, sign="inhibitory"),
        Projection("teach_in", "echo", "teach", "explicit", 1.0, delay=1,
                   mask=from_stage(2, np.kron(np.ones((1, p.teachers // n), dtype=bool), eye))),
        Projection("flush_in", "tick", "flush", "explicit", 1.0, delay=5, mask=_mask_at(K, 1, [(K - 1, 0)])),
        Projection("unflush", "flush", "accumulator", "all_to_all", float(n * L), delay=2, sign="inhibitory"),
    ]
    for c in range(C):
        to_accumulator = np.zeros((n * L, C), dtype=bool)
        to_accumulator[:, c] = True
        teach_mask = np.zeros((p.teachers, n * L), dtype=bool)   # shared: relay j teaches (j, *) of every class
        first_teacher = 0 if p.shared_teacher else c * n
        teach_mask[first_teacher:first_teacher + n] = gate_mask
        projs += [
            Projection(plastic(c), "previous", detector(c), "all_to_all", p.w_init, delay=1, plasticity=p.plasticity),
            Projection(f"gate_{c}", "echo", detector(c), "explicit", from_stage(3, gate_w), delay=1,
                       mask=from_stage(3, gate_mask)),
            Projection(f"cancel_{c}", "echo", detector(c), "explicit", from_stage(3, gate_w), delay=2,
                       sign="inhibitory", mask=from_stage(3, gate_mask)),
            Projection(f"teacher_{c}", "teach", detector(c), "explicit", p.strong, delay=1, mask=teach_mask),
            Projection(f"flush_{c}", "flush", detector(c), "all_to_all", p.strong, delay=1),
            Projection(f"evidence_{c}", detector(c), "accumulator", "explicit", 1.0, delay=1, mask=to_accumulator),
        ]
    projs.append(Projection("ramp", "readout", "accumulator", "all_to_all", float(p.ramp), delay=1))
    return Network(tuple(pops), inputs, tuple(projs), Readout("accumulator", p.lam, p.contact_period),
                   dt=p.dt, name="traversal", metadata=tuple(metadata(p).items()))


def with_leaking_latches(net: Network, hold: float = 0.150) -> Network:
    """``net`` in the form it had before its latches stopped leaking, for comparison: a stored 1 falls to 1/2 (below
    the release threshold) ``hold`` seconds after it was set, and there is no ``forget`` input (the leak clears the
    latches between training traversals, ``rest`` >= 2 ``hold``). Intervals longer than ``hold`` are not paired."""
    dv = 1.0 - 0.5 ** (1.0 / round(check.positive(hold, "hold") / net.dt))
    return dataclasses.replace(
        net, populations=tuple(dataclasses.replace(q, dv=dv) if q.name == "hold" else q for q in net.populations),
        inputs=tuple(i for i in net.inputs if i.name != "forget"),
        projections=tuple(q for q in net.projections if q.pre != "forget"))
