"""Brian2 cpp_standalone as one process: the synapses built once, the weights kept between runs and chunks."""

import numpy as np
import pytest

from rankorder import backends
from rankorder.backends.numpy import BACKEND as REFERENCE
from rankorder.conformance import scenarios
from tests.conformance.compare import assert_exact

brian2 = pytest.importorskip("brian2")
B2 = backends.get("brian2")


def _recording(monkeypatch):
    """Every execution's run-time arguments, in order, as (binary, args)."""
    from rankorder.backends.brian2.standalone import Binary

    calls, run = [], Binary.run

    def spy(self, args, results):
        calls.append((self, list(args)))
        return run(self, args, results)

    monkeypatch.setattr(Binary, "run", spy)
    return calls


def _sends_weights(args) -> bool:
    return any(a.split("=")[0].endswith(".w") for a in args)


def test_weights_stay_in_the_process_and_changes_reach_it(monkeypatch):
    """Learning runs one after the other: the weights each starts from are the last run's, kept by the one
    process and not sent again; weights set between runs, and a run recording the weight history (a second
    binary), are sent where the process does not hold them. Every run gives the reference's spikes and weights."""
    net, runs = scenarios.stdp_pairs()
    learn = dict(runs[0], record_weights=False)
    ref, got = REFERENCE.compile(net), B2.compile(net, target="cpp_standalone", chunk_steps=16)
    calls = _recording(monkeypatch)
    w0 = got.weights["w"]
    a, b = [ref.run(**learn) for _ in range(3)], [got.run(**learn) for _ in range(3)]
    for k, (x, y) in enumerate(zip(a, b)):
        assert_exact(x, y, f"learning run {k}")
    assert not np.allclose(a[1].weights["w"], a[0].weights["w"])  # each run starts where the last one ended
    assert len(calls) == 9 and len({id(bn) for bn, _ in calls}) == 1  # 3 chunks per run, one binary
    assert _sends_weights(calls[0][1]) and not any(_sends_weights(args) for _, args in calls[1:])
    process = got._bins[False]._process
    for w in (w0, np.full_like(w0, 0.4)):  # back to the start, then weights the process never held
        ref.set_weights({"w": w})
        got.set_weights({"w": w})
        assert_exact(ref.run(**learn), got.run(**learn), "after set_weights")
        assert _sends_weights(calls[-3][1]) and not _sends_weights(calls[-1][1])
    assert got._bins[False]._process is process  # the same process all along
    assert_exact(ref.run(**runs[0]), got.run(**runs[0]), "recording the history")
    assert calls[-1][0] is got._bins[True] and _sends_weights(calls[-3][1])
    assert_exact(ref.run(**learn), got.run(**learn), "back on the first binary")
    assert calls[-1][0] is got._bins[False] and _sends_weights(calls[-3][1])


def test_a_failed_execution_ends_the_process_and_the_next_run_starts_another():
    net, runs = scenarios.stdp_pairs()
    learn = dict(runs[0], record_weights=False)
    got = B2.compile(net, target="cpp_standalone", chunk_steps=16)  # the first test's binary
    first = got.run(**learn)
    bn = got._bins[False]
    proc = bn._process.proc
    with pytest.raises(RuntimeError, match="standalone binary failed"):
        bn.run(["neurons.bias=/nonexistent/bias.dat"], bn.project / "failed")
    assert proc.poll() is not None and bn._process is None and bn.holds is None
    ref = REFERENCE.compile(net)
    ref.run(**learn)
    assert_exact(ref.run(**learn), got.run(**learn), "on a new process, the weights sent again")
    assert not np.array_equal(first.weights["w"], got.weights["w"])


@pytest.mark.slow
def test_traversal_training_gives_the_reference_weights():
    """scale.py's workload at 8 x 2 (two training traversals per class, teacher bias on): each learning run's
    spikes and weights, and the test's, are the reference's."""
    from rankorder.synthetic import add_noise
    from rankorder.traversal import plastic, train_and_test, traversal_network

    rng = np.random.default_rng(0)
    net = traversal_network(8, 2)
    base = rng.random((2, 3, 8))
    train_x = add_noise(np.repeat(base, 2, axis=0), 0.05, "feature", rng)
    train_y = np.repeat(np.arange(2), 2)
    test_x = add_noise(base, 0.05, "feature", rng)
    out = {}
    for name, backend, settings in (("ref", REFERENCE, {}), ("b2", B2, {"target": "cpp_standalone"})):
        training = []
        compiled = backend.compile(net, **settings)
        test = train_and_test(compiled, train_x, train_y, test_x, training)
        out[name] = training + [test]
    for k, (r, g) in enumerate(zip(out["ref"], out["b2"])):
        assert_exact(r, g, f"run {k}")
    for c in range(2):  # each class learned in its run, and its weights were kept through the other's
        learned = out["ref"][c].weights[plastic(c)]
        assert not np.allclose(learned, net.projection(plastic(c)).weights)
        np.testing.assert_array_equal(out["b2"][-1].weights[plastic(c)], learned)
