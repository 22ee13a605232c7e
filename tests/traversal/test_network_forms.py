"""The traversal network's forms: a shared teacher, the readout ramp's weight, the level count."""

import numpy as np
import pytest

from rankorder import backends
from rankorder import traversal as tv
from rankorder.algorithm import TemporalClassifier
from rankorder.errors import RankorderError
from rankorder.traversal import train_and_test
from rankorder.synthetic import TRAVERSAL_OBJECTS, dataset, onsets


def _traversals(seed=3, train=12, test=40):
    rng = np.random.default_rng(seed)
    train_x, train_y = dataset(TRAVERSAL_OBJECTS, 0.05, train, rng)
    test_x, test_y = dataset(TRAVERSAL_OBJECTS, 0.05, test, rng)
    return train_x, train_y, test_x, test_y


def _run(net, train_x, train_y, test_x):
    compiled = backends.get("numpy").compile(net)
    training: list = []
    result = train_and_test(compiled, train_x, train_y, test_x, training)
    return result, compiled.weights, training


def test_shared_teacher_learns_and_decides_as_a_teacher_per_class():
    train_x, train_y, test_x, _ = _traversals()
    algo = TemporalClassifier().fit(train_x, train_y, onsets(3)).predict(test_x, onsets(3))
    old, w_old, _ = _run(tv.traversal_network(3, 2, shared_teacher=False), train_x, train_y, test_x)
    new, w_new, training = _run(tv.traversal_network(3, 2, shared_teacher=True), train_x, train_y, test_x)
    assert tv.params_of(new.network).teachers == 3 and tv.params_of(old.network).teachers == 6
    assert all(np.array_equal(w_old[k], w_new[k]) for k in w_old)
    agree_old, agree_new = old.decisions() == algo, new.decisions() == algo
    assert agree_old.mean() > 0.9 and np.all(agree_new[agree_old])
    assert np.array_equal(new.decisions(), old.decisions())
    # while class c is taught, the shared relays reach every class: the others stay silent all run long
    for c, r in enumerate(training):
        assert len(r.spikes["teach"]) > 0
        assert [len(r.spikes[tv.detector(k)]) > 0 for k in range(2)] == [k == c for k in range(2)]


@pytest.mark.parametrize("ramp", [1, 3, 16])
def test_ramp_decides_by_the_evidence_in_steps_of_its_weight(ramp):
    """Accumulator c holds evidence e_c and crosses E_max + 1/2 after floor((E_max + 1/2 - e_c) / r) + 1 ramp
    steps: the first to cross decides, ties to the lowest class; every accumulator crosses within the trial."""
    train_x, train_y, test_x, _ = _traversals(seed=5, train=8, test=20)
    net = tv.traversal_network(3, 2, levels=8, ramp=ramp, shared_teacher=True)
    p = tv.params_of(net)
    assert p.readout_steps == p.max_evidence // ramp + 2
    result, _, _ = _run(net, train_x, train_y, test_x)
    evidence = np.zeros((result.trials, 2), dtype=int)
    for c in range(2):
        np.add.at(evidence[:, c], result.spikes[tv.detector(c)][:, 0], 1)
    evidence -= p.contacts * p.n_features * p.levels  # the flushes' spikes, cancelled at the accumulator
    cross = (p.max_evidence + 0.5 - evidence) // ramp + 1
    assert result.decisions().tolist() == np.argmin(cross, axis=1).tolist()
    acc = result.spikes["accumulator"]
    assert {(int(b), int(c)) for b, _, c in acc} == {(b, c) for b in range(result.trials) for c in range(2)}


@pytest.mark.parametrize("shared", [False, True])
def test_population_sizes_are_the_built_network_s(shared):
    p = tv.TraversalParams(4, 3, levels=5, shared_teacher=shared)
    net = tv.traversal_network(4, 3, levels=5, shared_teacher=shared)
    assert tv.population_sizes(p) == {q.name: q.size for q in net.populations}
    assert tv.population_sizes(p)["teach"] == (4 if shared else 12)


def test_network_files_from_before_ramp_and_shared_teacher_read_as_built():
    net = tv.traversal_network(3, 2, shared_teacher=False)
    meta = tuple((k, v) for k, v in net.metadata if k not in ("ramp", "shared_teacher"))
    old = type(net)(net.populations, net.inputs, net.projections, net.readout, dt=net.dt, name=net.name,
                    metadata=meta)
    p = tv.params_of(old)
    assert (p.ramp, p.shared_teacher, p.teachers) == (1, False, 6)
    assert tv.teacher_bias(old, 1)["teach"].tolist() == [-1.0] * 3 + [0.0] * 3


@pytest.mark.parametrize("field, value, fragment", [
    ("ramp", 0, "traversal network ramp must be an integer >= 1, got 0"),
    ("ramp", 2.5, "traversal network ramp must be an integer >= 1, got 2.5"),
    ("shared_teacher", "yes", "traversal network shared_teacher must be true or false, got 'yes'"),
    ("levels", 0, "traversal network levels must be an integer >= 1, got 0"),
])
def test_new_parameters_are_validated(field, value, fragment):
    with pytest.raises(RankorderError) as e:
        tv.TraversalParams(3, 2, **{field: value})
    assert str(e.value) == fragment and "\n" not in str(e.value)
