"""The Brian2 objects of one network, on the active device (runtime or cpp_standalone)."""

from __future__ import annotations

import numpy as np

from rankorder.backends.brian2.layout import Layout
from rankorder.backends.brian2.mapping import POST_LEARN, PRE_LEARN, MAPPING, neuron_code, shift_code
from rankorder.model import Network

STOP_CPP = """
int rankorder_stop(int now, int last)
{
    if (now >= last)
        Network::_globally_stopped = true;  // the network loop ends after this step
    return 0;
}
"""


def stop_function(b2):
    """``rankorder_stop(now, last)``: ends a standalone execution after step ``last`` (Brian2's network loop
    checks ``Network::_globally_stopped`` after every step), so a short run does not simulate a whole chunk."""
    f = b2.Function(lambda now, last: 0, arg_units=[1, 1], return_unit=1, arg_types=["integer", "integer"],
                    return_type="integer", stateless=False)
    f.implementations.add_implementation("cpp", STOP_CPP, name="rankorder_stop",
                                         compiler_kwds={"headers": ['"network.h"']})
    return f


def flag_threshold():
    """A cpp_standalone code object whose ``threshold`` template (templates/threshold.cpp) skips eight unset
    flags at a time: for events whose condition is one boolean variable, at rest nearly everywhere."""
    from brian2.devices.cpp_standalone.codeobject import CPPStandaloneCodeObject

    class FlagThreshold(CPPStandaloneCodeObject):
        templater = CPPStandaloneCodeObject.templater.derive("rankorder.backends.brian2")

    return FlagThreshold


class Build:
    """The Brian2 objects of one network (on the active device)."""

    def __init__(self, b2, net: Network, layout: Layout, chunk: int, standalone: bool = False):
        dt = net.dt * b2.second
        lay = layout
        rules = len(lay.rules)
        self.stim = b2.TimedArray(np.zeros((chunk, max(lay.n_in, 1))), dt=dt, name="stim")
        eqs = [d for d, _, _ in MAPPING["neurons"].values()] + [f"b{j} : 1" for j in range(1, lay.slots + 1)]
        eqs += [d.format(r=r) for r in range(1, rules + 1) for d, _ in MAPPING["traces"].values()]
        step, update, threshold, reset = neuron_code(lay.slots, rules, standalone)
        if rules:  # the traces take this step's spikes before the synapses run (the reset runs with them)
            reset += "".join(f"\nx{r} += 1\ny{r} += 1" for r in range(1, rules + 1)) + "\nsk = timestep(t, dt)"
        namespace = {"stim": self.stim}
        if standalone:
            namespace["rankorder_stop"] = stop_function(b2)
        g = b2.NeuronGroup(lay.n, "\n".join(eqs), threshold=threshold, reset=reset, dt=dt, name="neurons",
                           events={"active": "act"}, namespace=namespace)
        for var, values in lay.neuron_arrays(net).items():
            setattr(g, var, values)
        for r, st in enumerate(lay.rules, start=1):
            for var, (_, value) in MAPPING["traces"].items():
                if value is not None:
                    setattr(g, f"{var}{r}", value(st, net.dt))
        g.ref_end = -1
        g.sk = -1
        g.L = 1
        g.n_run = chunk
        g.act = True
        g.lrn = 1
        # the step's scalars, then the update of the neurons whose ``act`` is set (mapping.py's schedule)
        if step:
            g.run_regularly(step, dt=dt, when="groups", order=-3, name="neurons_step")
        g.thresholder["active"].when, g.thresholder["active"].order = "groups", -2
        g.run_on_event("active", update, when="groups", order=-1)
        if standalone:
            for event in ("spike", "active"):
                g.thresholder[event].codeobj_class = flag_threshold()
        for k, (name, depth) in enumerate((n, d) for n, d in lay.depth.items() if d > 2):
            o = lay.offset[name]
            g[o:o + net.population(name).size].run_regularly(shift_code(depth), dt=dt, when="groups", order=1 + k,
                                                              name=f"neurons_delayline_{k}")
        g.resetter["spike"].when = "after_thresholds"
        self.group = g
        self.monitor = b2.SpikeMonitor(g, name="spikes")
        self.syn = {}
        objs = [g, self.monitor]
        for order, key in enumerate(sorted(lay.groups)):
            delay, rule = key
            arrays = lay.synapse_arrays(key)
            name = f"syn_d{delay}_{f'stdp{rule}' if rule else 'static'}"
            if rule:
                model = [d for d, _ in MAPPING["synapses"].values()]
                s = b2.Synapses(g, g, "\n".join(model), dt=dt, name=name,
                                on_pre={"pre": f"b{delay}_post += w\nact_post = True\n" + PRE_LEARN.format(r=rule)},
                                on_post={"post": POST_LEARN.format(r=rule)},
                                delay={"pre": 0 * b2.second, "post": 0 * b2.second})
                s.post.when, s.post.order = "after_synapses", order
            else:
                s = b2.Synapses(g, g, MAPPING["synapses"]["w"][0], dt=dt, name=name,
                                on_pre={"pre": f"b{delay}_post += w\nact_post = True"}, delay={"pre": 0 * b2.second})
            s.pre.when, s.pre.order = "synapses", order
            s.connect(i=arrays["i"], j=arrays["j"])
            s.w = arrays["w"]
            if rule:
                for var, (_, value) in MAPPING["synapses"].items():
                    if value is not None and var != "w":
                        setattr(s, var, value(lay.rules[rule - 1]))
            self.syn[key] = s
            objs.append(s)
        self.network = b2.Network(objs)
