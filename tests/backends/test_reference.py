"""Hand-computed cases for the NumPy reference (docs/semantics.md)."""

import math

import numpy as np
import pytest

from rankorder import backends
from rankorder.model import LIF, STDP, Network, Projection, Readout, SpikeInput, decide

REF = backends.get("numpy")


def raster(steps, n, spikes, trials=1):
    r = np.zeros((trials, steps, n), dtype=bool)
    for k, i in spikes:
        r[:, k, i] = True
    return r


def one_lif(du, dv, vth, w, bias=0.0, delay=1, refractory=0, **kw):
    return Network((LIF("n", 1, du=du, dv=dv, vth=vth, bias=bias, refractory=refractory, **kw),),
                   (SpikeInput("in", 1),), (Projection("p", "in", "n", "all_to_all", w, delay=delay),))


def spike_steps(result, pop="n", trial=0):
    s = result.spikes[pop]
    return s[s[:, 0] == trial, 1].tolist()


def test_lif_fires_at_analytic_steps():
    # one input spike at step 0 reaches u at step 1 (w = 1); u[k] = 0.5^(k-1), v[k] = 0.8 v[k-1] + u[k]:
    # v = 1, 1.3, 1.29, 1.157 ... so vth = 1.25 is crossed at step 2 only (after the reset v <= 0.25 + ...).
    net = one_lif(du=0.5, dv=0.2, vth=1.25, w=1.0)
    assert spike_steps(REF.compile(net).run(20, {"in": raster(20, 1, [(0, 0)])})) == [2]
    net = one_lif(du=0.5, dv=0.2, vth=1.295, w=1.0)  # 1.3 > 1.295 still, 1.29 not
    assert spike_steps(REF.compile(net).run(20, {"in": raster(20, 1, [(0, 0)])})) == [2]
    net = one_lif(du=0.5, dv=0.2, vth=1.3, w=1.0)    # strict: 1.3 is not > 1.3 (up to rounding: 1.3000000000000003)
    v2 = 1.0 * 0.8 + 0.5
    assert spike_steps(REF.compile(net).run(20, {"in": raster(20, 1, [(0, 0)])})) == ([2] if v2 > 1.3 else [])


def test_constant_drive_fires_periodically():
    # du = dv = 0 with a constant current 0.3 (bias): v = 0.3 k -> fires when v > 1 i.e. every 4 steps
    net = one_lif(du=0.0, dv=0.0, vth=1.0, w=0.0, bias=0.3)
    res = REF.compile(net).run(17, {})
    assert spike_steps(res) == [3, 7, 11, 15]


def test_delay_and_strict_threshold():
    net = one_lif(du=1.0, dv=1.0, vth=0.5, w=0.5, delay=3)   # v = u = 0.5 is not > 0.5
    assert spike_steps(REF.compile(net).run(10, {"in": raster(10, 1, [(2, 0)])})) == []
    net = one_lif(du=1.0, dv=1.0, vth=0.5, w=0.6, delay=3)
    assert spike_steps(REF.compile(net).run(10, {"in": raster(10, 1, [(2, 0)])})) == [5]


def test_refractoriness_holds_v():
    net = one_lif(du=0.0, dv=0.0, vth=1.0, w=0.0, bias=0.6, refractory=2)
    # v: 0.6, 1.2* (k=1), held k=2,3, then 0.6 (k=4), 1.2* (k=5) ...
    assert spike_steps(REF.compile(net).run(12, {})) == [1, 5, 9]


def test_periodic_reset_clears_u_and_v():
    # input at step 0 -> u = 1 from step 1 on (du = 0 keeps it); v = 1, 2, 3 > 2.5 at step 3, then again 3 later
    plain = one_lif(du=0.0, dv=0.0, vth=2.5, w=1.0)
    assert spike_steps(REF.compile(plain).run(12, {"in": raster(12, 1, [(0, 0)])})) == [3, 6, 9]
    # a reset at every step k with k % 5 == 3 zeroes u and v before step 3's update: no spike ever
    reset = one_lif(du=0.0, dv=0.0, vth=2.5, w=1.0, reset_interval=5, reset_offset=3)
    assert spike_steps(REF.compile(reset).run(12, {"in": raster(12, 1, [(0, 0)])})) == []
    # input after the reset step integrates again: spikes at 4 -> arrives 5; v = 1, 2, 3 at 7; reset at 8
    assert spike_steps(REF.compile(reset).run(20, {"in": raster(20, 1, [(4, 0)])})) == [7]


def test_bias_changes_between_runs():
    net = one_lif(du=0.0, dv=0.0, vth=1.0, w=0.0, bias=0.0)
    c = REF.compile(net)
    assert spike_steps(c.run(10, {})) == []
    assert spike_steps(c.run(10, {}, bias={"n": [0.6]})) == [1, 3, 5, 7, 9]
    assert spike_steps(c.run(10, {})) == []


def plastic_pair(stdp):
    return Network((LIF("post", 1, du=1.0, dv=1.0, vth=0.5),), (SpikeInput("pre", 1), SpikeInput("teach", 1)),
                   (Projection("w", "pre", "post", "all_to_all", 0.3, plasticity=stdp),
                    Projection("t", "teach", "post", "all_to_all", 1.0)))


STDP_P = STDP(A_plus=0.01, A_minus=0.012, tau_plus=0.020, tau_minus=0.010, w_min=0.0, w_max=1.0)


@pytest.mark.parametrize("pre, teach, expected", [
    # pre at 2, teacher at 5 -> post at 6: potentiation at lag 4
    ([(2, 0)], [(5, 0)], 0.3 + 0.01 * math.exp(-4 / 20)),
    # teacher at 1 -> post at 2, pre at 7: depression at lag 5
    ([(7, 0)], [(1, 0)], 0.3 - 0.012 * math.exp(-5 / 10)),
    # coincident: post at 4 and pre at 4 -> + A_plus - A_minus
    ([(4, 0)], [(3, 0)], 0.3 + 0.01 - 0.012),
    # no post spike: no change
    ([(4, 0)], [], 0.3),
])
def test_one_plastic_synapse(pre, teach, expected):
    net = plastic_pair(STDP_P)
    c = REF.compile(net)
    res = c.run(12, {"pre": raster(12, 1, pre), "teach": raster(12, 1, teach)}, learning=True)
    assert res.weights["w"][0, 0] == pytest.approx(expected, rel=1e-12)
    # learning off: frozen
    c.run(12, {"pre": raster(12, 1, pre), "teach": raster(12, 1, teach)}, learning=False)
    assert c.weights["w"][0, 0] == pytest.approx(expected, rel=1e-12)


def test_weights_clip_and_record_history():
    stdp = STDP(A_plus=0.5, A_minus=0.0, tau_plus=0.02, tau_minus=0.02, w_min=0.0, w_max=0.6)
    net = plastic_pair(stdp)
    res = REF.compile(net).run(12, {"pre": raster(12, 1, [(1, 0)]), "teach": raster(12, 1, [(2, 0), (5, 0)])},
                               learning=True, record_weights=True)
    hist = res.weight_history["w"][:, 0, 0]
    assert hist[2] == 0.3 and hist[3] == 0.6 and res.weights["w"][0, 0] == 0.6


def test_learning_needs_one_trial_and_batches_are_independent():
    net = plastic_pair(STDP_P)
    c = REF.compile(net)
    with pytest.raises(ValueError, match="one trial"):
        c.run(5, {"pre": raster(5, 1, [], trials=2)}, learning=True)
    pre = np.zeros((3, 10, 1), dtype=bool)
    pre[1, 2, 0] = True
    teach = np.zeros((3, 10, 1), dtype=bool)
    teach[2, 4, 0] = True
    res = c.run(10, {"pre": pre, "teach": teach})
    assert spike_steps(res, "post", 0) == [] and spike_steps(res, "post", 2) == [5]


def test_decision_rules():
    r = np.zeros((4, 6, 3), dtype=bool)
    r[0, 2, 1] = True
    r[0, 3, 0] = True               # first spike: class 1
    r[1, 1, 0] = r[1, 1, 2] = True  # tie: lowest index 0 (or -1)
    r[3, 4, 2] = r[3, 5, 2] = r[3, 0, 1] = True  # first: 1, most: 2
    first = Readout("a", rule="first_spike")
    assert decide(r, first).tolist() == [1, 0, -1, 1]
    assert decide(r, Readout("a", rule="first_spike", tie="none")).tolist() == [1, -1, -1, 1]
    assert decide(r, Readout("a", rule="most_spikes")).tolist() == [0, 0, -1, 2]


def test_result_counts_and_neo(tmp_path):
    net = one_lif(du=0.0, dv=0.0, vth=1.0, w=0.0, bias=0.3)
    res = REF.compile(net).run(17, {})
    assert res.counts("n").tolist() == [[4]]
    block = res.to_neo()
    trains = [st for st in block.segments[0].spiketrains if st.annotations["population"] == "n"]
    assert [round(float(t) * 1000) for t in trains[0].times.rescale("s")] == [3, 7, 11, 15]
    from rankorder.backends.neo_io import read_spikes

    res.write_nix(tmp_path / "r.nix")
    assert np.array_equal(read_spikes(tmp_path / "r.nix")["n"], res.spikes["n"])


def test_bad_runs():
    c = REF.compile(one_lif(du=1, dv=1, vth=0.5, w=1.0))
    with pytest.raises(ValueError, match="unknown inputs"):
        c.run(5, {"nope": raster(5, 1, [])})
    with pytest.raises(ValueError, match="bool raster"):
        c.run(5, {"in": np.zeros((1, 4, 1), dtype=bool)})
    with pytest.raises(ValueError, match="steps must be a positive integer"):
        c.run(0)
    with pytest.raises(ValueError, match="not plastic"):
        c.run(5, learning={"p": True})
    with pytest.raises(ValueError, match="unknown backend"):
        backends.get("nope")
