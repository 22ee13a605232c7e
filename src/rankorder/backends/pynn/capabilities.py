"""What the pynn backend cannot run, by name: constructs NEST or PyNN have no equivalent for (the constructs it
supports are declared in ``declared.py``)."""

from __future__ import annotations

import numpy as np

from rankorder.backends.pynn import translation as tr
from rankorder.model import Network


def refusal(network: Network, simulator: str = "nest", **_) -> str | None:
    """Why ``simulator`` cannot run ``network`` (None: it can)."""
    if simulator == "brian2":
        for p in network.populations:
            c = tr.cell(p, network.dt * 1e3)
            if c.tau_m == c.tau_syn:
                return (f"population {p.name!r} has du = dv = {p.du}: pyNN.brian2's IF_curr_exp solution divides by "
                        f"tau_m - tau_syn (NaN; use --simulator nest)")
        return None
    for p in network.populations:
        if p.reset_interval and not (tr.cell(p, network.dt * 1e3).swapped or p.du >= 1.0):
            return (f"population {p.name!r} has reset_interval with du = {p.du} and dv = {p.dv}; NEST can clear "
                    f"its voltage only, so it needs du = 1 or dv = 1 (or use --simulator brian2)")
    for pr in network.plastic_projections:
        if pr.plasticity.w_min != 0.0:
            return f"projection {pr.name!r} has STDP w_min = {pr.plasticity.w_min}; NEST's stdp_synapse bounds " \
                   f"weights at 0"
    return None


def run_refusal(network: Network, simulator: str, trials: int, biases: dict[str, np.ndarray]) -> str | None:
    """Why one run's arguments cannot be run (None: they can)."""
    for name, b in biases.items():
        if trials > 1 and np.ptp(b, axis=0).max(initial=0) > 0:
            return f"bias for {name!r} differs between trials; give one (size,) bias per run"
    if trials > 1 and simulator == "nest":
        for p in network.populations:
            if p.du <= 0.0 and not tr.cell(p, network.dt * 1e3).swapped:
                return (f"on NEST: population {p.name!r} has du = 0 (a current that never decays) and NEST cannot "
                        f"clear it between trials; run one trial per run")
    return None
