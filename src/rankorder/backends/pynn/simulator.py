"""PyNN 0.13 backend: a Network as SpikeSourceArray inputs, IF_curr_exp populations and Projections.

Simulators: ``pyNN.nest`` (NEST 3) and ``pyNN.brian2`` (Brian2's numpy target).
Each ``run`` builds the PyNN network once (``sim.setup`` .. ``sim.end``) with
the current weights, plastic projections as ``STDPMechanism(SpikePairRule,
AdditiveWeightDependence)`` when learning is on and as static synapses when
off, runs it, and reads spikes and weights back through neo.

Time: the grid is ``dt``. Trials run one after another in one simulation, in
windows of ``steps + gap`` steps; at each window's start every population's
``V`` is cleared (Brian2 also clears its synaptic currents; NEST cannot, see
``_check``), and during the gap every population is held far below threshold
so that nothing leaks into the next trial. Scheduled resets
(``reset_interval``) clear ``V`` of swapped populations (translation.py).
On NEST these are pauses of the simulation; on Brian2 a network operation.
An input spike at step k is emitted at ``(k + T0) dt``; a LIF spike at PyNN
time t is reported at step ``round(t / dt) - T0 - 1`` (the input's offset,
and one step for the neuron's own lag; deeper populations lag one more step
per neuron on the way, see docs/backends.md).
"""

from __future__ import annotations

import contextlib
import importlib
import io
import logging
import os
import sys

import numpy as np

from rankorder.backends.base import HeldWeights, spikes_from_raster
from rankorder.backends.pynn import translation as tr
from rankorder.backends.pynn.capabilities import refusal, run_refusal
from rankorder.backends.pynn.declared import DECLARATION
from rankorder.backends.pynn.nest_connector import array_connector, nest_weights, set_voltage
from rankorder.backends.pynn.schedule import SILENT_V, T0, schedule, timeline
from rankorder.errors import BackendUnavailable, RankorderError
from rankorder.model import Network

SIMULATORS = {"nest": "nest", "brian2": "brian2"}  # --simulator -> package needed
#: Appended to PyNN-Brian2's post pathway: its pre pathway runs first in a step, so a pre and a post event at
#: a synapse in the same step give +A_plus only; the reference (traces before weights) gives
#: A_plus - A_minus. ``lastupdate == t`` there means the pre pathway ran for this synapse in this step.
COINCIDENT_PAIR = """
weight = weight - w_max * A_minus * int(lastupdate == t)
weight = clip(weight, w_min, w_max)
"""


@contextlib.contextmanager
def _quiet():
    """Send file descriptor 1 to /dev/null: NEST's C++ side prints notes there (a --json output must stay JSON)."""
    sys.stdout.flush()
    saved = os.dup(1)
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        with contextlib.redirect_stdout(io.StringIO()):
            yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
        os.close(null)


def _import(simulator: str):
    if simulator not in SIMULATORS:
        raise RankorderError(f"backend 'pynn': simulator must be one of {sorted(SIMULATORS)}, got {simulator!r}")
    if importlib.util.find_spec(SIMULATORS[simulator]) is None:
        raise BackendUnavailable(f"backend 'pynn' with simulator {simulator!r} needs the package "
                                 f"{SIMULATORS[simulator]!r}: pip install "
                                 f"{'nest-simulator' if simulator == 'nest' else 'brian2'}")
    logging.getLogger("PyNN").setLevel(logging.ERROR)  # e.g. "NEST does not allow setting an initial value"
    if simulator == "nest":
        os.environ.setdefault("PYNEST_QUIET", "1")
        with _quiet():
            sim = importlib.import_module("pyNN.nest")
        return sim
    import brian2

    brian2.BrianLogger.log_level_warn()
    return importlib.import_module("pyNN.brian2")


class CompiledPyNN(HeldWeights):
    backend = "pynn"

    def __init__(self, network: Network, simulator: str):
        self.network = network
        self.simulator = simulator
        self.settings = {"simulator": simulator}
        self.sim = _import(simulator)
        self.dt_ms = network.dt * 1e3
        self.cells = {p.name: tr.cell(p, self.dt_ms) for p in network.populations}
        self._w = {p.name: np.array(p.weights, float) for p in network.plastic_projections}
        self._check()

    def _check(self) -> None:
        why = refusal(self.network, self.simulator)
        if why:
            raise RankorderError(f"backend 'pynn': {why}")

    # run ----------------------------------------------------------------------------------------------
    def _simulate(self, steps, rasters, trials, learn, biases, record_weights):
        # record_weights: PyNN gives no per-step weights; weight_history stays None (docs/semantics.md: optional)
        with _quiet() if self.simulator == "nest" else contextlib.nullcontext():
            return self._run(steps, rasters, trials, learn, biases), None

    def _run(self, steps, rasters, trials, learn, biases) -> dict[str, np.ndarray]:
        net, sim, dt = self.network, self.sim, self.dt_ms
        why = run_refusal(net, self.simulator, trials, biases)
        if why:
            raise RankorderError(f"backend 'pynn': {why}")
        window, gap, total, flush_at = timeline(net, steps, trials, learn, self.simulator)

        from pyNN.parameters import Sequence

        self._setup()
        pops = {}
        for p in net.populations:
            c = self.cells[p.name]
            pp = sim.Population(p.size, sim.IF_curr_exp(**c.params(biases[p.name][0])), label=p.name)
            pp.initialize(v=0.0)
            pp.record("spikes")
            pops[p.name] = pp
        for inp in net.inputs:
            r = rasters[inp.name]
            b, k, i = np.nonzero(r)
            times = (b * window + k + T0) * dt
            # pyNN.brian2 cannot build a one-neuron SpikeSourceArray: pad with a silent one
            size = max(inp.size, 2) if self.simulator == "brian2" else inp.size
            trains = np.empty(size, dtype=object)
            for n in range(size):
                trains[n] = Sequence(np.sort(times[i == n]))
            pops[inp.name] = sim.Population(size, sim.SpikeSourceArray(spike_times=trains), label=inp.name)
        projs, parrots = {}, {}
        inputs = {i.name for i in net.inputs}
        for pr in net.projections:
            c = self.cells[pr.post]
            w = self._w.get(pr.name, pr.weights)
            ii, jj = np.nonzero(pr.mask)
            if ii.size == 0:  # no synapse (an explicit mask drawn empty): nothing to build (pyNN.brian2 refuses it)
                continue
            sign = 1.0 if pr.sign == "excitatory" else -1.0  # PyNN: current-based inhibitory weights are negative
            conn = np.column_stack([ii, jj, sign * tr.pynn_weight(w[ii, jj], c), np.full(ii.size, pr.delay * dt)])
            receptor = "excitatory" if pr.sign == "excitatory" else "inhibitory"
            if pr.plasticity is not None and learn[pr.name]:
                s = tr.stdp_params(pr.plasticity, c.w_scale)
                syn = sim.STDPMechanism(
                    timing_dependence=sim.SpikePairRule(tau_plus=s["tau_plus"], tau_minus=s["tau_minus"],
                                                        A_plus=s["A_plus"], A_minus=s["A_minus"]),
                    weight_dependence=sim.AdditiveWeightDependence(w_min=s["w_min"], w_max=s["w_max"]),
                    weight=0.0, delay=pr.delay * dt,
                    dendritic_delay_fraction=1.0 if self.simulator == "nest" else 0.0)
            else:
                syn = sim.StaticSynapse(weight=0.0, delay=pr.delay * dt)
            source = pops[pr.pre]
            plastic_on = pr.plasticity is not None and learn[pr.name]
            shift = pr.delay + (1 if pr.pre in inputs else 0)  # steps NEST's pairing is off by (see _parrots)
            if plastic_on and self.simulator == "nest":  # one parrot population per (pre, shift), shared
                if (pr.pre, shift) not in parrots:
                    parrots[pr.pre, shift] = self._parrots(pops[pr.pre], shift, flush_at)
                source = parrots[pr.pre, shift]
            connector = array_connector() if self.simulator == "nest" else sim.FromListConnector
            projs[pr.name] = sim.Projection(source, pops[pr.post], connector(conn, column_names=["weight", "delay"]),
                                            syn, receptor_type=receptor, label=pr.name)
            if plastic_on and self.simulator == "brian2":
                import brian2

                for row in projs[pr.name]._brian2_synapses.values():
                    for syn_obj in row.values():
                        syn_obj.post.delay = (pr.delay - (1 if pr.pre in inputs else 0)) * dt * brian2.ms
                        syn_obj.post.code += COINCIDENT_PAIR
        events = schedule(net, steps, trials, window, gap)
        self._advance(pops, events, total * dt)

        spikes = {name: spikes_from_raster(r) for name, r in rasters.items()}
        fired = {}
        for p in net.populations:
            spikes[p.name], fired[p.name] = self._spikes(pops[p.name], p.size, steps, trials, window)
        for name, on in learn.items():
            pr = net.projection(name)
            # pair STDP from rest changes no weight of a projection whose post population never fired
            if on and fired[pr.post] and name in projs:
                if self.simulator == "nest":
                    w = nest_weights(projs[name], pr.shape)
                else:
                    w = np.asarray(projs[name].get("weight", format="array", gather=True), float)
                w = tr.model_weight(np.nan_to_num(w[: pr.shape[0], : pr.shape[1]], nan=0.0), self.cells[pr.post])
                self._w[name] = np.clip(w, pr.plasticity.w_min, pr.plasticity.w_max) * pr.mask
        self._end()
        return spikes

    # pieces -------------------------------------------------------------------------------------------
    def _setup(self) -> None:
        sim, dt = self.sim, self.dt_ms
        # the longest delay used is a projection's + 1 (a plastic one's parrot relay): NEST sizes every neuron's
        # input ring buffers by max_delay, so a generous bound costs memory and time per neuron
        longest = (max((pr.delay for pr in self.network.projections), default=1) + 2) * dt
        if self.simulator == "nest":
            with contextlib.redirect_stdout(io.StringIO()):
                sim.setup(timestep=dt, min_delay=dt, max_delay=max(longest, 10 * dt), verbosity="error",
                          spike_precision="on_grid")
        else:
            import brian2

            brian2.prefs.codegen.target = "numpy"
            brian2.defaultclock.dt = dt * brian2.ms
            sim.setup(timestep=dt, min_delay=dt, max_delay=max(dt * 1000, 10 * dt))

    def _parrots(self, pre, shift: int, flush_at: int | None):
        """NEST: ``pre``'s spikes repeated ``shift`` steps later by parrot neurons, for a plastic projection.

        _pairing: the reference pairs a pre spike with a post spike by their steps. NEST's stdp_synapse
        treats the whole delay d as dendritic and pairs ``t_post + d`` with ``t_pre``; and a PyNN neuron
        fed by an input fires one step later than one fed by a neuron. Taking the pre spikes from parrots
        ``d`` (+1 from an input) steps later makes the pairing interval the reference's; the price is
        that these spikes arrive ``shift`` steps late while learning is on (docs/backends.md). Brian2's
        pair rule is axonal (pairs ``t_post`` with ``t_pre + d``): there the post pathway is delayed by
        ``shift - 1`` steps instead, which keeps the delivery on time.
        """
        sim = self.sim
        parrots = sim.Population(pre.size, sim.native_cell_type("parrot_neuron")(), label=f"{pre.label}.parrots")
        sim.Projection(pre, parrots, sim.OneToOneConnector(), sim.StaticSynapse(weight=1.0, delay=shift * self.dt_ms))
        if flush_at is not None:
            flush = sim.Population(pre.size, sim.SpikeSourceArray(spike_times=[flush_at * self.dt_ms]),
                                   label=f"{pre.label}.flush")
            sim.Projection(flush, parrots, sim.OneToOneConnector(), sim.StaticSynapse(weight=1.0, delay=self.dt_ms))
        return parrots

    def _end(self) -> None:
        with contextlib.redirect_stdout(io.StringIO()):
            self.sim.end()

    def _advance(self, pops, events, t_stop: float) -> None:
        sim, dt = self.sim, self.dt_ms

        if self.simulator == "nest":
            import nest

            groups: dict[tuple, object] = {}

            def nodes(names):  # one NodeCollection per set of populations, built once
                key = tuple(sorted(names))
                if key not in groups:
                    nc = pops[key[0]].node_collection
                    for name in key[1:]:
                        nc = nc + pops[name].node_collection
                    groups[key] = nc
                return groups[key]

            with contextlib.redirect_stdout(io.StringIO()):
                sim.run(dt)  # PyNN's first run connects recorders and runs one min_delay more: kernel at 2 dt
                now = 2
                # later steps go to NEST directly (PyNN's run_until asks the kernel its status several times a
                # call), as Run calls between one Prepare and Cleanup: Simulate would prepare every time
                nest.Prepare()
                for n in sorted(events):
                    if n > now:
                        nest.Run((n - now) * dt)
                        now = n
                    for what, v in (("zero", 0.0), ("silence", SILENT_V)):
                        names = [name for name, w in events[n] if w == what]
                        if names:
                            set_voltage(nodes(names), v)
                end = int(round(t_stop / dt))
                if end > now:
                    nest.Run((end - now) * dt)
                nest.Cleanup()
        else:
            import brian2

            from pyNN.brian2 import simulator as b2sim

            def apply(actions):
                for name, what in actions:
                    g = pops[name].brian2_group
                    g.v_[:] = (0.0 if what == "zero" else SILENT_V) * 1e-3
                    if what == "zero":
                        g.ie_[:] = 0.0
                        g.ii_[:] = 0.0

            def op(t):
                n = int(round(float(t / brian2.ms) / dt))
                if n in events:
                    apply(events[n])

            b2sim.state.network.add(brian2.NetworkOperation(op, when="start", clock=b2sim.state.network.clock))
            sim.run_until(t_stop)

    def _spikes(self, pop, size: int, steps: int, trials: int, window: int) -> tuple[np.ndarray, int]:
        """The population's spikes inside the trials' windows, and how many it fired in the whole simulation."""
        trains = pop.get_data("spikes", gather=True).segments[0].spiketrains
        if self.simulator == "nest":  # pyNN.nest gives all spikes as one (cell ids, times) pair: no per-cell objects
            ids, times = trains.multiplexed
            index = np.asarray(pop.id_to_index(ids) if len(ids) else [], dtype=np.int64).reshape(-1)
            times = np.asarray(times.rescale("ms").magnitude, dtype=float).reshape(-1)
        else:
            index = np.concatenate([np.full(len(st), int(st.annotations["source_index"])) for st in trains] + [[]])
            times = np.concatenate([np.asarray(st.rescale("ms").magnitude) for st in trains] + [[]])
        n = np.rint(times / self.dt_ms).astype(np.int64) - T0 - 1
        b, k = np.divmod(n, window)
        keep = (k >= 0) & (k < steps) & (b >= 0) & (b < trials)
        out = np.column_stack([b[keep], k[keep], index[keep]]).astype(np.int64)
        return np.unique(out.reshape(-1, 3), axis=0), len(times)  # rows (trial, step, neuron), sorted as a raster's





class PyNNBackend:
    name = "pynn"
    declaration = DECLARATION
    refusal = staticmethod(refusal)

    def compile(self, network: Network, **settings) -> CompiledPyNN:
        return CompiledPyNN(network, DECLARATION.check(settings)["simulator"])


BACKEND = PyNNBackend()
