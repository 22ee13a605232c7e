"""SpiNNaker bundle: translated data, the SpiNNaker 2 estimate and its limits, sPyNNaker's virtual-board mapping."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from rankorder.deploy import spinnaker
from rankorder.deploy.spinnaker.packing import spinnaker1_cores, spinnaker2_estimate
from rankorder.errors import RankorderError
from rankorder.model import LIF, Network, Projection, SpikeInput
from rankorder.commands.export import spinnaker_examples
from rankorder.synthetic import NOISY_TRIALS
from rankorder.traversal import traversal_network


def test_bundle_data_translates_every_synapse(tmp_path):
    net = traversal_network(3, 2)
    spinnaker.write_bundle(net, tmp_path, spinnaker_examples(net))
    data = json.loads((tmp_path / "data" / "network.json").read_text())
    by_name = {p["name"]: p for p in data["projections"]}
    for pr in net.projections:
        conns = np.asarray(by_name[pr.name]["connections"])
        assert len(conns) == pr.n_synapses
        assert np.allclose(conns[:, 3], pr.delay * net.dt * 1e3)
        assert np.all(np.sign(conns[:, 2]) == (1 if pr.sign == "excitatory" else -1))
    assert data["resets"] == []  # the traversal network keeps no clock: nothing is reset on a schedule
    stim = json.loads((tmp_path / "data" / "stimulus.json").read_text())
    assert len(stim["trials"]) == 2 + 2 * NOISY_TRIALS and stim["steps"] > 0
    assert len(stim["reference_decisions"]) == len(stim["trials"])
    compile((tmp_path / "run_spinnaker.py").read_text(), "run_spinnaker.py", "exec")


def test_spinnaker2_splits_a_large_population_and_refuses_an_unsplittable_neuron():
    big = Network((LIF("p", 600, du=1.0, dv=1.0, vth=0.5),), (SpikeInput("in", 10),),
                  (Projection("w", "in", "p", "all_to_all", 0.1),))
    est = spinnaker2_estimate(big)
    row = est["populations"][0]
    assert row["pes"] == 3 and row["split"] and est["total"]["split"] == ["p"]  # 250 neurons per PE
    wide = Network((LIF("q", 1, du=1.0, dv=1.0, vth=0.5),), (SpikeInput("in", 30000),),
                   (Projection("w", "in", "q", "all_to_all", 0.1),))
    with pytest.raises(RankorderError, match="population 'q' has 30000 incoming synapses"):
        spinnaker2_estimate(wide)


def test_spinnaker1_cores_are_256_neurons_a_core_rounded_up():
    net = Network((LIF("a", 256, du=1.0, dv=1.0, vth=0.5), LIF("b", 257, du=1.0, dv=1.0, vth=0.5),
                   LIF("c", 1, du=1.0, dv=1.0, vth=0.5)), (SpikeInput("in", 1),),
                  (Projection("w", "in", "a", "all_to_all", 0.1),))
    assert spinnaker1_cores(net) == {"a": 1, "b": 2, "c": 1}


def test_virtual_board_mapping(tmp_path):
    pytest.importorskip("spynnaker")
    net = traversal_network(3, 2, levels=4)
    summary = json.loads(spinnaker.export(net, tmp_path, examples=spinnaker_examples(net)).read_text())
    vb = summary["spinnaker1_virtual_board"]
    placed = {name for name, v in vb["vertices"].items() if v["cores"]}
    assert {p.name for p in net.populations} | {i.name for i in net.inputs} <= placed
    assert vb["routing_entries_total"] > 0 and vb["sdram_bytes_total"] > 0
    assert vb["vertices"]["detect_0"]["size"] == 12
    assert "## SpiNNaker 1" in (tmp_path / "mapping.md").read_text()
    assert (tmp_path / "reports" / "run_1" / "placement_by_vertex_using_graph.rpt").exists()


SHIFTS = """import json, sys
sys.path.insert(0, sys.argv[1])
import pyNN.spiNNaker as sim
import run_spinnaker as r
net = json.load(open(sys.argv[1] + "/data/network.json"))
sim.setup(timestep=net["dt_ms"], min_delay=net["dt_ms"])
pops = r.build(sim, net, json.load(open(sys.argv[1] + "/data/stimulus.json"))["trials"][0])
sim.run(5)
json.dump({p["name"]: [int(x) for x in pops[p["name"]]._vertex.get_ring_buffer_shifts()] for p in net["populations"]},
          open(sys.argv[2], "w"))
sim.end()
"""


def test_weight_resolution_is_spynnakers_own(tmp_path):
    """The ring-buffer shifts sPyNNaker itself chooses when it maps the bundle (virtual board) give the weight
    resolution the export reports, receptor by receptor."""
    pytest.importorskip("spynnaker")
    net = traversal_network(3, 2, levels=4)
    checked = spinnaker.write_bundle(net, tmp_path / "S", spinnaker_examples(net))
    home = tmp_path / "home"
    home.mkdir()
    (home / ".spynnaker.cfg").write_text(spinnaker.CONFIG.replace("mode = Debug", "mode = Production"))
    p = subprocess.run([sys.executable, "-c", SHIFTS, str(tmp_path / "S"), str(tmp_path / "shifts.json")],
                       cwd=tmp_path, env={**os.environ, "HOME": str(home)}, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    shifts = json.loads((tmp_path / "shifts.json").read_text())
    ours = {k: int(np.log2(res)) + 15 for k, res in checked["weight_resolution_nA_at_most"].items()}
    theirs = {f"{name}/{receptor}": s[i] for name, s in shifts.items()
              for i, receptor in enumerate(("excitatory", "inhibitory")) if f"{name}/{receptor}" in ours}
    assert ours == theirs and len(ours) > 10


def _net_with(weight=0.1, delay=1):
    return Network((LIF("p", 4, du=1.0, dv=1.0, vth=0.5),), (SpikeInput("in", 2),),
                   (Projection("w", "in", "p", "all_to_all", weight, delay=delay),))


@pytest.mark.parametrize("kw, message", [
    ({"weight": 1e9}, r"projection 'w' weight .* nA \(synapse 0 -> 0\) is outside sPyNNaker's 16-bit weight range"),
    ({"delay": 200}, r"projection 'w' delay 200 steps is outside sPyNNaker's 1\.\.144 whole steps"),
])
def test_export_refuses_numbers_outside_spynnaker_ranges(tmp_path, kw, message):
    with pytest.raises(RankorderError, match=message):
        spinnaker.export(_net_with(**kw), tmp_path, map_board=False)
    assert not (tmp_path / "data" / "network.json").exists()  # nothing half-written


def test_export_refuses_a_parameter_outside_s1615(tmp_path):
    net = Network((LIF("p", 4, du=1.0, dv=1e-6, vth=1.0),), (SpikeInput("in", 2),),
                  (Projection("w", "in", "p", "all_to_all", 0.1),))
    with pytest.raises(RankorderError, match=r"population 'p' tau_m = 999999 is outside sPyNNaker's s16\.15"):
        spinnaker.export(net, tmp_path, map_board=False)


def test_a_threshold_beyond_s1615_is_exported_on_a_voltage_scale():
    """vth = 1e6 (model units = mV at s = 1) fits once cm and every voltage are scaled: s = 16, v_thresh 62500."""
    net = Network((LIF("p", 4, du=1.0, dv=1.0, vth=1e6),), (SpikeInput("in", 2),),
                  (Projection("w", "in", "p", "all_to_all", 0.1),))
    p = spinnaker.network_data(net)["populations"][0]
    assert p["v_scale"] == 16.0 and p["params"]["cm"] == 16.0 and p["params"]["v_thresh"] == 1e6 / 16


def test_cli_refuses_a_huge_weight_in_one_line(tmp_path):
    from rankorder.model import save

    save(_net_with(weight=1e5), tmp_path / "net.json")  # a valid network file; beyond sPyNNaker's 16 bits
    p = subprocess.run([sys.executable, "-m", "rankorder", "export", "--target", "spinnaker", str(tmp_path / "net.json"),
                        "--out", str(tmp_path / "S")], capture_output=True, text=True)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rankorder: error: spinnaker export: projection 'w' weight 100000 = ")


def test_bundle_script_refuses_an_edited_weight(tmp_path):
    spinnaker.write_bundle(_net_with(), tmp_path)
    f = tmp_path / "data" / "network.json"
    data = json.loads(f.read_text())
    data["projections"][0]["connections"][0][2] = 1e9
    f.write_text(json.dumps(data))
    p = subprocess.run([sys.executable, str(tmp_path / "run_spinnaker.py"), "--simulator", "nest"],
                       capture_output=True, text=True)
    assert p.returncode == 2 and p.stderr.strip().splitlines() == [
        "run_spinnaker: error: data/network.json: projections[0].connections[0][2] (weight nA) = 1000000000.0: must "
        "be a finite number in (-65536, 65536)"]


def test_one_step_pulses_end_on_time(tmp_path):
    """An integrator (du = 1, dv = 0) sums its weights as the reference does, not 1 / (1 - exp(-2)) times them."""
    pytest.importorskip("pyNN.nest")
    net = Network((LIF("p", 2, du=1.0, dv=0.0, vth=1.0),), (SpikeInput("in", 1, ((0.005, 0.009),)),),
                  (Projection("w", "in", "p", "all_to_all", np.array([[0.45, 0.55]])),))
    spinnaker.write_bundle(net, tmp_path)
    data = json.loads((tmp_path / "data" / "network.json").read_text())
    by_name = {p["name"]: p for p in data["projections"]}
    tail = by_name["w" + spinnaker.TAIL]
    assert tail["receptor"] == "inhibitory" and tail["tail_of"] == "w"
    w, t = np.asarray(by_name["w"]["connections"]), np.asarray(tail["connections"])
    assert np.allclose(t[:, 2], -np.exp(-2.0) * w[:, 2]) and np.allclose(t[:, 3], w[:, 3] + 1.0)  # tau_syn = dt/2
    p = subprocess.run([sys.executable, str(tmp_path / "run_spinnaker.py"), "--simulator", "nest"],
                       capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    got = json.loads((tmp_path / "results-nest.json").read_text())["trials"][0]["spikes"]["p"]
    # 2 x 0.45 = 0.9 stays below 1 (it crossed it with the synapse's memory); 2 x 0.55 = 1.1 fires once
    assert [len(s) for s in got] == [0, 1]


def test_a_traversal_network_needs_its_example_trials_and_their_shapes_are_checked(tmp_path):
    net = traversal_network(3, 2, levels=4)
    with pytest.raises(RankorderError, match=r"a traversal network needs example trials, examples=\(stimulus, "):
        spinnaker.write_bundle(net, tmp_path / "A")
    stim, steps, labels = spinnaker_examples(net)
    with pytest.raises(RankorderError, match=rf"example stimulus 'contacts' has shape \({len(labels)}, {steps - 1}, "
                                             rf"\d+\), the network needs \({len(labels)} trials, {steps} steps"):
        spinnaker.write_bundle(net, tmp_path / "B", ({**stim, "contacts": stim["contacts"][:, 1:]}, steps, labels))
    with pytest.raises(RankorderError, match="example stimulus 'nose' is not an input of the network"):
        spinnaker.write_bundle(net, tmp_path / "C", ({**stim, "nose": stim["contacts"]}, steps, labels))
    assert not any((tmp_path / d).exists() for d in "ABC")
