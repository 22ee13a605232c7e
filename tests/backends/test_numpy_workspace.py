"""The C loop's workspace: buffers reused from run to run change no result and are bounded."""

import numpy as np
import pytest

from rankorder.backends.numpy import BACKEND, kernel, workspace
from rankorder.backends.numpy.workspace import Workspace
from tests.backends.test_numpy_reference import assert_identical, traversal_runs

pytestmark = pytest.mark.skipif(kernel.load() is None, reason="the C loop is not available here")


def test_take_fills_reuses_the_smallest_fit_and_end_run_keeps_what_the_run_took():
    w = Workspace()
    a = w.take((3, 4), np.float64)
    assert a.shape == (3, 4) and a.dtype == np.float64
    big, small = w.take(1000, np.uint8), w.take(200, np.uint8)
    w.give(a, big, small)
    b = w.take((5,), np.int64)  # 40 bytes: the 96-byte buffer of `a` is the smallest that fits
    assert np.shares_memory(a, b) and b.shape == (5,) and b.dtype == np.int64
    c = w.take(150, np.uint8)
    assert np.shares_memory(c, small)
    w.give(b, c)
    w.end_run()  # this "run" took 96 + 1000 + 200 bytes new and 96 + 200 again: all three buffers are kept
    assert w.kept_bytes == 1296
    w.take(10, np.uint8)  # the next one takes only the 96-byte buffer: the two larger ones are freed
    w.end_run()
    assert w.kept_bytes == 0


def test_reused_buffers_give_a_fresh_network_s_results_and_leave_earlier_results_alone(monkeypatch):
    net, runs = traversal_runs(4, seed=3, train=2, test=3)
    learning, batch = runs[:-1], runs[-1]
    small = dict(steps=batch["steps"], stimulus={k: v[:2] for k, v in batch["stimulus"].items()})

    def fresh(run):
        c = BACKEND.compile(net, threads=2)
        for r in learning:
            c.run(**r)
        return c.run(**run)

    kept = BACKEND.compile(net, threads=2)
    for r in learning:
        kept.run(**r)
    first = kept.run(**batch)
    copy = {k: v.copy() for k, v in first.spikes.items()}
    new = []
    real = workspace._new
    monkeypatch.setattr(workspace, "_new", lambda n: new.append(n) or real(n))
    for run in (small, batch, batch):  # after the small batch only its buffers are kept: the next takes more
        want = fresh(run)
        new.clear()
        assert_identical(want, kept.run(**run))
    assert not new  # the last batch found every buffer it needed kept
    assert all(np.array_equal(copy[k], first.spikes[k]) for k in copy)  # results are never workspace memory
    assert 0 < kept._c_work.kept_bytes


def test_a_lent_array_comes_back_only_when_it_and_every_view_of_it_are_freed():
    w = Workspace()
    a = w.lend((4, 3), np.int64)
    a[:] = 7
    at = a.__array_interface__["data"][0]
    view = a[1:]
    del a
    assert w.kept_bytes == 0  # the view still holds it
    b = w.take((4, 3), np.int64)
    assert not np.shares_memory(b, view) and np.all(view == 7)
    del view
    assert w.kept_bytes == 96
    assert w.take((2, 3), np.int64).__array_interface__["data"][0] == at  # the lent buffer is reused
