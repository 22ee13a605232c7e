"""A foreign NIR consumer (spyx 0.1.20 on CPU jax) runs graphs exported by rankorder, against the reference.

spyx's ``from_nir`` takes one chain from a node named ``input`` to one named ``output``; it has no Delay and
ignores ``v_leak`` and ``r``, and it resets by subtracting the threshold (twice: ``V - thr``, then
``beta V + I - thr``) where NIR and the reference reset to ``v_reset = 0``. Declared levels (docs/deploy.md):

- the trained traversal network's input chain (``contacts -> relay -> features``, the largest part of the
  traversal graph spyx can take: two inputs, branches, Delay nodes and biased detectors are beyond it):
  spikes exact on every test trial;
- one layer with fractional decays (du, dv in (0, 1)): every neuron's first spike exact (after it, spyx's
  reset differs from NIR's and the reference's).
"""

import importlib.util
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

nir = pytest.importorskip("nir")
if importlib.util.find_spec("spyx") is None or importlib.util.find_spec("jax") is None:
    pytest.skip("spyx on jax (the test extra) is not installed", allow_module_level=True)

from rankorder.backends.numpy import BACKEND as REFERENCE  # noqa: E402
from rankorder.deploy import nir as dnir  # noqa: E402
from rankorder.experiments.network import trained_example  # noqa: E402
from rankorder.model import LIF, Network, Projection, SpikeInput  # noqa: E402
from rankorder.traversal import test_stimulus as make_test_stimulus  # noqa: E402


#: spyx runs in a child interpreter: jax is multithreaded, and a process that has imported it must not fork
#: (Lava's runtime forks its workers in the same pytest worker)
SPYX_CHILD = """
import copy, sys
import jax.numpy as jnp, nir, numpy as np
import spyx.nir as spyx_nir
graph, data = nir.read(sys.argv[1]), np.load(sys.argv[2])
x = jnp.asarray(data["raster"], dtype=jnp.float32)
snn, params = spyx_nir.from_nir(copy.deepcopy(graph), x, float(data["dt"]))  # transposes weights in place
spikes, _ = snn.apply(params, x)
np.save(sys.argv[3], np.asarray(spikes) > 0)
"""


def run_spyx(graph, raster: np.ndarray, dt: float) -> np.ndarray:
    """spyx's spikes of the chain's last population, (trials, steps, n), for input spikes (trials, steps, n_in)."""
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        nir.write(d / "g.nir", graph)
        np.savez(d / "in.npz", raster=raster, dt=dt)
        p = subprocess.run([sys.executable, "-c", SPYX_CHILD, str(d / "g.nir"), str(d / "in.npz"), str(d / "out.npy")],
                           capture_output=True, text=True, timeout=300)
        assert p.returncode == 0, p.stderr[-2000:]
        return np.load(d / "out.npy")


def chain(graph, first_input: str, nodes: list[str]):
    """The sub-graph input -> nodes... -> output, with the consumer's names for its ends."""
    sub = {"input": graph.nodes[first_input], **{n: graph.nodes[n] for n in nodes}}
    last = graph.nodes[nodes[-1]]
    sub["output"] = nir.Output(output_type={"output": np.array([np.asarray(last.v_threshold).size])})
    path = ["input", *nodes, "output"]
    return nir.NIRGraph(nodes=sub, edges=list(zip(path[:-1], path[1:])))


@pytest.fixture(scope="module")
def trained():
    net, test_x, _ = trained_example(train=10, test=10, seed=4)
    return net, test_x


def test_traversal_input_chain_is_exact(trained, tmp_path):
    net, test_x = trained
    graph = nir.read(dnir.export(net, tmp_path))  # the file as written, read by NIR itself
    stim, steps = make_test_stimulus(net, test_x)
    ref = REFERENCE.compile(net).run(steps, stim).raster("features")
    got = run_spyx(chain(graph, "input_contacts", ["relay", "features"]), stim["contacts"], net.dt)
    assert ref.sum() >= 3 * len(test_x)  # every feature fires in every contact: not vacuous
    np.testing.assert_array_equal(got, ref)


def first_spikes(raster: np.ndarray) -> np.ndarray:
    """(trials, neurons): each neuron's first spike step, -1 if none."""
    fired = raster.any(axis=1)
    return np.where(fired, raster.argmax(axis=1), -1)


@pytest.mark.parametrize("du, dv", [(0.5, 0.2), (0.3, 0.1), (0.0, 1.0), (1.0, 0.25), (0.05, 0.5)])
def test_fractional_decays_give_the_reference_first_spikes(du, dv):
    """Before its first spike a neuron's state is the encoding alone (tau_syn, w_in, tau_mem, r): exact."""
    rng = np.random.default_rng(7)
    net = Network((LIF("a", 6, du=du, dv=dv, vth=1.0),), (SpikeInput("in", 4),),
                  (Projection("p1", "in", "a", "all_to_all", rng.uniform(0.05, 0.5, (4, 6))),))
    raster = rng.random((16, 150, 4)) < 0.1
    ref = REFERENCE.compile(net).run(150, {"in": raster}).raster("a")
    got = run_spyx(chain(dnir.to_graph(net), "input", ["p1", "a"]), raster, net.dt)
    first = first_spikes(ref)
    assert (first >= 0).mean() > 0.5 and len(np.unique(first)) > 10  # most neurons fire, at many different steps
    np.testing.assert_array_equal(first_spikes(got), first)
