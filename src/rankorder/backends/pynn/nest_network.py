"""The NEST network a compiled PyNN network keeps from run to run (pyNN.nest): built at its first run, then
every run moves its stimulus forward to the kernel's time, sets its biases, switches learning and starts
from the state a fresh network starts from.

Learning, per plastic projection, on up to two paths, each built when a run first needs it:

- the plastic path: parrots of the pre population onto the post population through the STDPMechanism
  (``CompiledPyNN._parrots`` says why parrots); each projection has its own parrots, fed through a
  ``bernoulli_synapse`` whose ``p_transmit`` is 1 while its learning is on and 0 otherwise, so that a run
  without learning neither delivers through this path nor changes its weights (nothing reaches its
  synapses);
- the static path: pre onto post at the learned weights (StaticSynapse), delivering on time while learning
  is off; its weights are 0 while learning is on, and written from the learned ones when next used.

State between runs, as between the trials of one run (schedule.py): ``V`` cleared at the start, every
population held below threshold during the gap at the end while the last spikes land, synaptic currents
decayed over it (a population whose current never decays, du = 0, has the network built again for every
run instead: NEST cannot set a current). STDP: the post populations' spike histories (and their traces)
are cleared at a learning run's start (NEST's ``clear``), and a learning run starts only once the pre
traces of its synapses have decayed to exp(-32) (~1e-14) of a pair's step since the last spike on the
plastic path (the flush of the previous learning run): the kernel idles until then. NEST can set a
synapse's trace (``Kplus``), but over millions of synapses that costs more than the idle steps.
"""

from __future__ import annotations

import contextlib
import io
import logging
import math
import time

import numpy as np

from rankorder.backends.pynn import translation as tr
from rankorder.backends.pynn.nest_connector import node_ids, set_voltage
from rankorder.backends.pynn.schedule import SILENT_V, T0, schedule, timeline

LOG = logging.getLogger(__name__)  # progress of long runs (INFO): one line per trial started
QUIET_TAUS = 32  # tau_plus: how long the plastic path is silent before a learning run starts (exp(-32) ~ 1e-14)


def advance(pops, events: dict[int, list[tuple[str, str]]], now: int, end: int, dt: float, extra=None) -> None:
    """Run the kernel from step ``now`` to ``end``, pausing at each event step to apply its voltage events
    (and ``extra(step)``, when given), as Run calls between one Prepare and Cleanup: Simulate would prepare
    every time, and PyNN's run_until asks the kernel its status several times a call."""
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

    nest.Prepare()
    begin, t0 = now, time.perf_counter()
    for n in sorted(events):
        if n > now:
            nest.Run((n - now) * dt)
            now = n
        if LOG.isEnabledFor(logging.INFO) and any(w == "zero" for _, w in events[n]):
            LOG.info("step %d of %d (%.1f s)", now - begin, end - begin, time.perf_counter() - t0)
        for what, v in (("zero", 0.0), ("silence", SILENT_V)):
            names = [name for name, w in events[n] if w == what]
            if names:
                set_voltage(nodes(names), v)
        if extra is not None:
            extra(n)
    if end > now:
        nest.Run((end - now) * dt)
    nest.Cleanup()


class NestNetwork:
    """One compiled network's pyNN.nest network (``owner``: its CompiledPyNN, which builds the pieces)."""

    def __init__(self, owner):
        self.owner = owner
        net, sim = owner.network, owner.sim
        owner._setup()
        self.pops = {p.name: owner._population(p, p.bias) for p in net.populations}
        self.bias = {p.name: np.broadcast_to(np.asarray(p.bias, float), (p.size,)) for p in net.populations}
        for inp in net.inputs:
            self.pops[inp.name] = owner._input(inp, owner._spike_trains(inp, np.zeros((0, 1, inp.size)), 1, 0))
        self.static = {}  # projection name -> its PyNN Projection (non-plastic ones: built now)
        for pr in net.projections:
            if pr.plasticity is None:
                proj = owner._projection(pr, self.pops[pr.pre], self.pops[pr.post], None, False)
                if proj is not None:
                    self.static[pr.name] = proj
        self.plastic = {}  # plastic projection -> (Projection, parrots' gate connections, flush source)
        self.state = {pr.name: {"plastic": False, "static": "none"} for pr in net.plastic_projections}
        self.now = 0              # the kernel's step
        self.quiet_at = 0         # the first step a learning run's trials may start at
        self.started = False
        self.inputs = {i.name for i in net.inputs}

    # paths ----------------------------------------------------------------------------------------------
    def _plastic_path(self, pr):
        """The plastic path of ``pr``: parrots ``shift`` steps behind its pre population behind a closed gate,
        a flush source into the parrots, the STDP projection from the parrots at the current weights."""
        import nest
        from pyNN.parameters import Sequence

        o, sim, dt = self.owner, self.owner.sim, self.owner.dt_ms
        shift = pr.delay + (1 if pr.pre in self.inputs else 0)
        pre = self.pops[pr.pre]
        parrots = sim.Population(pre.size, sim.native_cell_type("parrot_neuron")(), label=f"{pr.name}.parrots")
        nest.Connect(pre.node_collection, parrots.node_collection, "one_to_one",
                     {"synapse_model": "bernoulli_synapse", "p_transmit": 0.0, "weight": 1.0, "delay": shift * dt})
        gate = (pre.node_collection, parrots.node_collection)  # queried when used: NEST re-sorts connections
        flush = sim.Population(pre.size, sim.SpikeSourceArray(spike_times=Sequence([])), label=f"{pr.name}.flush")
        sim.Projection(flush, parrots, sim.OneToOneConnector(), sim.StaticSynapse(weight=1.0, delay=dt))
        proj = o._projection(pr, parrots, self.pops[pr.post], o._w[pr.name], True)
        return proj, gate, flush

    def _switch(self, learn: dict[str, bool]) -> None:
        """Build the paths this run needs and bring their weights to ``owner._w`` (or 0)."""
        net, o = self.owner.network, self.owner
        for name, on in learn.items():
            pr, st = net.projection(name), self.state[name]
            if not pr.n_synapses:
                continue
            if on:
                if name not in self.plastic:
                    self.plastic[name] = self._plastic_path(pr)
                elif not st["plastic"]:
                    write_weights(self.plastic[name][0], pr, o._w[name], self.owner.cells[pr.post])
                st["plastic"] = True
                if st["static"] not in ("none", "zero"):
                    write_weights(self.static[name], pr, None, None)
                    st["static"] = "zero"
            else:
                if name not in self.static:
                    self.static[name] = o._projection(pr, self.pops[pr.pre], self.pops[pr.post], o._w[name], False)
                elif st["static"] != "current":
                    write_weights(self.static[name], pr, o._w[name], self.owner.cells[pr.post])
                st["static"] = "current"

    def weights_set(self, names) -> None:
        """``owner._w`` changed for ``names`` (set_weights): the paths' copies are out of date."""
        for name in names:
            st = self.state[name]
            st["plastic"] = False
            if st["static"] == "current":
                st["static"] = "stale"

    # one run --------------------------------------------------------------------------------------------
    def run(self, steps, rasters, trials, learn, biases) -> dict[str, np.ndarray]:
        from pyNN.parameters import Sequence

        o, net, dt = self.owner, self.owner.network, self.owner.dt_ms
        window, gap, total, flush_at = timeline(net, steps, trials, learn, "nest")
        on = [name for name, v in learn.items() if v and name in self.state and net.projection(name).n_synapses]
        start = max(self.now, self.quiet_at - T0) if on else self.now
        with contextlib.redirect_stdout(io.StringIO()):
            self._switch(learn)
            self._set_biases(biases)
            for inp in net.inputs:
                self.pops[inp.name].set(spike_times=o._spike_trains(inp, rasters[inp.name], window, start))
            for name in self.plastic:
                times = [(start + flush_at) * dt] if name in on else []
                self.plastic[name][2].set(spike_times=Sequence(times))
            if not self.started:  # PyNN's first run connects recorders and runs one min_delay more
                o.sim.run(dt)
                self.now, self.started = 2, True
            events = {start + n: ev for n, ev in schedule(net, steps, trials, window, gap, continued=True).items()}
            events.setdefault(start + T0, [])
            posts = sorted({net.projection(name).post for name in on})

            def extra(n):  # a learning run starts with its post histories cleared and its gates open
                if n == start + T0:
                    for post in posts:
                        self.pops[post].node_collection.set(clear=True)
                    for name in on:
                        _gate(self.plastic[name][1], 1.0)

            advance(self.pops, events, self.now, start + total, dt, extra)
            for name in on:
                _gate(self.plastic[name][1], 0.0)
        self.now = start + total
        LOG.info("run of %d x %d steps done (learning %s), kernel at step %d", trials, steps, bool(on), self.now)
        if on:
            tau = max(net.projection(name).plasticity.tau_plus for name in on)
            self.quiet_at = start + flush_at + 1 + int(math.ceil(QUIET_TAUS * tau / net.dt))
        spikes, fired = {}, {}
        for p in net.populations:
            spikes[p.name], fired[p.name] = o._spikes(self.pops[p.name], p.size, steps, trials, window, start, True)
        o._read_weights({name: self.plastic[name][0] for name in on}, learn, fired)
        for name in on:  # what the plastic path learned is now owner._w; the static path must take it up
            self.state[name]["static"] = "zero" if self.state[name]["static"] != "none" else "none"
        return spikes

    def _set_biases(self, biases) -> None:
        """Each population's bias for this run, where it differs from the last run's."""
        for p in self.owner.network.populations:
            b = np.asarray(biases[p.name][0], float)
            if np.array_equal(b, self.bias[p.name]):
                continue
            params = self.owner.cells[p.name].params(b)
            key = "v_thresh" if self.owner.cells[p.name].swapped else "i_offset"
            self.pops[p.name].set(**{key: params[key]})
            self.bias[p.name] = b.copy()


def _gate(nodes, p: float) -> None:
    """Open (1) or close (0) the bernoulli_synapse gates from a pre population to its parrots."""
    import nest

    nest.GetConnections(*nodes, synapse_model="bernoulli_synapse").set(p_transmit=p)


def write_weights(proj, pr, w, cell) -> None:
    """A projection's NEST weights set to model weights ``w`` ((pre, post); None: all 0), in one call."""
    import nest

    conns = nest.GetConnections(synapse_model=proj.nest_synapse_model, synapse_label=proj.nest_synapse_label)
    if len(conns) == 0:
        return
    if w is None:
        conns.set(weight=0.0)
        return
    got = conns.get(["source", "target"])
    src = np.atleast_1d(np.asarray(got["source"])) - int(node_ids(proj.pre)[0])
    tgt = np.atleast_1d(np.asarray(got["target"])) - int(node_ids(proj.post)[0])
    sign = 1.0 if pr.sign == "excitatory" else -1.0
    conns.set(weight=(sign * 1000.0 * tr.pynn_weight(np.asarray(w, float)[src, tgt], cell)).tolist())
