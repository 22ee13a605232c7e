"""Stimuli: what drives a network's inputs during one run, as spike rasters.

A stimulus maps an input's name to a boolean raster ``(trials, steps, size)``;
``raster[b, k, i]`` is a spike of neuron ``i`` at step ``k`` of trial ``b``.
"""

from __future__ import annotations

import numpy as np

from rankorder import validation as vcheck
from rankorder.errors import RankorderError
from rankorder.latency import rank_order_times
from rankorder.model.populations import LatencyInput, SpikeInput


def latency_raster(inp: LatencyInput, features: object, dt: float, steps: int | None = None) -> np.ndarray:
    """Contacts -> spike packets: ``features`` (trials, contacts, size) -> raster (trials, steps, size).

    Contact ``t``'s packet starts at step ``round(t * contact_period / dt)``;
    each spike lands on ``round((t * contact_period + rank_time) / dt)``.
    """
    x = vcheck.features(features, f"features for input {inp.name!r}", ndim=3, n=inp.size)
    trials, contacts, n = x.shape
    times = rank_order_times(x, inp.tau_base, inp.threshold)
    times = times + inp.contact_period * np.arange(contacts)[None, :, None]
    needed = int(round(contacts * inp.contact_period / dt))
    steps = needed if steps is None else steps
    if steps < needed:
        raise RankorderError(f"input {inp.name!r}: {contacts} contacts need {needed} steps, got steps = {steps}")
    raster = np.zeros((trials, steps, n), dtype=bool)
    b, t, i = np.nonzero(~np.isnan(times))
    raster[b, np.rint(times[b, t, i] / dt).astype(int), i] = True
    return raster


def times_raster(spike_times: object, size: int, dt: float, steps: int, name: str = "input") -> np.ndarray:
    """Explicit spike times -> raster. ``spike_times``: per trial, per neuron, a sequence of seconds."""
    rows = list(spike_times)  # type: ignore[arg-type]
    raster = np.zeros((len(rows), steps, size), dtype=bool)
    for b, trial in enumerate(rows):
        if len(trial) != size:
            raise RankorderError(f"input {name!r}: trial {b} has spike times for {len(trial)} neurons, needs {size}")
        for i, times in enumerate(trial):
            for t in times:
                if not np.isfinite(t) or t < 0:
                    raise RankorderError(f"input {name!r}: neuron {i} has a spike at {t!r}; spikes must be at t >= 0")
                k = int(round(t / dt))
                if k >= steps:
                    raise RankorderError(f"input {name!r}: spike at {t} s is beyond the run ({steps} steps)")
                if raster[b, k, i]:
                    raise RankorderError(f"input {name!r}: neuron {i} has two spikes in step {k} (dt = {dt} s)")
                raster[b, k, i] = True
    return raster


def default_raster(inp: LatencyInput | SpikeInput, dt: float, steps: int, trials: int) -> np.ndarray:
    """What an input does when the stimulus names it not: its own spike times, else silence."""
    if isinstance(inp, SpikeInput) and inp.spike_times:
        single_trial = times_raster([inp.spike_times], inp.size, dt, steps, inp.name)
        return np.broadcast_to(single_trial, (trials, steps, inp.size))
    return np.zeros((trials, steps, inp.size), dtype=bool)


def check_stimulus(network, stimulus: dict[str, np.ndarray] | None, steps: int) -> tuple[dict[str, np.ndarray], int]:
    """Validate a stimulus against ``network``; fill unnamed inputs. Returns (rasters, trials)."""
    stimulus = dict(stimulus or {})
    names = {i.name for i in network.inputs}
    unknown = set(stimulus) - names
    if unknown:
        raise RankorderError(f"stimulus names unknown inputs {sorted(unknown)}; inputs: {sorted(names)}")
    trials = None
    out = {}
    for inp in network.inputs:
        if inp.name not in stimulus:
            continue
        r = np.asarray(stimulus[inp.name])
        if r.dtype != bool or r.ndim != 3 or r.shape[1:] != (steps, inp.size):
            raise RankorderError(f"stimulus for {inp.name!r} must be a bool raster (trials, {steps}, {inp.size}), "
                                 f"got {r.dtype} {r.shape}")
        if trials is not None and r.shape[0] != trials:
            raise RankorderError(f"stimulus rasters disagree on the number of trials: {trials} vs {r.shape[0]}")
        trials = r.shape[0]
        out[inp.name] = r
    trials = trials or 1
    for inp in network.inputs:
        if inp.name not in out:
            out[inp.name] = default_raster(inp, network.dt, steps, trials)
    return out, trials
