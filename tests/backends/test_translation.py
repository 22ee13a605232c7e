"""PyNN's translation table run both ways: a model's LIF and STDP to IF_curr_exp / SpikePairRule and back
give the model's values again (as PyNN's own standard models translate their parameters both ways)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rankorder.backends.pynn import translation as tr
from rankorder.model import LIF, STDP

DECAY = st.one_of(st.sampled_from([0.0, 1.0]), st.floats(1e-3, 0.999))


@settings(max_examples=60, deadline=None)
@given(du=DECAY, dv=DECAY, vth=st.floats(0.1, 5.0), bias=st.floats(-1.0, 1.0), refractory=st.integers(0, 5),
       dt_ms=st.sampled_from([1.0, 0.1]), profile=st.sampled_from(sorted(tr.PROFILES)),
       v_scale=st.sampled_from([1.0, 2.0, 8.0, 1024.0]))
def test_lif_round_trip(du, dv, vth, bias, refractory, dt_ms, profile, v_scale):
    pop = LIF("p", 3, du=du, dv=dv, vth=vth, bias=bias, refractory=refractory)
    c = tr.cell(pop, dt_ms, profile, v_scale)
    params = c.params(np.full(3, bias))
    assert params["cm"] == tr.CM * v_scale and params["v_thresh"] == vth / v_scale  # the voltage scale's row
    back = tr.model_params({k: (v[0] if np.ndim(v) else v) for k, v in params.items()}, dt_ms, profile)
    assert back["du"] == pytest.approx(du, rel=1e-9, abs=1e-12)
    assert back["dv"] == pytest.approx(dv, rel=1e-9, abs=1e-12)
    assert back["vth"] == vth and back["refractory"] == refractory
    assert back["bias"] == pytest.approx(bias, rel=1e-9, abs=1e-12)


@settings(max_examples=40, deadline=None)
@given(a_plus=st.floats(1e-4, 0.5), a_minus=st.floats(1e-4, 0.5), tau_plus=st.floats(1e-3, 0.05),
       tau_minus=st.floats(1e-3, 0.05), w_max=st.floats(0.1, 3.0), w_scale=st.floats(0.01, 100.0))
def test_stdp_round_trip(a_plus, a_minus, tau_plus, tau_minus, w_max, w_scale):
    stdp = STDP(A_plus=a_plus, A_minus=a_minus, tau_plus=tau_plus, tau_minus=tau_minus, w_min=0.0, w_max=w_max)
    back = tr.stdp_model(tr.stdp_params(stdp, w_scale), w_scale)
    for name in tr.STDP_FIELDS:
        assert back[name] == pytest.approx(getattr(stdp, name), rel=1e-12, abs=1e-15), name


def test_weights_round_trip_and_the_table_names_every_pynn_parameter_it_sets():
    c = tr.cell(LIF("p", 1, du=0.3, dv=0.1, vth=1.0), 1.0)
    w = np.array([0.0, 0.25, 1.7])
    np.testing.assert_allclose(tr.model_weight(tr.pynn_weight(w, c), c), w, rtol=1e-15)
    set_by_table = {e.pynn for e in tr.TABLE if e.model in tr.LIF_FIELDS}
    assert set_by_table <= set(c.params(np.zeros(1)))  # every LIF row lands on a real IF_curr_exp parameter
    assert tr.ROW["du"].to_pynn(1.0, tr.Scale(1.0)) == tr.PROFILES["simulator"]["fast_syn"]  # d = 1: the fast one


def test_equal_decays_translate():
    """du = dv gives tau_m = tau_syn, where iaf_psc_exp's propagator takes its limit (it used to divide by 0)."""
    c = tr.cell(LIF("p", 1, du=0.5, dv=0.5, vth=1.0), 1.0)
    assert c.tau_m == c.tau_syn and c.w_scale == 1.0 / (math.exp(-1.0 / c.tau_m))


def test_equal_decays_are_refused_on_pynn_brian2_only():
    from rankorder.backends.pynn.capabilities import refusal
    from rankorder.model import Network, Projection, SpikeInput

    net = Network((LIF("n", 1, du=0.5, dv=0.5, vth=1.0),), (SpikeInput("in", 1),),
                  (Projection("p", "in", "n", "all_to_all", 0.6),))
    assert "divides by tau_m - tau_syn" in refusal(net, "brian2") and refusal(net, "nest") is None
