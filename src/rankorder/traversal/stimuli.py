"""The traversal network's stimuli: contact onsets, the training trial (a class's traversals back to back) and
the test trials (one traversal each, then the readout ramp)."""

from __future__ import annotations

import numpy as np

from rankorder import validation as vcheck
from rankorder.errors import RankorderError
from rankorder.latency import rank_order_times
from rankorder.model.network import Network
from rankorder.traversal.parameters import TraversalParams, params_of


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
    times = np.asarray(onsets, dtype=float)
    times = np.broadcast_to(times, (trials, p.contacts)) if times.ndim == 1 else times
    if times.shape != (trials, p.contacts) or not np.all(np.isfinite(times)) or np.any(times < 0):
        raise RankorderError(f"onsets must be (trials, {p.contacts}) finite times >= 0, got shape {times.shape}")
    steps = np.rint(times / p.dt).astype(np.int64)
    short = np.argwhere(np.diff(steps, axis=1) < p.min_interval_steps)
    if short.size:
        b, t = (int(v) for v in short[0])
        gap = times[b, t + 1] - times[b, t]
        raise RankorderError(f"{what} {b}, contact {t + 1} comes {gap:g} s after contact {t}; "
                             f"the network needs at least {p.min_interval_steps * p.dt:g} s between contacts "
                             f"(2 K - 1 steps, docs/network.md)")
    return steps


def _packet_raster(net: Network, p: TraversalParams, x: np.ndarray, onset_steps: np.ndarray,
                   steps: int) -> np.ndarray:
    """Packets at their onset steps: a spike lands on ``onset_step + round(rank_time / dt)`` (relative timing exact)."""
    inp = net.input("contacts")
    rank_times = rank_order_times(x, inp.tau_base, inp.threshold)            # (trials, contacts, n)
    raster = np.zeros((x.shape[0], steps, x.shape[2]), dtype=bool)
    b, t, i = np.nonzero(~np.isnan(rank_times))
    raster[b, onset_steps[b, t] + np.rint(rank_times[b, t, i] / p.dt).astype(np.int64), i] = True
    return raster


def _checked_features(p: TraversalParams, features, what: str) -> np.ndarray:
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
    x = _checked_features(p, features, "training")
    onset_steps = _onset_steps(p, onsets, x.shape[0])    # from each traversal's first contact
    span = onset_steps[:, -1] + p.rest_steps + p.slots
    start = np.concatenate([[0], np.cumsum(span)[:-1]])
    steps = int(start[-1] + span[-1])
    one_trial = x.reshape(1, -1, p.n_features)
    raster = _packet_raster(net, p, one_trial, (start[:, None] + onset_steps).reshape(1, -1), steps)
    stim = {"contacts": raster, "readout": np.zeros((1, steps, 1), dtype=bool)}
    if _has_forget(net):
        forget = np.zeros((1, steps, 1), dtype=bool)
        forget[0, start + onset_steps[:, -1] + p.settle_steps + p.rest_steps // 2, 0] = True
        stim["forget"] = forget
    return stim, steps


def _has_forget(net: Network) -> bool:
    """Whether ``net`` has the ``forget`` input (a network file from before it, with leaking latches, has not)."""
    return any(i.name == "forget" for i in net.inputs)


def test_stimulus(net: Network, features: np.ndarray, onsets=None) -> tuple[dict[str, np.ndarray], int]:
    """One trial per traversal: its contacts (``onsets``, default regular), then the readout ramp.

    The ramp (a spike every step) starts once the last packet is processed.
    """
    p = params_of(net)
    x = _checked_features(p, features, "test")
    onset_steps = _onset_steps(p, onsets, x.shape[0])
    ramp_start = onset_steps[:, -1] + p.settle_steps
    steps = int(ramp_start.max()) + p.readout_steps
    ramp = np.arange(steps)[None, :] >= ramp_start[:, None]
    stim = {"contacts": _packet_raster(net, p, x, onset_steps, steps), "readout": ramp[:, :, None]}
    if _has_forget(net):  # one traversal per trial, which starts from rest: nothing to forget
        stim["forget"] = np.zeros((x.shape[0], steps, 1), dtype=bool)
    return stim, steps
