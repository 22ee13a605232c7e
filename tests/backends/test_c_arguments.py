"""The C loop's per-block arguments: what the kernel writes sits on cache lines of its own, and every argument
a block passes points where the layout says."""

import numpy as np
import pytest

from rankorder.backends.numpy import BACKEND, kernel
from rankorder.backends.numpy.c_arguments import CACHE_LINE, Block, Static, cache_line_layout
from rankorder.backends.base import prepare_run
from tests.backends.test_numpy_reference import traversal_runs

pytestmark = pytest.mark.skipif(kernel.load() is None, reason="the C loop is not available here")


def test_each_array_of_a_layout_starts_on_a_cache_line_of_its_own():
    layout, total = cache_line_layout({"a": ((3,), np.uint8), "b": ((9,), np.float64), "c": ((1,), np.int64)})
    assert [layout[k][0] for k in "abc"] == [0, 64, 192] and total == 256  # b: 72 bytes take two lines


def _blocks(trials=(3, 5)):
    net, runs = traversal_runs(4, seed=2, train=1, test=3)
    compiled = BACKEND.compile(net, engine="c", threads=1)
    static = Static(net, compiled._projs)
    steps, rasters, n, learn, biases = prepare_run(net, runs[-1]["steps"], runs[-1]["stimulus"], False, None)
    out = [Block(static, compiled._c_work, compiled._projs, learn, t, net.populations, net.inputs,
                 {k: r[:t] for k, r in rasters.items()}, {k: b[:t] for k, b in biases.items()}) for t in trials]
    return static, out


def test_two_blocks_never_write_to_one_cache_line():
    static, blocks = _blocks()
    written = ("stable", "rest", "fired", "x_live", "y_live", "clean", "tmp", "n_out", "pending")
    lines = []
    for b in blocks:
        for name in written + ("counts",):
            at = b.args[name] if name != "pending" else int(np.frombuffer(
                b.buf, np.uint64, 1, b.args["pending"] - kernel.addr(b.buf))[0])
            assert at % CACHE_LINE == 0, name
        first, last = b.args["stable"], b.args["counts"] + b.counts.nbytes - 1
        lines.append(set(range(first // CACHE_LINE, last // CACHE_LINE + 1)))
    assert not lines[0] & lines[1]


def test_a_block_s_pointers_are_where_its_layout_puts_them():
    static, (block, _) = _blocks()
    state = kernel.addr(block.state)
    table = np.frombuffer(block.buf, np.uintp, len(static.state_table), block.args["u"] - kernel.addr(block.buf))
    assert list(table) == list(state + 3 * static.state_table)  # 3 trials
    assert block.args["v"] - block.args["u"] == 8 * len(static.state_off[:-1])
    assert kernel.addr(block.counts) == block.args["counts"] and block.counts.shape == (static.n_pops + static.n_in, 3)
    assert block.n_out[0] == 0 and block.counts.sum() == 0
