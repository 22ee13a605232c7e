"""The Lava backend beyond the conformance suite: stock processes, batching, run-to-run state, learning
switches, refusals, settings."""

import numpy as np
import pytest

from rankorder import backends
from rankorder.backends.numpy import BACKEND as REFERENCE
from rankorder.errors import RankorderError
from rankorder.conformance import scenarios
from rankorder.model import LIF, STDP, Network, Projection, SpikeInput
from rankorder.traversal import traversal_network
from tests.conformance.compare import assert_exact

lava = pytest.importorskip("lava")
LAVA = backends.get("lava")


def test_batches_and_repeated_runs_start_from_rest():
    """3 trials in batches of 2 (one padded), twice on one compiled network: each run equals the reference."""
    net, runs = scenarios.delays_and_inhibition()
    ref = REFERENCE.compile(net).run(**runs[0])
    compiled = LAVA.compile(net, max_batch=2)
    for _ in range(2):
        assert_exact(ref, compiled.run(**runs[0]), "batched")
    assert set(compiled._graphs) == {(2, frozenset())}  # one graph, reused: nothing rebuilt per run


@pytest.mark.parametrize("precision", ["floating", "fixed"])
def test_traversal_graph_is_stock_processes_only(precision):
    c = LAVA.compile(traversal_network(3, 2, levels=4), precision=precision)
    procs = c.processes()
    mods = {type(p).__module__ for p in procs}
    assert mods and all(m.startswith("lava.proc.") for m in mods), mods
    names = {type(p).__name__ for p in procs}
    assert {"LIF", "Dense", "DelayDense", "LearningDense", "Injector", "Extractor"} <= names
    from lava.utils.weightutils import SignMode

    assert all(p.proc_params["sign_mode"] == SignMode.EXCITATORY for p in procs
               if type(p).__name__ == "LearningDense")


@pytest.mark.parametrize("precision", ["floating", "fixed"])
def test_periodic_reset_maps_to_stock_lif_reset(precision):
    """A population with reset_interval is a stock LIFReset (the traversal network itself has none)."""
    net = Network((LIF("r", 2, du=1.0, dv=0.5, vth=0.5, reset_interval=8, reset_offset=3),), (SpikeInput("x", 2),),
                  (Projection("w", "x", "r", "one_to_one", 0.25),))
    procs = LAVA.compile(net, precision=precision).processes()
    assert "LIFReset" in {type(p).__name__ for p in procs}
    assert all(type(p).__module__.startswith("lava.proc.") for p in procs)


def _plastic(delay=1, w_min=0.0, w_max=0.5, connector="all_to_all", mask=None):
    stdp = STDP(A_plus=0.3, A_minus=0.01, tau_plus=0.004, tau_minus=0.006, w_min=w_min, w_max=w_max)
    return Network((LIF("post", 1, du=1.0, dv=1.0, vth=0.5),), (SpikeInput("pre", 2), SpikeInput("teach", 1)),
                   (Projection("w", "pre", "post", connector, 0.2, plasticity=stdp, delay=delay, mask=mask),
                    Projection("t", "teach", "post", "all_to_all", 1.0)))


@pytest.mark.parametrize("net, fragment", [
    (lambda: _plastic(delay=2), "'w': delay 2: LearningDense has no delay"),
    (lambda: _plastic(w_min=0.1), "'w': w_min = 0.1"),
    (lambda: _plastic(connector="explicit", mask=np.array([[True], [False]])), "'w': connector 'explicit'"),
])
def test_constructs_without_stock_process_are_refused_by_name(net, fragment):
    with pytest.raises(RankorderError, match=fragment):
        LAVA.compile(net())
    assert LAVA.refusal(net()) is not None
    LAVA.compile(net(), graph="cpu-custom")  # the CPU-only graph takes them


def test_refractory_fixed_point_is_refused_by_name():
    net = Network((LIF("r", 1, du=1.0, dv=1.0, vth=0.5, refractory=2),))
    with pytest.raises(RankorderError, match="'r': refractory = 2: lava-nc 0.10's LIFRefractory has no fixed_pt"):
        LAVA.compile(net, precision="fixed")
    LAVA.compile(net)  # floating point: LIFRefractory


def test_weights_above_w_max_are_refused_not_clipped_silently():
    """The stock float LearningDense has no upper bound: a run that would need w_max's clip is an error."""
    net = _plastic(w_max=0.3)
    pre = np.zeros((1, 30, 2), bool)
    teach = np.zeros((1, 30, 1), bool)
    pre[0, [2, 10, 18], 0] = True
    teach[0, [3, 11, 19], 0] = True
    ref = REFERENCE.compile(net).run(30, {"pre": pre, "teach": teach}, learning=True)
    assert ref.weights["w"].max() == pytest.approx(0.3)  # the reference clipped
    with pytest.raises(RankorderError, match="'w': a weight reached .* above w_max = 0.3"):
        LAVA.compile(net).run(30, {"pre": pre, "teach": teach}, learning=True)


def test_learning_switch_per_projection_and_weight_history():
    net, runs = scenarios.stdp_pairs()
    run = dict(runs[0], learning={"w": False})
    ref, got = REFERENCE.compile(net).run(**run), LAVA.compile(net).run(**run)
    assert_exact(ref, got, "learning off")
    np.testing.assert_array_equal(got.weights["w"], net.projection("w").weights)
    on = dict(runs[0], learning=True)
    ref, got = REFERENCE.compile(net).run(**on), LAVA.compile(net).run(**on)
    assert not np.allclose(got.weights["w"], net.projection("w").weights)
    np.testing.assert_allclose(got.weight_history["w"], ref.weight_history["w"], rtol=1e-9, atol=1e-12)


def test_set_weights_round_trip_and_mask():
    net, runs = scenarios.stdp_pairs()
    c = LAVA.compile(net)
    w = np.full((3, 2), 0.3)
    c.set_weights({"w": w})
    np.testing.assert_array_equal(c.weights["w"], w)
    ref = REFERENCE.compile(net)
    ref.set_weights({"w": w})
    assert_exact(ref.run(**runs[1]), c.run(**runs[1]), "set_weights")
    with pytest.raises(RankorderError, match="'t' is not a plastic projection"):
        c.set_weights({"t": np.ones((2, 2))})


@pytest.mark.parametrize("settings, fragment", [({"precision": "double"}, "precision must be one of"),
                                                ({"graph": "chip"}, "graph must be one of"),
                                                ({"target": "x"}, "takes settings")])
def test_bad_settings(settings, fragment):
    net, _ = scenarios.single_lif()
    with pytest.raises(RankorderError, match=fragment):
        LAVA.compile(net, **settings)


def test_fixed_point_weights_are_the_quantised_ones():
    net, runs = scenarios.stdp_pairs()
    c = LAVA.compile(net, precision="fixed")
    gain = c.quantised.projs["w"].gain
    np.testing.assert_allclose(c.weights["w"] * gain, np.rint(net.projection("w").weights * gain))
    r = c.run(**runs[0])
    assert r.settings == {"precision": "fixed", "graph": "stock", "merge": "kind"}
    np.testing.assert_allclose(r.weights["w"] * gain, np.rint(r.weights["w"] * gain), atol=1e-9)


def test_stdploihi_cannot_carry_the_semantics_constants_so_the_rule_is_loihi2f_with_impulses():
    """Lava's STDPLoihi rounds A+/A- to powers of two (0.1 -> 2^-3) and refuses exponents outside -7..9; the
    backend's Loihi2FLearningRule carries A on the trace impulses, and its weights equal the reference's."""
    from lava.proc.learning_rules.stdp_learning_rule import STDPLoihi

    r = STDPLoihi(learning_rate=1, A_plus=0.1, A_minus=-0.12, tau_plus=4, tau_minus=6, t_epoch=1)
    assert (r.A_plus, r.A_minus) == ("(1) * 2 ^ -3", "(-1) * 2 ^ -3")
    with pytest.raises(ValueError, match="must within -7 and 9"):
        STDPLoihi(learning_rate=1, A_plus=2 ** -8, A_minus=-(2 ** -8), tau_plus=4, tau_minus=6, t_epoch=1)
    net, runs = scenarios.stdp_pairs()  # A+ = 0.1, A- = 0.12: neither a power of two
    c = LAVA.compile(net)
    rule = next(p for p in c.processes() if type(p).__name__ == "LearningDense")
    assert float(rule.x1_impulse.init) == 0.1 and float(rule.y1_impulse.init) == 0.12
    ref, got = REFERENCE.compile(net).run(**runs[0]), c.run(**runs[0])
    assert_exact(ref, got, "stdp_pairs")


def test_cpu_custom_graph_is_named_and_still_the_reference():
    """graph='cpu-custom' (Python-only processes, never on a chip) stays available by name, and exact."""
    net, runs = scenarios.delays_and_inhibition()
    c = LAVA.compile(net, graph="cpu-custom")
    assert type(c).__module__ == "rankorder.backends.lava.custom"
    assert_exact(REFERENCE.compile(net).run(**runs[0]), c.run(**runs[0]), "cpu-custom")
    c.close()


def test_sign_mode_excitatory_is_what_makes_lava_stdp_the_semantics():
    """Depression below 0: with sign_mode EXCITATORY the stock LearningDense floors at 0 as the reference's
    clip does; with Lava's default, MIXED, the same graph lets the weights go negative."""
    from lava.utils.weightutils import SignMode

    stdp = STDP(A_plus=0.01, A_minus=0.3, tau_plus=0.004, tau_minus=0.006, w_min=0.0, w_max=1.0)
    net = Network((LIF("post", 1, du=1.0, dv=1.0, vth=0.5),), (SpikeInput("pre", 2), SpikeInput("teach", 1)),
                  (Projection("w", "pre", "post", "all_to_all", 0.05, plasticity=stdp),
                   Projection("t", "teach", "post", "all_to_all", 1.0)))
    pre, teach = np.zeros((1, 30, 2), bool), np.zeros((1, 30, 1), bool)
    teach[0, [2, 10], 0] = True
    pre[0, [4, 12], :] = True
    run = dict(steps=30, stimulus={"pre": pre, "teach": teach}, learning=True)
    ref = REFERENCE.compile(net).run(**run)
    assert ref.weights["w"].min() == 0.0
    assert_exact(ref, LAVA.compile(net).run(**run), "EXCITATORY")
    mixed = LAVA.compile(net)
    for p in mixed.processes():
        if type(p).__name__ == "LearningDense":
            p.proc_params.overwrite("sign_mode", SignMode.MIXED)
    assert mixed.run(**run).weights["w"].min() < 0


@pytest.mark.parametrize("precision", ["floating", "fixed"])
def test_a_run_starts_from_rest_after_a_spike_on_the_last_step(precision):
    """A neuron that fires on a run's last step (refractory, and a spike in flight to the next population)
    starts the next run as the reference does; so do weights moved in by set_weights (fixed: mantissas)."""
    refractory = 3 if precision == "floating" else 0
    net = Network((LIF("r", 1, du=1.0, dv=1.0, vth=0.5, bias=0.6, refractory=refractory),
                   LIF("s", 1, du=0.5, dv=0.5, vth=2.0)), (SpikeInput("in", 1),),
                  (Projection("p", "r", "s", "all_to_all", 0.9, delay=3),
                   Projection("q", "in", "s", "all_to_all", 0.25, delay=1,
                              plasticity=STDP(0.01, 0.01, 0.004, 0.004, 0.0, 1.0))))
    ref = REFERENCE.compile(net, **({"precision": "fixed"} if precision == "fixed" else {}))
    c = LAVA.compile(net, precision=precision)
    for steps in (9, 9, 13):
        a, b = ref.run(steps), c.run(steps)
        assert a.counts("r").sum() > 1
        assert_exact(a, b, f"{steps} steps")
        ref.set_weights({"q": np.full((1, 1), 0.5)})
        c.set_weights({"q": np.full((1, 1), 0.5)})
