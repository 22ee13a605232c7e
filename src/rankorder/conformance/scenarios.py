"""Conformance scenarios: a network and a sequence of runs, simulated on every backend.

Each scenario returns (network, runs); a run is the keyword arguments of
``compiled.run``. Runs follow one another on the same compiled network, so
weights learned in one run carry into the next.
"""

from __future__ import annotations

import numpy as np

from rankorder.backends.numpy import BACKEND
from rankorder.conformance.grading import activity
from rankorder.model import LIF, STDP, Network, Projection, SpikeInput
from rankorder.synthetic import TRAVERSAL_OBJECTS, add_noise, dataset
from rankorder.traversal import (teacher_bias, test_stimulus, train, train_and_test, training_stimulus,
                                 traversal_network)


def _spike_raster(steps: int, n: int, spikes: list[tuple[int, int]], trials: int = 1) -> np.ndarray:
    """A (trials, steps, n) raster with the same (step, neuron) ``spikes`` in every trial."""
    r = np.zeros((trials, steps, n), dtype=bool)
    for k, i in spikes:
        r[:, k, i] = True
    return r


def single_lif():
    net = Network((LIF("n", 1, du=0.5, dv=0.2, vth=1.0),), (SpikeInput("in", 1),),
                  (Projection("p", "in", "n", "all_to_all", 0.6),))
    return net, [dict(steps=30, stimulus={"in": _spike_raster(30, 1, [(1, 0), (2, 0), (3, 0), (10, 0), (20, 0)])})]


def delays_and_inhibition():
    net = Network((LIF("a", 2, du=1.0, dv=1.0, vth=0.5), LIF("b", 2, du=0.3, dv=0.1, vth=0.8, bias=[0.0, 0.05])),
                  (SpikeInput("in", 2),),
                  (Projection("e", "in", "a", "one_to_one", 1.0, delay=1),
                   Projection("d", "a", "b", "all_to_all", np.array([[0.5, 0.2], [0.3, 0.9]]), delay=4),
                   Projection("i", "in", "b", "one_to_one", 0.4, delay=7, sign="inhibitory")))
    stim = _spike_raster(40, 2, [(0, 0), (3, 1), (5, 0), (6, 1), (20, 0), (21, 1), (22, 0)], trials=3)
    stim[1] = np.roll(stim[1], 2, axis=0)
    return net, [dict(steps=40, stimulus={"in": stim})]


def refractory_and_reset():
    net = Network((LIF("r", 1, du=0.0, dv=0.0, vth=1.0, bias=0.4, refractory=3),
                   LIF("z", 1, du=0.0, dv=0.5, vth=1.2, bias=0.2, reset_interval=7, reset_offset=2)),
                  (SpikeInput("in", 1),), (Projection("p", "in", "z", "all_to_all", 0.5),))
    return net, [dict(steps=30, stimulus={"in": _spike_raster(30, 1, [(1, 0), (4, 0), (9, 0)])})]


def periodic_reset():
    """A periodic reset between runs that do not end on its grid: v ramps on a bias (no leak) and the reset at
    every k % 5 == 2 decides when the neuron fires, so a reset one step early or late moves every spike; the
    first run's 23 steps leave the next run, of as many trials, 2 steps off the grid (a backend counting its own
    time must pad)."""
    net = Network((LIF("z", 2, du=1.0, dv=0.0, vth=0.9, bias=[0.25, 0.125], reset_interval=5, reset_offset=2),),
                  (SpikeInput("in", 2),), (Projection("p", "in", "z", "one_to_one", 0.5),))
    first = _spike_raster(23, 2, [(0, 0), (9, 1), (15, 0), (16, 1)], trials=2)
    first[1] = np.roll(first[1], 1, axis=0)
    second = _spike_raster(17, 2, [(3, 1), (8, 0), (9, 0)], trials=2)  # as many trials: the same batch runs on
    second[1] = np.roll(second[1], 2, axis=0)
    return net, [dict(steps=23, stimulus={"in": first}), dict(steps=17, stimulus={"in": second})]


def stdp_pairs():
    """Pre/post pairs at several lags, a coincident pair, and bounds."""
    stdp = STDP(A_plus=0.1, A_minus=0.12, tau_plus=0.004, tau_minus=0.006, w_min=0.0, w_max=0.5)
    net = Network((LIF("post", 2, du=1.0, dv=1.0, vth=0.5),), (SpikeInput("pre", 3), SpikeInput("teach", 2)),
                  (Projection("w", "pre", "post", "all_to_all", 0.2, plasticity=stdp),
                   Projection("t", "teach", "post", "one_to_one", 1.0)))
    pre = _spike_raster(40, 3, [(2, 0), (5, 1), (9, 2), (15, 0), (15, 1), (30, 2)])
    teach = _spike_raster(40, 2, [(3, 0), (8, 1), (14, 0), (14, 1), (25, 0)])
    return net, [dict(steps=40, stimulus={"pre": pre, "teach": teach}, learning=True, record_weights=True),
                 dict(steps=40, stimulus={"pre": pre, "teach": teach}, learning=False)]


def traversal_small():
    """The traversal network: one learning run per class, then a batch of test trials."""
    rng = np.random.default_rng(7)
    net = traversal_network(3, 2, levels=8)
    runs = []
    for c, obj in enumerate(TRAVERSAL_OBJECTS):
        x = add_noise(np.broadcast_to(obj.features(), (3, 3, 3)), 0.05, "feature", rng)
        stim, steps = training_stimulus(net, x)
        runs.append(dict(steps=steps, stimulus=stim, learning=True, bias=teacher_bias(net, c)))
    x = np.concatenate([add_noise(np.broadcast_to(o.features(), (4, 3, 3)), 0.1, "feature", rng)
                        for o in TRAVERSAL_OBJECTS])
    stim, steps = test_stimulus(net, x)
    runs.append(dict(steps=steps, stimulus=stim))
    return net, runs


def traversal_trained(features: int = 8, classes: int = 2, test_per_class: int = 1, seed: int = 0):
    """The trained traversal network's full test, as ``benchmarks/scale.py`` runs it at ``features`` x ``classes``:
    random objects (seed ``seed``), trained on the reference (two noisy traversals per class, sigma 0.05), then
    one test run of ``test_per_class`` traversals per class: long trials (the readout ramp runs 2 F L + 2 steps),
    run back to back or side by side by each backend (inter-trial gaps, state carried from trial to trial)."""
    rng = np.random.default_rng(seed)
    net = traversal_network(features, classes)
    base = rng.random((classes, 3, features))
    train_x = add_noise(np.repeat(base, 2, axis=0), 0.05, "feature", rng)
    test_x = add_noise(np.repeat(base, test_per_class, axis=0), 0.05, "feature", rng)
    trainer = BACKEND.compile(net)
    train(trainer, train_x, np.repeat(np.arange(classes), 2))
    trained = net.with_weights(trainer.weights)
    stim, steps = test_stimulus(trained, test_x)
    return trained, [dict(steps=steps, stimulus=stim)]


def trained_example(train: int, test: int, seed: int):
    """The traversal experiment's network (3 features, its 2 objects, feature noise 0.05) trained on the
    reference with ``train`` traversals per object, and ``test`` fresh traversals per object run on it:
    (trained network, test traversals, test Result)."""
    rng = np.random.default_rng(seed)
    train_x, train_y = dataset(TRAVERSAL_OBJECTS, 0.05, train, rng, "feature")
    test_x, _ = dataset(TRAVERSAL_OBJECTS, 0.05, test, rng, "feature")
    net = traversal_network(3, 2)
    compiled = BACKEND.compile(net)
    result = train_and_test(compiled, train_x, train_y, test_x)
    return net.with_weights(compiled.weights), test_x, result


def two_layers():
    """A chain input -> a -> b with delays 1 and 2: the second layer's timing depends on the first's."""
    net = Network((LIF("a", 3, du=0.5, dv=0.3, vth=0.6), LIF("b", 2, du=0.5, dv=0.3, vth=0.5)),
                  (SpikeInput("in", 3),),
                  (Projection("ia", "in", "a", "one_to_one", 0.9),
                   Projection("ab", "a", "b", "all_to_all", np.array([[0.7, 0.2], [0.3, 0.6], [0.4, 0.4]]), delay=2)))
    stim = _spike_raster(40, 3, [(1, 0), (2, 1), (3, 2), (12, 1), (13, 1), (20, 0), (21, 2), (30, 0), (30, 1)],
                         trials=2)
    stim[1] = np.roll(stim[1], 3, axis=0)
    return net, [dict(steps=40, stimulus={"in": stim})]


def random_network(seed: int, plastic: bool):
    """A random network that is active: 1-2 inputs, 1-3 LIF populations, random connectors, weights, delays
    and STDP. Each population is fed by an input or an earlier population; draws go on (from the seed's
    generator) until the reference's run spikes in every population and, if plastic, changes a weight."""
    rng = np.random.default_rng(seed)
    for _ in range(200):
        net, runs = _draw_network(rng, plastic)
        compiled = BACKEND.compile(net)
        if not activity([compiled.run(**r) for r in runs], runs):
            return net, runs
    raise RuntimeError(f"no active random network from seed {seed}")


def _draw_network(rng, plastic: bool):
    n_in = int(rng.integers(1, 3))
    inputs = tuple(SpikeInput(f"in{i}", int(rng.integers(1, 5))) for i in range(n_in))
    pops = tuple(LIF(f"p{i}", int(rng.integers(1, 6)), du=float(rng.choice([0.0, 0.2, 1.0])),
                     dv=float(rng.choice([0.0, 0.1, 0.5, 1.0])), vth=float(rng.uniform(0.3, 1.5)),
                     bias=rng.uniform(0, 0.05, 1)[0]) for i in range(int(rng.integers(1, 4))))
    sizes = {p.name: p.size for p in inputs + pops}
    names = list(sizes)
    # one feed per population from an input or an earlier population, then 0-4 projections anywhere
    pairs = [(str(rng.choice(names[: n_in + i])), p.name) for i, p in enumerate(pops)]
    pairs += [(str(rng.choice(names)), str(rng.choice([p.name for p in pops])))
              for _ in range(int(rng.integers(0, 5)))]
    projs = []
    for k, (pre, post) in enumerate(pairs):
        shape = (sizes[pre], sizes[post])
        stdp = STDP(0.05, 0.06, 0.005, 0.008, 0.0, 1.2) if plastic and rng.random() < 0.6 else None
        kind = "explicit" if rng.random() < 0.3 else ("one_to_one" if shape[0] == shape[1] and rng.random() < 0.4
                                                     else "all_to_all")
        if stdp is not None:  # as in docs/semantics.md: plastic projections are dense, excitatory, delay 1
            kind = "all_to_all"
        mask = rng.random(shape) < 0.6 if kind == "explicit" else None
        sign = "excitatory" if stdp is not None or k < len(pops) or rng.random() < 0.7 else "inhibitory"
        delay = 1 if stdp is not None else int(rng.integers(1, 5))
        projs.append(Projection(f"x{k}", pre, post, kind, rng.uniform(0.2, 1.2, shape), delay=delay,
                                sign=sign, plasticity=stdp, mask=mask))
    net = Network(pops, inputs, tuple(projs))
    steps = 50
    stim = {i.name: rng.random((1 if plastic else 2, steps, i.size)) < 0.2 for i in inputs}
    return net, [dict(steps=steps, stimulus=stim, learning=plastic)]


HAND_MADE = {"single_lif": single_lif, "delays_and_inhibition": delays_and_inhibition,
        "refractory_and_reset": refractory_and_reset, "periodic_reset": periodic_reset, "stdp_pairs": stdp_pairs,
        "two_layers": two_layers}
#: the scenarios a configuration whose quick mode is "small" runs in `make test`
QUICK_SMALL = ("single_lif", "delays_and_inhibition", "periodic_reset", "stdp_pairs", "two_layers")
ALL = {**HAND_MADE, "traversal_small": traversal_small, "traversal_trained": traversal_trained}
#: populations a scenario leaves silent by design (tests/conformance/test_activity.py): a test run has no teacher
SILENT = {"traversal_trained": ("teach",)}
#: scenarios whose size each configuration declares (``Configuration.sizes``: (features, classes, test per class))
SIZED = ("traversal_trained",)
