"""Each grading rule of rankorder.conformance.grading, held by a case that fails when the rule is weakened.

The results graded here are the reference's own, edited by hand: a spike added, removed or moved, a weight
nudged by a known number of mantissa steps.
"""

import dataclasses

import numpy as np
import pytest

from rankorder.backends.numpy import BACKEND
from rankorder.conformance import grading, scenarios
from rankorder.conformance.matrix import run_all
from rankorder.fixed_point import quantise
from rankorder.model import LIF, STDP, Network, Projection, SpikeInput


def _ref(scenario):
    net, runs = scenarios.ALL[scenario]()
    return net, run_all(BACKEND, {}, net, runs)


def _with(result, pop, add=(), drop=()):
    """``result`` with spikes (trial, step, neuron) of ``pop`` added and dropped."""
    have = set(map(tuple, result.spikes[pop].tolist()))
    assert not have & set(add) and set(drop) <= have  # the edit changes the set as it says
    rows = sorted((have | set(add)) - set(drop))
    spikes = dict(result.spikes, **{pop: np.array(rows, dtype=np.int64).reshape(-1, 3)})
    return dataclasses.replace(result, spikes=spikes)


def _free(result, pop, trial):
    """A (trial, step, neuron) of ``pop`` at which ``result`` has no spike."""
    have = set(map(tuple, result.spikes[pop].tolist()))
    return next((trial, k, i) for k in range(result.steps) for i in range(result.network.size(pop))
                if (trial, k, i) not in have)


def test_an_extra_spike_is_not_exact():
    _, ref = _ref("delays_and_inhibition")
    extra = _free(ref[0], "b", 1)
    err = grading.measure(ref, [_with(ref[0], "b", add=[extra])])
    assert (err["spikes_extra"], err["spikes_missing"], err["spikes_differ"]) == (1, 0, 1)
    assert err["spikes_by_population"]["b"] == [0, 1]
    assert grading.grade(err, {}) == "fail"


def test_a_missing_spike_is_not_exact():
    _, ref = _ref("delays_and_inhibition")
    gone = tuple(ref[0].spikes["a"][-1])
    err = grading.measure(ref, [_with(ref[0], "a", drop=[gone])])
    assert (err["spikes_extra"], err["spikes_missing"], err["spikes_differ"]) == (0, 1, 1)
    assert err["spikes_by_population"]["a"] == [1, 0]
    assert grading.grade(err, {}) == "fail"


def test_a_spike_moved_to_another_trial_is_one_missing_and_one_extra_and_changes_two_counts():
    _, ref = _ref("delays_and_inhibition")
    have = set(map(tuple, ref[0].spikes["b"].tolist()))
    (t, k, i), other = next(((t, k, i), (u, k, i)) for t, k, i in sorted(have) for u in range(ref[0].trials)
                            if (u, k, i) not in have)
    got = _with(_with(ref[0], "b", drop=[(t, k, i)]), "b", add=[other])
    err = grading.measure(ref, [got])
    assert (err["spikes_missing"], err["spikes_extra"]) == (1, 1)
    assert err["count"] == 1  # per trial: neuron i has one spike fewer in trial t and one more in the other
    assert grading.grade(err, {}) == "fail"


def test_a_spike_moved_to_another_population_counts_in_both():
    _, ref = _ref("delays_and_inhibition")  # populations a and b, two neurons each
    have_b = set(map(tuple, ref[0].spikes["b"].tolist()))
    t, k, i = next(tuple(map(int, s)) for s in ref[0].spikes["a"] if tuple(s) not in have_b)
    got = _with(_with(ref[0], "a", drop=[(t, k, i)]), "b", add=[(t, k, i)])
    err = grading.measure(ref, [got])
    assert err["spikes_by_population"]["a"] == [1, 0] and err["spikes_by_population"]["b"] == [0, 1]
    assert err["spikes_differ"] == 2


def test_results_must_record_the_same_populations():
    _, ref = _ref("single_lif")
    fewer = dataclasses.replace(ref[0], spikes={k: v for k, v in ref[0].spikes.items() if k != "n"})
    with pytest.raises(ValueError, match="different populations"):
        grading.measure(ref, [fewer])


def test_spikes_that_differ_need_a_spike_tolerance():
    _, ref = _ref("delays_and_inhibition")
    err = grading.measure(ref, [_with(ref[0], "b", add=[_free(ref[0], "b", 0)])])
    assert grading.grade(err, {"first_step": 10, "weight": 1.0}) == "fail"
    assert grading.grade(err, {"count": 1}) == "within"
    assert grading.grade(err, {"spikes_differ": 1}) == "within"
    assert grading.grade(err, {"spikes_differ": 0}) == "fail"


@pytest.mark.parametrize("name", ["count", "first_step", "spikes_differ"])
def test_a_spike_tolerance_is_an_inclusive_bound(name):
    _, ref = _ref("delays_and_inhibition")
    late = []  # every spike of b one step later (those that leave the run dropped)
    for r in ref:
        s = r.spikes["b"] + [0, 1, 0]
        late.append(dataclasses.replace(r, spikes=dict(r.spikes, b=s[s[:, 1] < r.steps])))
    err = grading.measure(ref, late)
    assert err["first_step"] == 1 and err["count"] >= 0 and err["spikes_differ"] > 0
    loose = {"count": 100, "first_step": 100, "spikes_differ": 10 ** 6}
    assert grading.grade(err, dict(loose, **{name: err[name]})) == "within"
    if err[name] > 0:
        assert grading.grade(err, dict(loose, **{name: err[name] - 1})) == "fail"


def test_first_step_per_population_defaults_to_exact():
    _, ref = _ref("delays_and_inhibition")
    late = []
    for r in ref:
        s = r.spikes["b"] + [0, 1, 0]
        late.append(dataclasses.replace(r, spikes=dict(r.spikes, b=s[s[:, 1] < r.steps])))
    err = grading.measure(ref, late)
    assert err["first_step_by_population"]["b"] == 1 and err["first_step_by_population"]["a"] == 0
    assert grading.grade(err, {"count": 5, "first_step": {"a": 0, "b": 1}}) == "within"
    assert grading.grade(err, {"count": 5, "first_step": {"a": 1, "b": 0}}) == "fail"
    assert grading.grade(err, {"count": 5, "first_step": {"a": 1}}) == "fail"  # b not named: 0


def _chain(n):
    """in -> p1 -> p2 -> ... -> pn, and a loop pn -> p1."""
    pops = tuple(LIF(f"p{i}", 1, du=1.0, dv=1.0, vth=0.5) for i in range(1, n + 1))
    projs = [Projection("x0", "in", "p1", "all_to_all", 1.0)]
    projs += [Projection(f"x{i}", f"p{i}", f"p{i + 1}", "all_to_all", 1.0) for i in range(1, n)]
    return Network(pops, (SpikeInput("in", 1),), tuple(projs))


def test_widen_first_step_widens_by_exactly_the_declared_lag_per_layer():
    net = _chain(3)
    assert grading.depths(net) == {"p1": 1, "p2": 2, "p3": 3}
    assert grading.widen_first_step({"count": 1, "first_step": 2}, net, 1) == {"count": 1,
                                                                      "first_step": {"p1": 2, "p2": 3, "p3": 4}}
    assert grading.widen_first_step({"first_step": 0}, net, 3)["first_step"] == {"p1": 0, "p2": 3, "p3": 6}
    assert grading.widen_first_step({"first_step": 1}, net, 0) == {"first_step": 1}


def test_a_second_layer_one_step_later_than_its_lag_fails():
    net, ref = _ref("two_layers")  # a fed by the input, b by a: depths 1 and 2
    for shift, grade in ((1, "within"), (2, "fail")):
        late = []
        for r in ref:
            s = r.spikes["b"] + [0, shift, 0]
            late.append(dataclasses.replace(r, spikes=dict(r.spikes, b=s[s[:, 1] < r.steps])))
        err = grading.measure(ref, late)
        assert err["first_step_by_population"] == {"a": 0, "b": shift, "in": 0}
        tol = grading.widen_first_step({"count": 5, "first_step": 0}, net, 1)
        assert grading.grade(err, tol) == grade, (shift, tol, err)


# weights ----------------------------------------------------------------------------------------------------

def _stdp_ref():
    net, runs = scenarios.stdp_pairs()
    runs = [dict(r, record_weights=True) for r in runs]
    return net, run_all(BACKEND, {}, net, runs)


def _nudged(results, steps):
    """Every result's final weights moved by ``steps`` (an array over the synapses) mantissa steps."""
    gain = quantise(results[0].network).projs["w"].gain
    return [dataclasses.replace(r, weights={"w": r.weights["w"] + np.asarray(steps) / gain}) for r in results]


def test_weights_differ_needs_a_spread_tolerance_and_exact_needs_equal_weights():
    _, ref = _stdp_ref()
    err = grading.measure(ref, _nudged(ref, 1e-6))
    assert not err["weights_equal"] and err["spikes_differ"] == 0
    assert grading.grade(err, {}) == "fail"
    assert grading.grade(err, {"count": 1}) == "fail"
    assert grading.grade(err, {"weight_mean": 1e-3}) == "within"
    assert grading.grade(err, {"weight": 1e-3}) == "within"


@pytest.mark.parametrize("name", ["weight", "weight_mean"])
def test_a_weight_tolerance_is_an_inclusive_bound(name):
    _, ref = _stdp_ref()
    err = grading.measure(ref, _nudged(ref, [[1], [-3], [2]]))
    assert err[name] > 0
    assert grading.grade(err, {name: err[name]}) == "within"
    assert grading.grade(err, {name: err[name] * 0.99}) == "fail"


@pytest.mark.parametrize("steps, bias", [(1.0, 1.0), (-1.0, -1.0), ([[1, 1], [1, -1], [-1, -1]], 0.0),
                                         ([[2, 1], [1, 0], [0, 0]], 4 / 6)])
def test_the_mean_signed_weight_difference_is_in_mantissa_steps_and_bounded_both_ways(steps, bias):
    _, ref = _stdp_ref()
    err = grading.measure(ref, _nudged(ref, np.broadcast_to(steps, (3, 2))))
    assert err["weight_bias_steps"] == pytest.approx(bias, abs=1e-9)
    tol = {"weight_mean": 1.0, "weight_bias_steps": 0.5}
    assert grading.grade(err, tol) == ("within" if abs(bias) <= 0.5 else "fail")
    assert grading.grade(err, dict(tol, weight_bias_steps=abs(bias))) == "within"


def test_a_mean_signed_difference_that_cannot_be_measured_fails_its_bound():
    # a trace time constant of 300 steps: outside Loihi 2's 8-bit trace decay, so no fixed-point form
    stdp = STDP(A_plus=0.1, A_minus=0.1, tau_plus=0.3, tau_minus=0.004, w_min=0.0, w_max=0.5)
    net = Network((LIF("post", 1, du=1.0, dv=1.0, vth=0.1),), (SpikeInput("pre", 1),),
                  (Projection("w", "pre", "post", "all_to_all", 0.2, plasticity=stdp),))
    run = dict(steps=5, stimulus={"pre": np.ones((1, 5, 1), bool)}, learning=True)
    ref = run_all(BACKEND, {}, net, [run])
    got = [dataclasses.replace(ref[0], weights={"w": ref[0].weights["w"] + 0.01})]
    err = grading.measure(ref, got)
    assert err["weight_bias_steps"] is None
    assert grading.grade(err, {"weight_mean": 1.0}) == "within"
    assert grading.grade(err, {"weight_mean": 1.0, "weight_bias_steps": 100.0}) == "fail"


def test_a_weight_history_that_departs_within_a_run_is_seen():
    _, ref = _stdp_ref()
    assert ref[0].weight_history is not None
    hist = {"w": ref[0].weight_history["w"].copy()}
    hist["w"][10] += 0.05
    got = [dataclasses.replace(ref[0], weight_history=hist)] + ref[1:]
    err = grading.measure(ref, got)
    assert not err["weights_equal"] and err["weight"] == pytest.approx(0.05 / 0.5)
    assert grading.grade(err, {}) == "fail"
    assert grading.grade(err, {"weight": 0.1001}) == "within"
    assert grading.grade(err, {"weight": 0.0999}) == "fail"
