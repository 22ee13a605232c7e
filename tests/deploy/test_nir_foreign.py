"""A foreign NIR consumer (spyx 0.1.20 on CPU jax) runs graphs exported by rankorder, against the reference.

spyx's ``from_nir`` takes one chain from a node named ``input`` to one named ``output``; it has no Delay and
ignores ``v_leak`` and ``r``, and it resets by subtracting the threshold (twice: ``V - thr``, then
``beta V + I - thr``) where NIR and the reference reset to ``v_reset = 0``. Declared levels (docs/deploy.md):

- the trained traversal network's input chain (``contacts -> relay -> features``, the largest part of the
  traversal graph spyx can take: two inputs, branches, Delay nodes and biased detectors are beyond it):
  spikes exact on every test trial;
- one layer with fractional decays (du, dv in (0, 1)): every neuron's first spike exact (after it, spyx's
  reset differs from NIR's and the reference's).

The whole trained traversal inference graph (``export --nir-profile snntorch`` / ``spyx``: one recurrent layer,
rankorder.deploy.nir.profiles) runs on two foreign consumers, each held to its row in
rankorder.deploy.nir.declared: snntorch 1.0.0 (``import_from_nir``, in .venv-nir on CPU torch) exact; spyx
0.1.20 (``from_nir``) exact in the relays, latches and inputs, every detector's first spike and no reference
spike missing, decisions equal on 14 of 20 trials.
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
from rankorder.conformance.scenarios import trained_example  # noqa: E402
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


# --- the whole inference graph, per consumer row --------------------------------------------------------------

from rankorder import cli  # noqa: E402
from rankorder.conformance import foreign  # noqa: E402
from rankorder.deploy.nir import consumers, profiles  # noqa: E402
from rankorder.deploy.nir.declared import ROWS  # noqa: E402
from rankorder.errors import BackendUnavailable, RankorderError  # noqa: E402


@pytest.fixture(scope="module")
def inference():
    return foreign.traversal_inference()


def need(consumer: str) -> None:
    """Skip without the consumer's interpreter; under CI (which runs `make test`, building both) fail instead."""
    import os

    try:
        consumers.interpreter(consumer)
    except BackendUnavailable as e:
        (pytest.fail if os.environ.get("CI") else pytest.skip)(str(e))


@pytest.mark.parametrize("row", ROWS, ids=[r.id for r in ROWS])
def test_whole_traversal_graph_meets_its_declared_row(row, inference):
    need(row.consumer)
    net, steps, stim = inference
    cell = foreign.cell(row, inference)
    assert cell.grade == row.level, (cell.grade, cell.errors.get("claims"), cell.errors["spikes_by_population"])
    assert all(cell.errors["claims"].values()), cell.errors["claims"]
    # not vacuous: the graph is the whole network, every population fires, both classes are decided
    ref = REFERENCE.compile(net).run(steps, stim)
    # teach is held below threshold by its bias (-1) at inference: a consumer that dropped the bias would fire it
    assert {p.name for p in net.populations if not len(ref.spikes[p.name])} == {"teach"}
    assert set(ref.decisions().tolist()) == {0, 1}
    assert set(cell.errors["spikes_by_population"]) == {p.name for p in net.populations} | {i.name for i in net.inputs}


def test_the_spyx_row_departs_where_it_says(inference):
    """spyx's own reset shows in the detectors (extra spikes only) and the accumulators (the decision)."""
    row = next(r for r in ROWS if r.consumer == "spyx")
    need("spyx")
    err = foreign.cell(row, inference).errors
    by = err["spikes_by_population"]
    assert by["detect_0"][0] == by["detect_1"][0] == 0 and by["detect_0"][1] > 0 and by["detect_1"][1] > 0
    assert by["accumulator"] != [0, 0] and err["decisions_equal"] == [14, 20]


def test_profile_graph_feeds_both_importers_one_layer(inference):
    net = inference[0]
    g = profiles.to_graph(net, "snntorch")
    assert set(g.nodes) == {"input", "input_weights", profiles.LAYER, "output"}
    sub = g.nodes[profiles.LAYER]
    lif = sub.nodes["lif"]
    assert not any(isinstance(n, nir.Delay) for n in sub.nodes.values())
    # snntorch's own conditions: v_leak 0, r = tau_mem / 1e-4, one threshold per node once divided by w_in dt/tau_syn
    assert np.all(lif.v_leak == 0) and np.allclose(lif.r, lif.tau_mem / profiles.SNNTORCH_DT)
    assert np.unique(lif.v_threshold / (lif.w_in * (profiles.SNNTORCH_DT / lif.tau_syn))).tolist() == [1.0]
    assert profiles.to_graph(net, "spyx").nodes[profiles.LAYER].nodes["lif"].tau_syn[0] == pytest.approx(net.dt)


@pytest.mark.parametrize("pop, why", [
    (LIF("a", 2, du=1.0, dv=0.5, vth=1.0, reset_interval=5), "scheduled reset"),
    (LIF("a", 2, du=1.0, dv=0.5, vth=1.0, refractory=2), "refractory"),
    (LIF("a", 2, du=0.5, dv=0.5, vth=1.0, bias=0.1), "du = 0.5"),
])
def test_profile_refuses_what_one_layer_cannot_say(pop, why):
    net = Network((pop,), (SpikeInput("in", 2),), (Projection("p", "in", "a", "one_to_one", 0.6),))
    with pytest.raises(RankorderError, match=why):
        profiles.to_graph(net, "snntorch")


def cli_error(args, capsys) -> str:
    with pytest.raises(SystemExit) as e:
        cli.main(args)
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert e.value.code == 2 and len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def test_cli_profile_export_and_its_refusals(tmp_path, capsys):
    net = Network((LIF("a", 2, du=1.0, dv=0.5, vth=1.0),), (SpikeInput("in", 2),),
                  (Projection("p", "in", "a", "one_to_one", 0.6, delay=3),))
    src = tmp_path / "net.json"
    from rankorder.model import fileformat

    fileformat.save(net, src)
    with pytest.raises(SystemExit) as e:
        cli.main(["export", "--target", "nir", str(src), "--out", str(tmp_path / "o"), "--nir-profile", "snntorch"])
    assert e.value.code in (0, None)
    import json

    summary = json.loads((tmp_path / "o" / "nir.json").read_text())
    assert summary["profile"] == "snntorch" and summary["layout"]["delay:in:2"] == {"first": 6, "size": 2}
    capsys.readouterr()
    assert "--nir-profile must be one of" in cli_error(
        ["export", "--target", "nir", str(src), "--out", str(tmp_path / "b"), "--nir-profile", "lava"], capsys)
    assert "--nir-profile is for --target nir" in cli_error(
        ["export", "--target", "loihi2", str(src), "--out", str(tmp_path / "c"), "--nir-profile", "spyx"], capsys)
    assert "one recurrent layer; import a graph exported without a profile" in cli_error(
        ["import", "nir", str(tmp_path / "o" / "network.nir"), "--out", str(tmp_path / "back.json")], capsys)
    assert not (tmp_path / "b").exists() and not (tmp_path / "back.json").exists()


def _tampered(ref, pop: str, drop: bool):
    """``ref`` with one spike of ``pop`` removed (drop) or one added where it has none."""
    import dataclasses

    s = ref.spikes[pop]
    if drop:
        s = s[1:]
    else:
        r = ref.raster(pop)
        t, k, i = np.argwhere(~r)[-1]  # the last trial's last step: after every first spike
        s = np.concatenate([s, [[t, k, i]]])
        s = s[np.lexsort((s[:, 2], s[:, 1], s[:, 0]))]
    return dataclasses.replace(ref, spikes={**ref.spikes, pop: s})


@pytest.mark.parametrize("pop, drop", [("hold", True), ("hold", False), ("detect_0", True), ("contacts", False)])
def test_a_row_fails_when_one_of_its_claims_fails(inference, pop, drop):
    """The spyx row's claims on the reference's own spikes, one spike moved: a relay, a latch or an input
    spike missing or extra, a detector spike missing: fail (an extra detector spike is declared)."""
    net, steps, stim = inference
    row = next(r for r in ROWS if r.consumer == "spyx")
    ref = REFERENCE.compile(net).run(steps, stim)
    assert foreign.grade(row, ref, ref)[0] == "exact"
    assert foreign.grade(row, ref, _tampered(ref, pop, drop))[0] == "fail"


def test_a_row_fails_on_other_decisions(inference):
    import dataclasses

    net, steps, stim = inference
    spyx = next(r for r in ROWS if r.consumer == "spyx")
    ref = REFERENCE.compile(net).run(steps, stim)
    extra = _tampered(ref, "detect_1", drop=False)  # an extra detector spike: declared, so within
    assert foreign.grade(spyx, ref, extra)[0] == "fail"  # ... but then its decisions are all equal: 20, not 14
    assert foreign.grade(dataclasses.replace(spyx, decisions=(20, 20)), ref, extra)[0] == "within"


def test_profile_refuses_a_layer_too_large_for_memory_before_making_it():
    from rankorder import budget
    from rankorder.traversal import traversal_network

    budget.set_limit("1M")
    try:
        with pytest.raises(RankorderError, match="recurrent layer's dense 424 x 424 weights needs"):
            profiles.to_graph(traversal_network(3, 2), "spyx")
    finally:
        budget.set_limit(None)
