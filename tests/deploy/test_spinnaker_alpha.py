"""sPyNNaker's alpha = I tau_m / cm in s16.15: the export's current bound, its refusals, and the voltage scale that
makes a bundle fit (checked on NEST: the scaled bundle fires exactly the unscaled one's spikes)."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from rankorder.deploy import spinnaker
from rankorder.deploy.spinnaker import limits
from rankorder.deploy.spinnaker.alpha_bound import alpha_bounds
from rankorder.errors import RankorderError
from rankorder.model import LIF, Network, Projection, SpikeInput
from rankorder.traversal import traversal_network


def _integrator(weight=20.0, size=2):
    """An integrator (dv = 0: tau_m = 1100 dt) fed by 3 inputs: the bound is 3 x w x 0.5 x 1100 mV at s = 1."""
    times = ((0.003, 0.011, 0.020), (0.005, 0.014), (0.008, 0.016, 0.030))
    w = np.full((3, size), weight) * np.linspace(1.0, 1.3, size)
    return Network((LIF("acc", size, du=1.0, dv=0.0, vth=50.0),), (SpikeInput("in", 3, times),),
                   (Projection("w", "in", "acc", "all_to_all", w),))


def test_the_bound_is_summed_weight_times_tau_syn_over_dt_plus_i_offset():
    net = Network((LIF("p", 2, du=0.5, dv=0.01, vth=1.0, bias=0.02),), (SpikeInput("in", 3),),
                  (Projection("w", "in", "p", "all_to_all", np.array([[0.2, 0.1], [0.3, 0.1], [0.4, 0.1]])),))
    data = spinnaker.network_data(net)
    q = data["populations"][0]["params"]
    exc = {b["receptor"]: b for b in alpha_bounds(data)}["excitatory"]
    w = np.asarray(data["projections"][0]["connections"])  # no .tail: du = 0.5 keeps its memory
    summed = w[w[:, 1] == 0, 2].sum()
    current = summed * q["tau_syn_E"] / data["dt_ms"] + q["i_offset"][0]
    assert exc["neuron"] == 0 and exc["summed_w_nA"] == pytest.approx(summed)
    assert exc["current_nA"] == pytest.approx(current, abs=1e-3)  # 2^-14 / (1 - decay) nA of rounding on top
    assert exc["alpha_mV"] == pytest.approx(current * q["tau_m"] / q["cm"], rel=1e-4)


def test_an_unscaled_traversal_bundle_is_refused_by_population_and_value():
    data = spinnaker.network_data(traversal_network(3, 2), scale_voltages=False)
    with pytest.raises(RankorderError, match=r"population 'detect_0' excitatory current [\d.]+ nA .* x tau_m/cm "
                                             r"4095\.5 gives alpha = \d{6} mV .*outside sPyNNaker's s16\.15"):
        limits.check_spynnaker_ranges(data)


def test_the_traversal_bundle_fits_on_its_voltage_scales():
    net = traversal_network(3, 2)
    data = spinnaker.network_data(net)
    scale = {p["name"]: p["v_scale"] for p in data["populations"]}
    assert scale["detect_0"] == scale["detect_1"] > 1 and scale["accumulator"] > 1 and scale["features"] == 1
    top = limits.SPYNNAKER_RANGES["max_abs_parameter"]
    need = {}
    for b in limits.check_alpha(data):  # passes: no refusal
        need[b["population"]] = max(need.get(b["population"], 0.0), abs(b["alpha_mV"]), abs(b["alpha_minus_v_mV"]))
    for name, w in need.items():  # within range, and on the least power of two: half the scale would not fit
        assert w < top and (scale[name] == 1 or 2 * w >= top), name
    for p, pop in zip(data["populations"], net.populations):  # V / v_thresh unchanged: thresholds scaled by 1 / s
        assert p["params"]["v_thresh"] * p["params"]["cm"] == pytest.approx(pop.vth)


def test_a_current_no_scale_can_fit_is_refused_at_the_cli_in_one_line(tmp_path):
    from rankorder.model import save

    # du = 0: tau_syn = 1000 dt, so a step's weight can pile up 1000 times: 3 x 14 x ~2.5 nA x 1000 > 65536
    net = Network((LIF("p", 1, du=0.0, dv=1.0, vth=1.0),), (SpikeInput("in", 3),),
                  (Projection("w", "in", "p", "all_to_all", 14.0),))
    with pytest.raises(RankorderError, match=r"population 'p' excitatory current can reach \d{5,} nA \(summed \|w\| "
                                             r"[\d.]+ nA x tau_syn/dt 1000, i_offset 0 nA\), outside"):
        spinnaker.export(net, tmp_path / "A", map_board=False)
    assert not (tmp_path / "A" / "data" / "network.json").exists()
    save(net, tmp_path / "net.json")
    p = subprocess.run([sys.executable, "-m", "rankorder", "export", "--target", "spinnaker", str(tmp_path / "net.json"),
                        "--out", str(tmp_path / "S")], capture_output=True, text=True)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and "Traceback" not in p.stderr and len(lines) == 1
    assert lines[0].startswith("rankorder: error: spinnaker export: population 'p' excitatory current can reach ")
    assert not (tmp_path / "S").exists()


def test_bundle_script_refuses_an_edited_capacitance(tmp_path):
    spinnaker.write_bundle(_integrator(), tmp_path)
    f = tmp_path / "data" / "network.json"
    data = json.loads(f.read_text())
    assert data["populations"][0]["v_scale"] > 1
    data["populations"][0]["params"]["cm"] = 1.0  # back to s = 1: alpha overflows again
    f.write_text(json.dumps(data))
    p = subprocess.run([sys.executable, str(tmp_path / spinnaker.SCRIPT), "--simulator", "nest"],
                       capture_output=True, text=True)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1, p.stderr[-2000:]
    assert lines[0].startswith("run_spinnaker: error: data/network.json: population 'acc' neuron 0 excitatory: "
                               "current up to ")
    assert "x tau_m/cm 1100 gives alpha = " in lines[0] and "outside s16.15's range (|x| < 65536.0)" in lines[0]


RUN = """import json, sys
sys.path.insert(0, sys.argv[1])
import pyNN.nest as sim
import run_spinnaker as r
stim = json.load(open(sys.argv[1] + "/data/stimulus.json"))
out = {}
for name in sys.argv[3:]:
    net = json.load(open(name))
    out[name] = [r.run_trial(sim, "nest", net, stim, t, False)["spikes"] for t in stim["trials"]]
json.dump(out, open(sys.argv[2], "w"))
"""


def test_scaled_bundle_fires_the_unscaled_ones_spikes_on_nest(tmp_path):
    """The script's own build and run on pyNN.nest (in-process, past its range checks, which refuse the unscaled
    data): s a power of two scales every term of V by exactly 1 / s, so the spikes are the same to the step."""
    pytest.importorskip("pyNN.nest")
    net = _integrator()
    spinnaker.write_bundle(net, tmp_path)
    scaled = json.loads((tmp_path / "data" / "network.json").read_text())
    plain = spinnaker.network_data(net, scale_voltages=False)
    assert scaled["populations"][0]["v_scale"] == 2.0 and plain["populations"][0]["v_scale"] == 1.0
    with pytest.raises(RankorderError, match="population 'acc' excitatory"):
        limits.check_spynnaker_ranges(plain)
    (tmp_path / "plain.json").write_text(json.dumps(plain))
    p = subprocess.run([sys.executable, "-c", RUN, str(tmp_path), str(tmp_path / "out.json"),
                        str(tmp_path / "data" / "network.json"), str(tmp_path / "plain.json")],
                       capture_output=True, text=True, timeout=300, env={**os.environ, "PYNEST_QUIET": "1"})
    assert p.returncode == 0, p.stderr[-2000:]
    got = list(json.loads((tmp_path / "out.json").read_text()).values())
    assert got[0] == got[1]
    assert [len(s) for s in got[0][0]["acc"]] == [2, 4]  # not vacuous: both integrators fire
