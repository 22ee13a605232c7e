"""Where every population and projection lives in the one NeuronGroup and its Synapses objects, and which
trials of a run share their biases."""

from __future__ import annotations

import numpy as np

from rankorder.backends.brian2.mapping import MAPPING
from rankorder.model import Network


class Layout:
    """Where every population lives in the one NeuronGroup, and every projection in its Synapses.

    Synapse groups are keyed ``(delay, rule)``: ``rule`` 0 for static projections, r >= 1 for the r-th
    distinct STDP rule (projections with equal STDP parameters share its traces and constants).
    """

    def __init__(self, net: Network):
        self.offset, n = {}, 0
        for p in tuple(net.inputs) + tuple(net.populations):
            self.offset[p.name] = n
            n += p.size
        self.n = n
        self.n_in = sum(i.size for i in net.inputs)
        live = [pr for pr in net.projections if pr.n_synapses]  # no synapse: nothing to simulate
        self.slots = max([pr.delay for pr in live], default=1)
        #: population -> its longest incoming delay, where that is > 1 (slots 2.. are shifted for these only)
        self.depth = {}
        for pr in live:
            if pr.delay > max(1, self.depth.get(pr.post, 0)):
                self.depth[pr.post] = pr.delay
        self.rules: list = []  # distinct STDP rules, in order of first use; rule r is self.rules[r - 1]
        self.groups: dict[tuple[int, int], list] = {}  # (delay, rule) -> projections
        for pr in live:
            rule = 0
            if pr.plasticity is not None:
                if pr.plasticity not in self.rules:
                    self.rules.append(pr.plasticity)
                rule = self.rules.index(pr.plasticity) + 1
            self.groups.setdefault((pr.delay, rule), []).append(pr)
        self.where = {}  # projection -> (group key, first synapse, local pre indices, local post indices)
        for key, projs in self.groups.items():
            start = 0
            for pr in projs:
                ii, jj, _ = pr.synapses()
                self.where[pr.name] = (key, start, ii, jj)
                start += len(ii)

    def synapse_arrays(self, key) -> dict[str, np.ndarray]:
        """Global pre/post indices and initial weights of one Synapses object."""
        out: dict[str, list] = {"i": [], "j": [], "w": []}
        for pr in self.groups[key]:
            _, _, ii, jj = self.where[pr.name]
            out["i"].append(self.offset[pr.pre] + ii)
            out["j"].append(self.offset[pr.post] + jj)
            out["w"].append(np.asarray(MAPPING["synapses"]["w"][1](pr), dtype=float))
        return {k: np.concatenate(v) for k, v in out.items()}

    def neuron_arrays(self, net: Network) -> dict[str, np.ndarray]:
        out = {}
        for var, (_, for_input, for_lif) in MAPPING["neurons"].items():
            if for_input is None:
                continue
            parts = [np.broadcast_to(np.asarray(for_input(i)), (i.size,)) for i in net.inputs]
            parts += [np.broadcast_to(np.asarray(for_lif(p)), (p.size,)) for p in net.populations]
            out[var] = np.concatenate(parts)
        out["awake"] = out["awake"].astype(bool)
        for name, depth in self.depth.items():  # slots 3.. shift every step: never skipped
            if depth > 2:
                out["awake"][self.offset[name]:self.offset[name] + net.population(name).size] = True
        out["col"] = np.concatenate([np.arange(self.n_in), np.zeros(self.n - self.n_in, dtype=int)])
        return out


def segments(biases: dict[str, np.ndarray], trials: int) -> list[tuple[int, int]]:
    """Runs of consecutive trials with the same biases (the bias is a variable, set once per segment)."""
    cuts = [0]
    for b in range(1, trials):
        if any(not np.array_equal(v[b], v[b - 1]) for v in biases.values()):
            cuts.append(b)
    cuts.append(trials)
    return list(zip(cuts[:-1], cuts[1:]))
