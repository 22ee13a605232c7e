"""The fast reference gives bit for bit what the literal loop (tests/backends/literal.py) gives.

The conformance suite holds other backends to the reference; this holds the
reference's shortcuts (skipped fixed points, row/column STDP, CSR delivery,
index spike recording) to the semantics as first written.
"""

import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rankorder.backends.numpy import BACKEND, c_loop, kernel
from rankorder.backends.numpy.delivery import SPARSE_DENSITY
from rankorder.synthetic import add_noise
from rankorder.model import LIF, STDP, Network, Projection, SpikeInput
from rankorder.traversal import traversal_network
from rankorder import traversal as tv
from tests.backends.literal import CompiledNumpy as Literal
from rankorder.conformance import scenarios


def assert_identical(a, b):
    assert a.steps == b.steps and a.trials == b.trials
    assert a.spikes.keys() == b.spikes.keys()
    for pop in a.spikes:
        assert a.spikes[pop].shape[1:] == (3,) and b.spikes[pop].dtype == np.int64
        assert np.array_equal(a.spikes[pop], b.spikes[pop]), pop
    assert a.weights.keys() == b.weights.keys()
    for name in a.weights:
        assert np.array_equal(a.weights[name], b.weights[name]), name
    assert (a.weight_history is None) == (b.weight_history is None)
    for name in a.weight_history or {}:
        assert np.array_equal(a.weight_history[name], b.weight_history[name]), name


ENGINES = ("c", "numpy")


def both(net, runs, before=None, engine=None):
    """Run ``runs`` on the literal loop and on each engine of the reference; all must agree bit for bit."""
    lit = Literal(net)
    fast = [BACKEND.compile(net) for _ in ENGINES]
    for f, e in zip(fast, ENGINES):
        f.engine = e
    if kernel.load() is None:
        fast = [f for f in fast if f.engine == "numpy"]
    for c in [lit] + fast:
        if before:
            before(c)
    for r in runs:
        want = lit.run(**r)
        for f in fast:
            assert_identical(want, f.run(**r))
    return fast[0]


@pytest.mark.parametrize("scen", sorted(scenarios.ALL))
def test_scenarios(scen):
    both(*scenarios.ALL[scen]())


def random_network(seed: int):
    """Larger than the conformance ones: refractory and reset populations, sparse masks, busy inputs."""
    rng = np.random.default_rng(seed)
    inputs = tuple(SpikeInput(f"in{i}", int(rng.integers(2, 12))) for i in range(int(rng.integers(1, 3))))
    pops = []
    for i in range(int(rng.integers(1, 4))):
        kind = rng.integers(3)
        extra = dict(refractory=int(rng.integers(1, 4))) if kind == 1 else (
            dict(reset_interval=7, reset_offset=int(rng.integers(7))) if kind == 2 else {})
        pops.append(LIF(f"p{i}", int(rng.integers(2, 30)), du=float(rng.choice([0.0, 0.3, 1.0])),
                        dv=float(rng.choice([0.0, 0.1, 1.0])), vth=float(rng.uniform(0.3, 1.5)),
                        bias=rng.uniform(-0.02, 0.05, 1)[0], **extra))
    sizes = {p.name: p.size for p in inputs + tuple(pops)}
    projs = []
    for k in range(int(rng.integers(2, 7))):
        pre, post = str(rng.choice(list(sizes))), str(rng.choice([p.name for p in pops]))
        shape = (sizes[pre], sizes[post])
        kind = str(rng.choice(["explicit", "all_to_all"] + (["one_to_one"] if shape[0] == shape[1] else [])))
        mask = rng.random(shape) < rng.choice([0.1, SPARSE_DENSITY, 0.7]) if kind == "explicit" else None
        stdp = STDP(0.05, 0.06, 0.005, 0.008, 0.1, 1.2) if rng.random() < 0.5 else None
        sign = "excitatory" if stdp is not None or rng.random() < 0.7 else "inhibitory"
        projs.append(Projection(f"x{k}", pre, post, kind, rng.uniform(0.1, 1.0, shape), delay=int(rng.integers(1, 5)),
                                sign=sign, plasticity=stdp, mask=mask))
    return Network(tuple(pops), inputs, tuple(projs)), rng


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_random_networks(seed):
    net, rng = random_network(seed)
    steps = 60
    rate = rng.choice([0.05, 0.3])
    learn = {i.name: rng.random((1, steps, i.size)) < rate for i in net.inputs}
    test = {i.name: rng.random((3, steps, i.size)) < rate for i in net.inputs}
    both(net, [dict(steps=steps, stimulus=learn, learning=True, record_weights=True),
               dict(steps=steps, stimulus=learn, learning=True),
               dict(steps=steps, stimulus=test, learning=False),
               dict(steps=steps, stimulus=test, learning=False,  # a bias per trial
                    bias={net.populations[0].name: rng.uniform(-0.02, 0.08, (3, net.populations[0].size))})])


def test_weights_set_out_of_bounds_are_clipped_as_written():
    net, _ = scenarios.stdp_pairs()
    run = scenarios.stdp_pairs()[1][0]
    w = np.full((3, 2), 0.9)  # above w_max = 0.5
    fast = both(net, [run], before=lambda c: c.set_weights({"w": w}))
    assert fast.weights["w"].max() <= 0.5


def test_compiled_kernel_is_built_where_a_compiler_exists():
    """Where there is a C compiler, the compiled loop must build: it is the one measured and tested."""
    if kernel._compiler() is None or os.environ.get("RANKORDER_NUMPY_ENGINE", "").lower() == "numpy":
        pytest.skip("no C compiler here: the reference runs its NumPy loop")
    assert kernel.load() is not None, kernel.error()
    assert BACKEND.compile(scenarios.single_lif()[0]).engine == "c"


def test_spike_buffer_grows(monkeypatch):
    net = Network((LIF("n", 50, du=1.0, dv=1.0, vth=0.5),), (SpikeInput("in", 50),),
                  (Projection("p", "in", "n", "one_to_one", 1.0),))
    # 100k spikes per trial: more than the first chunk of records holds, also for a block of one trial
    stim = {"in": np.ones((3, 1000, 50), dtype=bool)}
    chunks = []
    real = c_loop.Recorded.__init__
    monkeypatch.setattr(c_loop.Recorded, "__init__", lambda self, c, n: chunks.append(len(c)) or real(self, c, n))
    both(net, [dict(steps=1000, stimulus=stim)])
    assert kernel.load() is None or min(chunks) > 1


def traversal_runs(n_features: int, seed: int, train: int, test: int) -> tuple:
    """A 3-class traversal network (6 levels) and its runs: one learning run per class of ``train`` noisy
    traversals of a random object, then one batched test of ``test`` traversals per class."""
    rng = np.random.default_rng(seed)
    net = traversal_network(n_features, 3, levels=6)
    base = rng.random((3, 3, n_features))
    runs = []
    for c in range(3):
        traversals = add_noise(np.broadcast_to(base[c], (train, 3, n_features)), 0.1, "feature", rng)
        stim, steps = tv.training_stimulus(net, traversals)
        runs.append(dict(steps=steps, stimulus=stim, learning=True, bias=tv.teacher_bias(net, c)))
    stim, steps = tv.test_stimulus(net, add_noise(np.repeat(base, test, axis=0), 0.1, "feature", rng))
    runs.append(dict(steps=steps, stimulus=stim))
    return net, runs


def test_traversal_training_and_batched_test():
    net, runs = traversal_runs(5, seed=1, train=4, test=3)
    fast = both(net, runs)
    result = fast.run(**runs[-1])
    # the accumulator's first spike names the class with most order-detector spikes (flush spikes, one per
    # detector and contact, cancelled; ties to the lowest class)
    p = tv.params_of(net)
    evidence = np.zeros((result.trials, p.n_classes), dtype=int)
    for c in range(p.n_classes):
        np.add.at(evidence[:, c], result.spikes[tv.detector(c)][:, 0], 1)
    evidence -= p.contacts * p.n_features * p.levels
    assert result.decisions().tolist() == np.argmax(evidence, axis=1).tolist()


def test_reset_step_with_input_is_not_mistaken_for_rest():
    """du = 0 keeps an input that lands on a reset step; the next reset must still clear it."""
    net = Network((LIF("z", 1, du=0.0, dv=1.0, vth=1.0, reset_interval=10, reset_offset=0),), (SpikeInput("in", 1),),
                  (Projection("p", "in", "z", "all_to_all", 0.6),))
    stim = np.zeros((1, 40, 1), dtype=bool)
    stim[0, [9, 24], 0] = True  # arrive at 10 (a reset step) and 25
    both(net, [dict(steps=40, stimulus={"in": stim})])
    assert len(BACKEND.compile(net).run(40, {"in": stim}).spikes["z"]) == 0
