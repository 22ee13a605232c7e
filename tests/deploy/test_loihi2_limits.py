"""Loihi 2 limits as one table: each check of ``limits.check`` fires on a case of its own, overrides reach the
estimate and every check, fan-in is charged the estimate's bits per synapse, and the bundle's loader says each
format field with the table's range and words."""

import json
import shutil

import numpy as np
import pytest

from rankorder.deploy.loihi2 import export, limits
from rankorder.commands.export import loihi2_training
from rankorder.errors import RankorderError
from rankorder.fixed_point import formats, quantise
from rankorder.model import LIF, Network, Projection, SpikeInput
from rankorder.traversal import traversal_network
from tests.deploy.test_loihi2_check import _pop, _proj, manifest, refused_by_both, write


def _one(n_in, connector="all_to_all", delay=1, size=1, **kw):
    if connector == "explicit":
        pre = np.arange(n_in)
        kw["synapses"] = (pre, np.zeros(n_in, dtype=np.int64))
    return Network((LIF("hub", size, du=1.0, dv=1.0, vth=1.0),), (SpikeInput("in", n_in),),
                   (Projection("p", "in", "hub", connector, 1e-4, delay=delay, **kw),))


def test_fan_in_is_charged_the_estimates_bits_per_synapse():
    """40,000 synapses onto one neuron: 8 bits each fit a 131,072 B core; explicit and delayed, 30 bits each
    (8 weight + 6 delay + 16 index) need 150,000 B, and are refused."""
    net = _one(40_000, "explicit", delay=2)
    r = limits.resources(net)["populations"]["hub"]
    assert limits.synapse_bits(net.projections[0]) == 30
    assert (r["max_fan_in"], r["max_fan_in_bytes"], r["synaptic_memory_bytes"]) == (40_000, 150_000, 150_000)
    with pytest.raises(RankorderError, match=r"population 'hub': fan-in 40000 of one neuron needs 150000 B of "
                                             r"synaptic memory on its core, more than Loihi 2's "
                                             r"synaptic_memory_per_core_bytes = 131072"):
        limits.check(net)
    assert limits.check(_one(40_000))["populations"]["hub"]["max_fan_in_bytes"] == 40_000
    assert limits.check(_one(131_072))["populations"]["hub"]["max_fan_in_bytes"] == 131_072  # the bound is inclusive
    with pytest.raises(RankorderError, match="fan-in 131073"):
        limits.check(_one(131_073))


@pytest.mark.parametrize("delay, ok", [(63, True), (64, True), (65, False)])
def test_the_delay_limit_is_inclusive_and_lavas(delay, ok):
    """DelayDense holds delays 0..63 (6 bit), a projection delay d being delays d - 1: 64 steps at most. The bound
    is inclusive: ``delay > max_delay_steps`` in ``limits.check`` turned ``>=`` refuses 64 and fails here, and a
    bound one higher admits 65."""
    net = _one(1, delay=delay)
    if ok:
        limits.check(net)
    else:
        with pytest.raises(RankorderError, match=f"delay {delay} steps exceeds Loihi 2's limit max_delay_steps = 64"):
            limits.check(net)


def test_overrides_reach_the_estimate_and_every_check():
    net = _one(10, size=1000)
    base = limits.resources(net)
    assert base["populations"]["hub"]["cores"] == 1
    r = limits.check(net, limits={"neurons_per_core": 100})
    assert r["populations"]["hub"]["cores"] == 10 and r["limits"]["neurons_per_core"]["value"] == 100
    assert limits.resources(net, {"weight_bits": 4})["populations"]["hub"]["synaptic_memory_bytes"] == 5000
    cases = [({"cores_per_chip": 9, "neurons_per_core": 100}, "network needs 10 cores, more than cores_per_chip = 9 "
                                                              r"\(largest: population 'hub' with 10\)"),
             ({"neurons_per_chip": 999}, "network has 1000 neurons, more than neurons_per_chip = 999"),
             ({"synapses_per_chip": 9999}, "network has 10000 synapses, more than synapses_per_chip = 9999"),
             ({"synaptic_memory_per_core_bytes": 9}, "fan-in 10 of one neuron needs 10 B .* = 9"),
             ({"weight_bits": 80, "synaptic_memory_per_core_bytes": 99}, "fan-in 10 of one neuron needs 100 B")]
    for override, message in cases:
        with pytest.raises(RankorderError, match=message):
            limits.check(net, limits=override)
    limits.check(net, limits={"max_delay_steps": 1})
    with pytest.raises(RankorderError, match="max_delay_steps = 1"):
        limits.check(_one(1, delay=2), limits={"max_delay_steps": 1})


def test_a_report_from_elsewhere_is_held_to_the_per_core_limits():
    """The mapping never overfills a core; a report it did not make (a bundle's resources.json) may."""
    net = _one(10, size=900_000)
    r = limits.check(net)
    assert r["populations"]["hub"]["cores"] == 110 and r["populations"]["hub"]["neurons_per_core"] == 8182
    bad = json.loads(json.dumps(r))
    bad["populations"]["hub"]["neurons_per_core"] = 8193
    with pytest.raises(RankorderError, match="8193 neurons on one core exceed neurons_per_core = 8192"):
        limits.check(net, report=bad)
    bad = json.loads(json.dumps(r))
    bad["populations"]["hub"]["synaptic_memory_per_core_bytes"] = 131_073
    with pytest.raises(RankorderError, match="131073 B of synaptic memory on one core exceed"):
        limits.check(net, report=bad)
    with pytest.raises(RankorderError, match="8182 neurons on one core exceed neurons_per_core = 8181"):
        limits.check(net, report=r, limits={"neurons_per_core": 8181})


def test_weight_bits_holds_the_quantised_mantissas():
    net = Network((LIF("n", 1, du=1.0, dv=1.0, vth=1.0),), (SpikeInput("in", 2),),
                  (Projection("p", "in", "n", "all_to_all", np.array([[0.5], [0.25]])),))
    q = quantise(net)
    top = int(np.abs(q.projs["p"].weights).max())
    assert top >= 1 << 7
    limits.check(net, q=q)
    with pytest.raises(RankorderError, match=f"projection 'p': a weight mantissa of {top} needs more than "
                                             f"weight_bits = 7"):
        limits.check(net, q=q, limits={"weight_bits": 7})


@pytest.mark.parametrize("override, message", [({"cores": 1}, "unknown Loihi 2 limit 'cores'"),
                                               ({"cores_per_chip": 0}, "must be a positive integer"),
                                               ({"cores_per_chip": 1.5}, "must be a positive integer")])
def test_bad_overrides_are_refused(override, message):
    with pytest.raises(RankorderError, match=message):
        limits.check(_one(1), limits=override)


def test_the_formats_are_one_table():
    F = formats.FIELDS
    assert (formats.MAX_WEIGHT, formats.WEIGHT_BITS, formats.DELAY_MAX, formats.MAX_VTH) == \
        (F["weights"].hi, F["weights"].bits, F["delay"].hi, F["vth"].hi)
    assert limits.LIMITS["weight_bits"]["value"] == F["weights"].bits
    assert limits.LIMITS["max_delay_steps"]["value"] == F["delay"].hi
    for name, f in F.items():  # each range fits its bits (a weight's sign lives in the sign mode, not its bits)
        top = 1 << (f.bits - 1 if f.signed and name != "weights" else f.bits)
        assert -top <= f.lo <= f.hi < top + (name == "delay"), name  # a delay d is stored as d - 1


def _field_edits():
    """Per table field the manifest holds: a place and the way to it, on the traversal bundle."""
    return {"du": lambda m, v: _pop(m).update(du=v), "dv": lambda m, v: _pop(m).update(dv=v),
            "vth": lambda m, v: _pop(m).update(vth=v), "bias_mant": lambda m, v: _pop(m)["bias_mant"].__setitem__(0, v),
            "bias_exp": lambda m, v: _pop(m)["bias_exp"].__setitem__(0, v),
            "weights": lambda m, v: _proj(m, "gate_0")["weights"][0].__setitem__(0, v),
            "learned_weights": lambda m, v: _proj(m, "order_0")["learning"].update(w_max=v),
            "weight_exp": lambda m, v: _proj(m, "gate_0").update(weight_exp=v),
            "delay": lambda m, v: _proj(m, "store").update(delay=v),
            "trace_impulse": lambda m, v: _proj(m, "order_0")["learning"].update(x1_impulse=v),
            "trace_tau": lambda m, v: _proj(m, "order_0")["learning"].update(y1_tau=v),
            "size": lambda m, v: m["graph"]["inputs"][0].update(size=v),
            "rng_seed": lambda m, v: _proj(m, "order_0")["learning"].update(rng_seed=v),
            "dw_mantissa": lambda m, v: _proj(m, "order_0")["learning"].update(dw=f"({v}) * 2 ^ 0 * x1 * y0"),
            "dw_exponent": lambda m, v: _proj(m, "order_0")["learning"].update(dw=f"(1) * 2 ^ {v} * x1 * y0")}


@pytest.fixture(scope="module")
def traversal_bundle(tmp_path_factory):
    net = traversal_network(3, 2, levels=8)
    return export(net, tmp_path_factory.mktemp("t") / "b", training=loihi2_training(net)).parent


@pytest.mark.parametrize("name", sorted(_field_edits()))
@pytest.mark.parametrize("end", ["lo", "hi"])
def test_each_field_is_checked_at_its_table_range_with_its_table_words(traversal_bundle, tmp_path, name, end):
    f = formats.FIELDS[name]
    value = f.lo - 1 if end == "lo" else f.hi + 1
    b = shutil.copytree(traversal_bundle, tmp_path / "B")
    m = manifest(b)
    _field_edits()[name](m, value)
    write(b, m)
    refused_by_both(b, f" = {value}: outside {f.what} {f.lo}..{f.hi}")


def test_the_reset_interval_is_checked_at_its_table_range(tmp_path):
    from tests.deploy.test_loihi2_check import _reset_bundle

    f = formats.FIELDS["reset_interval"]
    b = _reset_bundle(tmp_path)
    m = manifest(b)
    _pop(m)["reset_interval"] = f.hi + 1
    write(b, m)
    refused_by_both(b, f"reset_interval = {f.hi + 1}: outside {f.what} {f.lo}..{f.hi}")


def test_the_longest_delay_runs_on_lavas_delaydense_as_on_the_reference():
    """max_delay_steps = 64 is DelayDense delays = 63, the most its 6 bits hold: the spike arrives 64 steps on."""
    pytest.importorskip("lava")
    from rankorder import backends

    net = Network((LIF("hub", 1, du=1.0, dv=1.0, vth=0.5),), (SpikeInput("in", 1),),
                  (Projection("p", "in", "hub", "all_to_all", 1.0, delay=formats.DELAY_MAX),))
    limits.check(net)
    stim = np.zeros((1, 80, 1), bool)
    stim[0, 3, 0] = True
    ref = backends.get("numpy").compile(net, precision="fixed").run(80, {"in": stim})
    lava = backends.get("lava").compile(net, precision="fixed").run(80, {"in": stim})
    assert ref.spike_set() == lava.spike_set() and ("hub", 0, 3 + 64, 0) in ref.spike_set()
