"""The Backend protocol every simulator implements, and the Result of a run.

``backend.compile(network, **settings)`` returns a :class:`Compiled` network whose
``run(steps, stimulus, learning, bias, record_weights)`` simulates one run
per docs/semantics.md and returns a :class:`Result`. Every run starts from
rest; plastic weights persist from run to run inside the compiled network.
A backend's settings and conformance are data in its ``declared.py``
(rankorder.backends.declaration).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Protocol

import numpy as np

from rankorder.errors import RankorderError
from rankorder.model import Network, decide

@dataclass
class Result:
    """What one run produced.

    ``spikes[pop]``: int array (n_spikes, 3) of (trial, step, neuron), sorted;
    for every population and input. ``weights[proj]``: plastic weights at the
    end of the run (pre, post). ``weight_history[proj]``: (steps, pre, post)
    when recorded.
    """

    network: Network
    steps: int
    trials: int
    spikes: dict[str, np.ndarray]
    weights: dict[str, np.ndarray] = field(default_factory=dict)
    weight_history: dict[str, np.ndarray] | None = None
    backend: str = ""
    settings: dict[str, Any] = field(default_factory=dict)

    def raster(self, pop: str) -> np.ndarray:
        """Boolean (trials, steps, size) raster of one population's spikes."""
        out = np.zeros((self.trials, self.steps, self.network.size(pop)), dtype=bool)
        s = self.spikes[pop]
        out[s[:, 0], s[:, 1], s[:, 2]] = True
        return out

    def counts(self, pop: str) -> np.ndarray:
        """Spike count per (trial, neuron)."""
        out = np.zeros((self.trials, self.network.size(pop)), dtype=np.int64)
        s = self.spikes[pop]
        np.add.at(out, (s[:, 0], s[:, 2]), 1)
        return out

    def decisions(self) -> np.ndarray:
        """One class per trial (-1: none), read from the readout population's spikes by its declared rule."""
        if self.network.readout is None:
            raise RankorderError(f"network {self.network.name!r} declares no readout")
        return decide(self.raster(self.network.readout.population), self.network.readout)

    def times(self, pop: str) -> np.ndarray:
        """Spike times in seconds from the run's start (step * dt), one per row of ``spikes[pop]``."""
        return self.spikes[pop][:, 1] * self.network.dt

    def spike_set(self) -> set[tuple[str, int, int, int]]:
        return {(pop, int(b), int(k), int(i)) for pop, s in self.spikes.items() for b, k, i in s}

    def to_neo(self):
        from rankorder.backends.neo_io import result_to_block

        return result_to_block(self)

    def write_nix(self, path) -> None:
        from rankorder.backends.neo_io import write_nix

        write_nix(self, path)


def spikes_from_raster(raster: np.ndarray) -> np.ndarray:
    """(trials, steps, n) bool -> sorted (n_spikes, 3) int array of (trial, step, neuron)."""
    return np.argwhere(raster).astype(np.int64)


class Compiled:
    """A compiled network. Every backend's ``run`` is this one: check the arguments (:func:`prepare_run`),
    ``_simulate``, and build the :class:`Result`. A subclass sets ``network``, ``backend`` (its name) and
    ``settings`` (recorded in each Result), and implements ``_simulate``, ``weights`` and ``set_weights``."""

    network: Network
    backend: str = ""
    settings: dict

    def run(self, steps: int, stimulus: Mapping[str, np.ndarray] | None = None,
            learning: bool | Mapping[str, bool] = False, bias: Mapping[str, np.ndarray] | None = None,
            record_weights: bool = False) -> Result:
        steps, rasters, trials, learn, biases = prepare_run(self.network, steps, stimulus, learning, bias)
        spikes, history = self._simulate(steps, rasters, trials, learn, biases, record_weights)
        for name, r in rasters.items():
            if name not in spikes:
                spikes[name] = spikes_from_raster(r)
        return Result(self.network, steps, trials, spikes, self.weights, history, backend=self.backend,
                      settings=dict(getattr(self, "settings", {})))

    def _simulate(self, steps: int, rasters: dict[str, np.ndarray], trials: int, learn: dict[str, bool],
                  biases: dict[str, np.ndarray], record_weights: bool):
        """One checked run -> ({population: (n, 3) spikes}, weight history or None)."""
        raise NotImplementedError

    @property
    def weights(self) -> dict[str, np.ndarray]:
        raise NotImplementedError

    def set_weights(self, weights: Mapping[str, np.ndarray]) -> None:
        raise NotImplementedError


class Backend(Protocol):
    name: str
    declaration: Any  # rankorder.backends.declaration.Declaration

    def compile(self, network: Network, **settings: Any) -> Compiled: ...


def learning_switches(network: Network, learning: bool | Mapping[str, bool]) -> dict[str, bool]:
    """Normalise ``learning`` to {plastic projection: on/off}."""
    names = [p.name for p in network.plastic_projections]
    if isinstance(learning, bool):
        return {n: learning for n in names}
    unknown = set(learning) - set(names)
    if unknown:
        raise RankorderError(f"learning names projections that are not plastic: {sorted(unknown)}")
    return {n: bool(learning.get(n, False)) for n in names}


def run_biases(network: Network, bias: Mapping[str, np.ndarray] | None, trials: int) -> dict[str, np.ndarray]:
    """Per population (trials, size) biases: the model's, replaced where ``bias`` names a population."""
    bias = dict(bias or {})
    pops = {p.name: p for p in network.populations}
    unknown = set(bias) - set(pops)
    if unknown:
        raise RankorderError(f"bias names unknown populations {sorted(unknown)}")
    out = {}
    for name, p in pops.items():
        b = np.asarray(bias.get(name, p.bias), dtype=float)
        try:
            out[name] = np.broadcast_to(b, (trials, p.size))
        except ValueError:
            raise RankorderError(f"bias for {name!r} must broadcast to ({trials}, {p.size}), got {b.shape}") from None
    return out


def prepare_run(network: Network, steps: int, stimulus: Mapping[str, np.ndarray] | None,
                learning: bool | Mapping[str, bool], bias: Mapping[str, np.ndarray] | None):
    """Check one run's arguments, the same way for every backend.

    Returns (steps, input rasters, trials, learning switches, per-population biases).
    """
    from rankorder.model import check_stimulus

    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
        raise RankorderError(f"steps must be a positive integer, got {steps!r}")
    steps = int(steps)
    rasters, trials = check_stimulus(network, stimulus, steps)
    learn = learning_switches(network, learning)
    if any(learn.values()) and trials != 1:
        raise RankorderError(f"learning runs take one trial (weights are shared), got {trials}")
    return steps, rasters, trials, learn, run_biases(network, bias, trials)


def checked_weights(network: Network, weights: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """``set_weights``'s argument checked (plastic projections, shapes) and masked: {name: (pre, post)}."""
    plastic = {p.name: p for p in network.plastic_projections}
    out = {}
    for name, w in weights.items():
        if name not in plastic:
            raise RankorderError(f"set_weights: {name!r} is not a plastic projection")
        w = np.asarray(w, dtype=float)
        if w.shape != plastic[name].shape:
            raise RankorderError(f"set_weights: {name!r} needs shape {plastic[name].shape}, got {w.shape}")
        out[name] = w * plastic[name].mask
    return out


class HeldWeights(Compiled):
    """``weights`` / ``set_weights`` for a backend that keeps the plastic weights itself, in ``self._w``
    ({name: (pre, post) array}) between runs."""

    network: Network
    _w: dict[str, np.ndarray]

    @property
    def weights(self) -> dict[str, np.ndarray]:
        return {k: v.copy() for k, v in self._w.items()}

    def set_weights(self, weights: Mapping[str, np.ndarray]) -> None:
        for name, w in checked_weights(self.network, weights).items():
            self._w[name] = w
