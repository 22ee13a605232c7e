"""The reference's setting ``threads``: a batched run split into blocks of trials on 1, 2 or 3 threads gives the
literal loop's Result (tests/backends/literal.py) bit for bit, on both engines; the setting is declared and
checked."""

import json
import os
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from rankorder.backends.numpy import BACKEND, CompiledNumpy, c_loop, kernel, parallel_trials
from rankorder.backends.numpy.declared import DECLARATION, cores
from rankorder.conformance import scenarios
from rankorder.errors import RankorderError
from tests.backends.literal import CompiledNumpy as Literal
from tests.backends.test_numpy_reference import assert_identical, random_network, traversal_runs

THREADS = (1, 2, 3)


def engines():
    return ("c", "numpy") if kernel.load() is not None else ("numpy",)


@pytest.fixture(autouse=True)
def numpy_loop_forks_small_batches_too(monkeypatch):
    """The NumPy loop forks only for large batches (parallel_trials.FORK_WORK); these small ones must take that path too."""
    monkeypatch.setattr(parallel_trials, "FORK_WORK", 0)


def assert_threads_agree(net, runs, weights=None):
    """Every run gives the literal loop's Result (spikes, weights, history), on both engines and threads 1, 2, 3."""
    literal = Literal(net)
    compiled = [BACKEND.compile(net, engine=e, threads=t) for e in engines() for t in THREADS]
    for c in [literal] + compiled:
        if weights:
            c.set_weights(weights)
    for r in runs:
        want = literal.run(**r)
        for c in compiled:
            got = c.run(**r)
            assert_identical(want, got)
            assert got.settings == {} and got.backend == "numpy"


def trained_weights(net, runs):
    """The weights after the scenario's own learning runs (one trial each), or None."""
    learning = [r for r in runs if r.get("learning")]
    if not learning:
        return None
    c = BACKEND.compile(net, threads=1)
    for r in learning:
        c.run(**r)
    return c.weights


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("plastic", [False, True])
def test_conformance_random_networks(seed, plastic):
    net, runs = scenarios.random_network(seed, plastic)
    rng = np.random.default_rng(100 + seed)
    steps = 50
    batch = {i.name: rng.random((7, steps, i.size)) < 0.2 for i in net.inputs}
    assert_threads_agree(net, [dict(steps=steps, stimulus=batch),
                               dict(steps=steps, stimulus=batch, record_weights=True)],
                         trained_weights(net, runs))


@pytest.mark.parametrize("seed", [3, 11, 27])
def test_random_networks_with_refractory_reset_sparse_masks_and_per_trial_bias(seed):
    net, rng = random_network(seed)
    steps = 60
    learn = {i.name: rng.random((1, steps, i.size)) < 0.3 for i in net.inputs}
    test = {i.name: rng.random((5, steps, i.size)) < 0.3 for i in net.inputs}
    first = net.populations[0]
    assert_threads_agree(net, [dict(steps=steps, stimulus=learn, learning=True),  # one trial: one thread
                               dict(steps=steps, stimulus=test),
                               dict(steps=steps, stimulus=test, bias={first.name: rng.uniform(-0.02, 0.08,
                                                                                              (5, first.size))})])


def test_learning_run_then_batch_on_the_traversal_network():
    net, runs = traversal_runs(4, seed=4, train=3, test=4)
    assert_threads_agree(net, runs)
    result = BACKEND.compile(net, threads=1)
    for r in runs:
        got = result.run(**r)
    assert got.trials == 12 and (got.decisions() >= 0).all()


def test_a_batch_runs_in_blocks_and_a_learning_run_in_one(monkeypatch):
    net, runs = scenarios.stdp_pairs()
    calls = []
    real, record = CompiledNumpy._simulate_block, c_loop.record
    # a block is one call of the NumPy loop, or one of the C loop's kernel (c_loop.record): its trials are noted
    monkeypatch.setattr(CompiledNumpy, "_simulate_block",
                        lambda self, *a: (self.engine == "numpy" and calls.append(a[2])) or real(self, *a))
    monkeypatch.setattr(c_loop, "record", lambda compiled, *a: calls.append(a[2]) or record(compiled, *a))
    steps = runs[0]["steps"]
    batch = {"pre": np.zeros((7, steps, 3), dtype=bool), "teach": np.zeros((7, steps, 2), dtype=bool)}
    for engine, threads, blocks, fork_work in [("c", 3, [1] * 5 + [2], 0), ("c", 1, [1, 2, 2, 2], 0), ("numpy", 1, [7], 0),
                                               ("numpy", 3, [2, 2, 3], 0), ("numpy", 3, [7], 7 * steps * 2 + 1)]:
        monkeypatch.setattr(parallel_trials, "FORK_WORK", fork_work)  # the last: one neuron-step short of forking
        if engine not in engines():
            continue
        compiled = BACKEND.compile(net, engine=engine, threads=threads)
        calls.clear()
        compiled.run(**runs[0])
        assert calls == [1] and runs[0]["learning"]
        calls.clear()
        compiled.run(steps, batch)
        if engine == "numpy" and threads > 1:  # blocks after the first ran in child processes
            assert calls == blocks[:1]
        else:
            assert sorted(calls) == blocks, (engine, threads)


def test_blocks_cover_every_trial_once_in_order():
    for trials in (2, 3, 7, 400):
        for n in (1, 2, 3, 4, 6, 32):
            spans = parallel_trials.blocks(trials, n)
            assert spans[0][0] == 0 and spans[-1][1] == trials
            assert all(a[1] == b[0] for a, b in zip(spans, spans[1:]))
            assert all(hi > lo for lo, hi in spans)
            assert len(spans) == min(trials, n)
            assert max(hi - lo for lo, hi in spans) - min(hi - lo for lo, hi in spans) <= 1


def test_one_and_two_threads_run_the_same_blocks_and_more_threads_two_each():
    assert parallel_trials.c_blocks(1) == parallel_trials.c_blocks(2) == parallel_trials.MIN_BLOCKS == 4
    assert [parallel_trials.c_blocks(t) for t in (3, 8)] == [6, 16]


def test_threads_setting_is_declared_with_the_cores_as_default_and_checked():
    assert DECLARATION.setting("threads").default == cores() == len(os.sched_getaffinity(0))
    net = scenarios.single_lif()[0]
    assert BACKEND.compile(net).threads == cores()
    assert BACKEND.compile(net, threads="2").threads == 2
    with pytest.raises(RankorderError, match=r"^backend 'numpy': threads must be an integer >= 1, got 0$"):
        BACKEND.compile(net, threads=0)
    with pytest.raises(RankorderError, match=r"^backend 'numpy': threads must be an integer, got 'two'$"):
        BACKEND.compile(net, threads="two")
    with pytest.raises(RankorderError, match=r"threads must be an integer, got 1.5"):
        BACKEND.compile(net, threads=1.5)


def test_backends_json_lists_threads():
    p = subprocess.run([sys.executable, "-m", "rankorder", "backends", "--json"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    numpy_row = next(r for r in json.loads(p.stdout) if r["name"] == "numpy")
    threads = next(s for s in numpy_row["settings"] if s["name"] == "threads")
    assert threads["type"] == "int" and threads["default"] == cores() and "thread" in threads["help"]


def test_reference_batch_benchmark_records_both_thread_counts(tmp_path):
    """benchmarks/reference_batch.py runs and records what it claims (no timing is asserted)."""
    root = Path(__file__).resolve().parents[2]
    env = dict(os.environ, RANKORDER_BENCH_RESULTS=str(tmp_path))
    p = subprocess.run([sys.executable, str(root / "benchmarks" / "reference_batch.py"), "--only", "traversals_400",
                        "--repeats", "1"], capture_output=True, text=True, env=env, cwd=root, timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    w = json.loads((tmp_path / "reference_batch.json").read_text())["workloads"]["traversals_400"]
    assert w["test_trials"] == 400 and w["identical_decisions"] and w["identical_spikes"] and w["decided"] > 0
    assert w["speedup"] == w["threads_1"]["best_wall_s"] / w["threads_2"]["best_wall_s"]
    assert w["first_test_run_s"] == w["threads_1"]["runs"][0]["wall_s"] and w["blocks"]["threads_2"] == 4
    assert len(w["load_average_before"]) == len(w["load_average_after"]) == 3
    for parts in w["cpu_ms_per_part"].values():  # CPU per part: the kernel's share of the whole, the rest outside
        whole, outside = parts["whole run (process CPU of compiled.run)"], parts["outside the kernel"]
        kernel_ms = parts["kernel's step loop (ro_run)"] + parts["kernel's scatter of records (ro_scatter)"]
        assert 0 < kernel_ms < whole and abs(whole - kernel_ms - outside) < 0.01
        blocks, set_up = (next(v for k, v in parts.items() if k.startswith(name)) for name in ("blocks ", "blocks'"))
        assert 0 < set_up and parts["kernel's step loop (ro_run)"] + set_up < blocks


def test_a_failing_worker_process_is_reported_and_none_is_left(monkeypatch):
    if not hasattr(os, "fork"):
        pytest.skip("no fork here: the NumPy loop runs one block")
    net, runs = scenarios.stdp_pairs()
    steps = runs[0]["steps"]
    batch = {"pre": np.ones((4, steps, 3), dtype=bool), "teach": np.zeros((4, steps, 2), dtype=bool)}
    compiled = BACKEND.compile(net, engine="numpy", threads=2)
    real = CompiledNumpy._simulate_block

    def fail_in_second_block(self, steps, rasters, trials, *rest):
        if os.getpid() != parent:
            raise ValueError("block failed")
        return real(self, steps, rasters, trials, *rest)

    parent = os.getpid()
    monkeypatch.setattr(CompiledNumpy, "_simulate_block", fail_in_second_block)
    with pytest.raises(RuntimeError, match="a block of trials failed in its worker process: ValueError: block failed"):
        compiled.run(steps, batch)
    with pytest.raises(ChildProcessError):
        os.waitpid(-1, os.WNOHANG)


def _run_within(seconds, fn):
    """``fn()``'s exception or None, asserting it returned within ``seconds`` (a thread left waiting at the
    blocks' barrier would hang the run)."""
    out = {}

    def go():
        try:
            fn()
        except BaseException as e:  # noqa: BLE001 - handed to the test
            out["error"] = e

    t = threading.Thread(target=go, daemon=True)
    t.start()
    t.join(seconds)
    assert not t.is_alive(), "the run did not return: a thread is left waiting"
    return out.get("error")


@pytest.mark.parametrize("where", ["pool thread", "calling thread", "spike arrays"])
def test_a_failure_on_either_thread_or_between_the_phases_is_raised_and_the_next_run_is_right(monkeypatch, where):
    """The C loop's two phases on two threads (blocks, then their spikes, across a barrier): a failure in a
    block on the pool's thread, on the calling thread, or in laying out the spike arrays between the phases is
    raised where the run was called, no thread is left waiting, and the next run is the literal loop's."""
    if "c" not in engines():
        pytest.skip("the C loop is not available here")
    net, runs = scenarios.stdp_pairs()
    steps = runs[0]["steps"]
    rng = np.random.default_rng(5)
    batch = {"pre": rng.random((8, steps, 3)) < 0.3, "teach": rng.random((8, steps, 2)) < 0.1}
    compiled = BACKEND.compile(net, engine="c", threads=2)
    real_record, real_arrays = c_loop.record, c_loop.SpikeArrays
    took, caller = {"pool": threading.Event(), "caller": threading.Event()}, {}

    def record(compiled, *a):  # each thread takes a block, and waits until the other has taken one too
        me, other = ("caller", "pool") if threading.current_thread() is caller["thread"] else ("pool", "caller")
        took[me].set()
        assert took[other].wait(30)
        if where == me.replace("caller", "calling") + " thread":
            raise ValueError("block failed")
        return real_record(compiled, *a)

    def arrays(*a):
        raise ValueError("block failed")

    def run():  # called from a thread of its own, so that a run left waiting fails the test instead of hanging
        caller["thread"] = threading.current_thread()
        compiled.run(steps, batch)

    monkeypatch.setattr(c_loop, "record", record)
    if where == "spike arrays":
        monkeypatch.setattr(c_loop, "SpikeArrays", arrays)
    error = _run_within(20, run)
    assert isinstance(error, ValueError) and str(error) == "block failed", error
    monkeypatch.setattr(c_loop, "record", real_record)
    monkeypatch.setattr(c_loop, "SpikeArrays", real_arrays)
    assert_identical(Literal(net).run(steps, batch), compiled.run(steps, batch))


def test_weights_set_between_runs_are_the_ones_the_next_run_uses():
    """set_weights replaces a plastic projection's array: the C loop's weight pointers must follow it."""
    net, runs = traversal_runs(4, seed=6, train=2, test=2)
    literal, compiled = Literal(net), [BACKEND.compile(net, engine=e, threads=t) for e in engines() for t in (1, 2)]
    rng = np.random.default_rng(6)
    for c in [literal] + compiled:
        c.run(**runs[-1])  # a first run: the pointers of the weights at compile time
    weights = {k: rng.uniform(0.0, 1.0, w.shape) for k, w in literal.weights.items()}
    for c in [literal] + compiled:
        c.set_weights(weights)
    want = literal.run(**runs[-1])
    for c in compiled:
        assert_identical(want, c.run(**runs[-1]))
