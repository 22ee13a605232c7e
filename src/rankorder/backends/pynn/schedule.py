"""The timeline of a PyNN run: trials back to back in one simulation, in windows of ``steps + gap`` grid
steps, and the voltage events (clear at a trial's start and on a population's reset schedule, hold far below
threshold during the gap) that make each trial start from rest."""

from __future__ import annotations

import math

import numpy as np

from rankorder.model import Network

SILENT_V = -1e9  # mV: held there during the inter-trial gap
T0 = 2  # an input spike at step k is emitted at (k + T0) dt (pyNN.nest needs times > min_delay)


def timeline(network: Network, steps: int, trials: int, learn: dict[str, bool], simulator: str):
    """(window, gap, total steps, flush step or None) of one run."""
    max_delay = max((pr.delay for pr in network.projections), default=1)
    gap = (max_delay + 1) * (layers(network) + 1) + 4
    window = steps + gap
    for p in network.populations:
        if p.reset_interval:
            window = -(-window // p.reset_interval) * p.reset_interval
    total = trials * window + T0 + 1
    flush_at = None
    if simulator == "nest" and any(learn.values()):
        # NEST's stdp_synapse applies potentiation at the next pre spike: one flush spike per pre neuron,
        # 10 tau_minus after the run (its depression term is then < 5e-5 of an A-step), brings it in
        tau = max(network.projection(n).plasticity.tau_minus for n, on in learn.items() if on)
        flush_at = total + int(math.ceil(10 * tau / network.dt))
        total = flush_at + 2 * max_delay + 4
    return window, gap, total, flush_at


def schedule(network: Network, steps: int, trials: int, window: int, gap: int,
             continued: bool = False) -> dict[int, list[tuple[str, str]]]:
    """Grid step n -> [(population, 'zero' | 'silence')], applied to the state at time n dt. ``continued``: the
    network has run before and runs again after, so the first trial is cleared too and the last one silenced."""
    events: dict[int, list[tuple[str, str]]] = {}
    silence_at = steps + T0 + 1 + (gap - 4) // 2  # after in-flight spikes of the last steps have landed
    for b in range(trials):
        o = b * window
        for p in network.populations:
            if b > 0 or continued:
                events.setdefault(o + T0, []).append((p.name, "zero"))
            if continued or trials > 1 and b < trials - 1:
                events.setdefault(o + silence_at, []).append((p.name, "silence"))
            if p.reset_interval:
                for k in range(p.reset_offset or p.reset_interval, steps, p.reset_interval):
                    events.setdefault(o + k + T0, []).append((p.name, "zero"))
    return events


def layers(net: Network) -> int:
    """Populations on the longest path from an input (each lags one step more on PyNN), a population with a
    projection onto itself counted once more per neuron on the longest path inside it (``_chain``); if the
    projections between populations form a cycle, every population (and every path inside one) counts."""
    pops = [p.name for p in net.populations]
    into = {name: {pr.pre for pr in net.projections if pr.post == name and pr.pre in pops and pr.pre != name}
            for name in pops}
    own = {name: 1 + sum(_chain(pr.mask) for pr in net.projections if pr.pre == pr.post == name) for name in pops}
    depth: dict[str, int] = {}
    for _ in range(len(pops) + 1):  # longest-path relaxation; settles within len(pops) rounds unless cyclic
        new = {name: own[name] + max((depth.get(q, 0) for q in into[name]), default=0) for name in pops}
        if new == depth:
            return max(depth.values(), default=0)
        depth = new
    return sum(own.values())


def _chain(mask) -> int:
    """Synapses on the longest path through a population's projection onto itself (its mask as a graph of
    neurons); at least 1, and 1 more when the path closes on itself (a latch: silenced, never waited out)."""
    src, dst = np.nonzero(mask)
    n = mask.shape[0]
    order = np.argsort(src, kind="stable")
    src, dst = src[order], dst[order]
    starts = np.searchsorted(src, np.arange(n + 1))
    indeg = np.bincount(dst, minlength=n)
    level = np.zeros(n, dtype=np.int64)
    frontier, seen = np.flatnonzero(indeg == 0).tolist(), 0
    while frontier:  # Kahn's order: a neuron's level is settled once all its inputs are
        nxt = []
        for u in frontier:
            seen += 1
            for v in dst[starts[u]:starts[u + 1]].tolist():
                level[v] = max(level[v], level[u] + 1)
                indeg[v] -= 1
                if indeg[v] == 0:
                    nxt.append(v)
        frontier = nxt
    return max(1, int(level.max(initial=0))) + (1 if seen < n else 0)
