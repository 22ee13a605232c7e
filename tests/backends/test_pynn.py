"""The PyNN backend: its translation table, its errors, and the traversal network's decisions on NEST and Brian2."""

import math

import numpy as np
import pytest

from rankorder import backends
from rankorder.backends.numpy import BACKEND as REFERENCE
from rankorder.backends.pynn import translation as tr
from rankorder.errors import RankorderError
from rankorder.model import LIF, Network, Projection, SpikeInput
from rankorder.conformance import scenarios
from rankorder.backends.pynn.declared import TOLERANCES as PYNN_TOLERANCES


@pytest.mark.parametrize("du, dv", [(0.5, 0.2), (1.0, 1.0), (0.0, 1.0), (1.0, 0.0), (0.3, 0.1), (0.0, 0.5)])
def test_translation_is_the_reference_one_step_later(du, dv):
    """iaf_psc_exp's exact propagators with the table's scales reproduce the reference's linear LIF, one step late."""
    c = tr.cell(LIF("p", 1, du=du, dv=dv, vth=1e9), 1.0)
    p11, p22 = math.exp(-1.0 / c.tau_syn), math.exp(-1.0 / c.tau_m)
    p21, p20 = tr.p21(c.tau_m, c.tau_syn, 1.0), tr.p20(c.tau_m, 1.0)
    rng = np.random.default_rng(1)
    a, bias = rng.uniform(0, 1, 40) * (rng.random(40) < 0.3), 0.05
    u = v = 0.0
    V = I = 0.0
    for k in range(40):
        u = u * (1 - du) + a[k]
        v = v * (1 - dv) + u + bias                           # reference, step k
        I = p11 * I + a[k] * c.w_scale                        # I(t_k): this step's arrivals
        V = p22 * V + p21 * I + p20 * bias * c.i_scale        # V(t_k+1): one step later
        assert V == pytest.approx(v, rel=1e-6, abs=1e-6)


def _backend():
    try:
        return backends.get("pynn")
    except backends.BackendUnavailable as e:
        pytest.skip(str(e))


def test_unknown_simulator_is_refused():
    with pytest.raises(RankorderError, match="simulator must be one of"):
        _backend().compile(scenarios.single_lif()[0], simulator="neuron")


def test_unresettable_population_is_refused_on_nest():
    net = Network((LIF("z", 2, du=0.0, dv=0.5, vth=3.0, reset_interval=7),), (SpikeInput("in", 2),),
                  (Projection("p", "in", "z", "one_to_one", 0.5),))
    with pytest.raises(RankorderError, match="population 'z' has reset_interval"):
        _backend().compile(net, simulator="nest")


def test_per_trial_bias_is_refused():
    net, runs = scenarios.single_lif()
    stim = np.repeat(runs[0]["stimulus"]["in"], 2, axis=0)
    with pytest.raises(RankorderError, match="differs between trials"):
        _backend().compile(net, simulator="nest").run(30, {"in": stim}, bias={"n": np.array([[0.0], [0.1]])})


def test_single_layer_spikes_equal_reference_on_nest():
    net, runs = scenarios.single_lif()
    ref = REFERENCE.compile(net).run(**runs[0])
    got = _backend().compile(net, simulator="nest").run(**runs[0])
    assert got.spike_set() == ref.spike_set() and len(ref.spikes["n"]) > 0


@pytest.fixture(scope="module")
def traversal_runs():
    """A traversal network, one learning run per class (10 traversals), then 20 test trials per class."""
    from rankorder.synthetic import TRAVERSAL_OBJECTS, dataset
    from rankorder.traversal import teacher_bias, test_stimulus, training_stimulus, traversal_network

    rng = np.random.default_rng(5)
    train_x, train_y = dataset(TRAVERSAL_OBJECTS, 0.05, 10, rng, "feature")
    test_x, _ = dataset(TRAVERSAL_OBJECTS, 0.05, 20, rng, "feature")
    net = traversal_network(3, 2)
    runs = []
    for c in range(2):
        stim, steps = training_stimulus(net, train_x[train_y == c])
        runs.append(dict(steps=steps, stimulus=stim, learning=True, bias=teacher_bias(net, c)))
    stim, steps = test_stimulus(net, test_x)
    runs.append(dict(steps=steps, stimulus=stim))
    compiled = REFERENCE.compile(net)
    return net, runs, [compiled.run(**r) for r in runs]


@pytest.mark.parametrize("simulator", ["nest", pytest.param("brian2", marks=pytest.mark.slow)])
def test_traversal_decisions_match_reference(simulator, traversal_runs):
    """Training runs with STDP on, then a batch of test trials run one after another in one simulation."""
    net, runs, refs = traversal_runs
    compiled = _backend().compile(net, simulator=simulator)
    gots = [compiled.run(**r) for r in runs]
    ref, got = refs[-1].decisions(), gots[-1].decisions()
    assert len(set(ref.tolist())) == 2  # both classes decided: the comparison is not vacuous
    assert np.mean(ref == got) >= PYNN_TOLERANCES["decisions"]
    for name in refs[-1].weights:  # learning happened on the PyNN side
        assert not np.allclose(gots[-1].weights[name], net.projection(name).weights)


def _pair_network():
    from rankorder.model import STDP

    stdp = STDP(A_plus=0.1, A_minus=0.1, tau_plus=0.005, tau_minus=0.005, w_min=0.0, w_max=1.0)
    return Network((LIF("post", 1, du=1.0, dv=1.0, vth=0.5), LIF("relay", 1, du=1.0, dv=1.0, vth=0.5)),
                   (SpikeInput("pre", 1), SpikeInput("teach", 1)),
                   (Projection("w", "pre", "post", "all_to_all", 0.2, plasticity=stdp),
                    Projection("t", "teach", "post", "one_to_one", 1.0),
                    Projection("r", "pre", "relay", "one_to_one", 1.0),
                    Projection("v", "relay", "post", "all_to_all", 0.2, plasticity=stdp)))


PAIRS = [(5, 9), (9, 5), (7, 7), (8, 7), (6, 7), (20, 9), (9, 20)]  # (pre step, teacher step): post one later


@pytest.mark.parametrize("simulator", ["nest", pytest.param("brian2", marks=pytest.mark.slow)])
def test_single_pairs_change_weights_as_the_reference(simulator):
    """Input -> LIF and LIF -> LIF plastic synapses; includes coincident pairs (A_plus - A_minus)."""
    net = _pair_network()
    compiled = _backend().compile(net, simulator=simulator)
    for kp, kt in PAIRS:
        pre = np.zeros((1, 40, 1), bool)
        pre[0, kp, 0] = True
        teach = np.zeros((1, 40, 1), bool)
        teach[0, kt, 0] = True
        stim = {"pre": pre, "teach": teach}
        ref = REFERENCE.compile(net).run(40, stim, learning=True)
        compiled.set_weights({"w": np.full((1, 1), 0.2), "v": np.full((1, 1), 0.2)})
        got = compiled.run(40, stim, learning=True)
        for name in ("w", "v"):
            np.testing.assert_allclose(got.weights[name], ref.weights[name], atol=1e-6,
                                       err_msg=f"{name}: pre at {kp}, teacher at {kt}")
    assert ref.weights["w"][0, 0] != 0.2  # the last pair (pre 9, post 21) does change the weight


def test_layers_count_the_longest_population_path():
    from rankorder.backends.pynn.schedule import layers as _layers

    inp = SpikeInput("in", 1)
    pops = tuple(LIF(n, 1, du=1.0, dv=1.0, vth=0.5) for n in "abc")

    def P(name, pre, post, delay=1):
        return Projection(name, pre, post, "all_to_all", 1.0, delay=delay)

    chain = (P("i", "in", "a"), P("ab", "a", "b", delay=5), P("bc", "b", "c"), P("ac", "a", "c"))
    assert _layers(Network(pops, (inp,), chain)) == 3
    pair = (P("i", "in", "a"), P("ab", "a", "b"), P("ic", "in", "c"))
    assert _layers(Network(pops, (inp,), pair)) == 2
    assert _layers(Network(pops, (inp,), pair + (P("ba", "b", "a"),))) == 3  # a cycle: every population counts
    wide = Network(pops, (inp,), tuple(P(f"i{p.name}", "in", p.name) for p in pops))
    assert _layers(wide) == 1


def test_bulk_connections_and_weights_read_back_equal_pynn_own_on_nest():
    """The one-call connector and the vectorised weight reader give what FromListConnector and get() give.
    (The one-call connector leaves PyNN's own bookkeeping of a projection's sources alone: the backend reads
    weights through NEST, by the projection's synapse label, never through PyNN's get.)"""
    _backend()
    from rankorder.backends.pynn import nest_connector as N
    from rankorder.backends.pynn import simulator as S

    sim = S._import("nest")
    rng = np.random.default_rng(3)
    got = []
    for bulk in (False, True):
        with S._quiet():
            sim.setup(timestep=1.0, min_delay=1.0, max_delay=10.0, verbosity="error", spike_precision="on_grid")
            a = sim.Population(6, sim.SpikeSourceArray(spike_times=[[3.0, 9.0, 15.0, 25.0, 30.0]] * 6))
            b = sim.Population(9, sim.IF_curr_exp(tau_m=10.0, v_thresh=-64.5, v_rest=-65.0, v_reset=-65.0))
            b.record("spikes")
            mask = rng.random((6, 9)) < 0.6 if not got else mask
            ii, jj = np.nonzero(mask)
            w = (np.arange(ii.size) % 7 + 1) * 0.01
            conn = np.column_stack([ii, jj, w, np.where(ii % 2, 1.0, 2.0)])
            connector = N.array_connector() if bulk else sim.FromListConnector
            syn = sim.STDPMechanism(timing_dependence=sim.SpikePairRule(tau_plus=20.0, tau_minus=20.0, A_plus=0.05,
                                                                        A_minus=0.06),
                                    weight_dependence=sim.AdditiveWeightDependence(w_min=0.0, w_max=0.2),
                                    weight=0.0, delay=1.0, dendritic_delay_fraction=1.0)
            proj = sim.Projection(a, b, connector(conn, column_names=["weight", "delay"]), syn)
            sim.run(40.0)
            own = None if bulk else np.asarray(proj.get("weight", format="array"), float)
            fast = N.nest_weights(proj, (6, 9))
            ids, times = b.get_data("spikes").segments[0].spiketrains.multiplexed
            got.append((own, fast, sorted(zip(b.id_to_index(ids).tolist(), np.asarray(times).tolist()))))
            sim.end()
    (own0, fast0, spikes0), (_, fast1, spikes1) = got
    np.testing.assert_array_equal(np.isnan(own0), ~mask)
    np.testing.assert_allclose(fast0, own0, rtol=1e-12, equal_nan=True)
    np.testing.assert_allclose(fast1, own0, rtol=1e-12, equal_nan=True)
    assert spikes1 == spikes0 and len(spikes0) > 0
    assert not np.allclose(np.nan_to_num(own0)[mask], ((np.arange(ii.size) % 7 + 1) * 0.01))  # learning moved them


def _train_test_twice(traversal_runs):
    """Training, test, training again (the first class once more) and test again: every kind of switch."""
    net, runs, _ = traversal_runs
    return net, [runs[0], runs[1], runs[2], runs[0], runs[2]]


def test_kept_nest_network_gives_what_a_network_built_for_each_run_gives(traversal_runs):
    """One compiled network keeps its NEST network across learning and test runs (the kernel's clock runs on);
    each run's spikes equal those of a network compiled afresh for that run from the same weights."""
    import nest

    net, seq = _train_test_twice(traversal_runs)
    kept = _backend().compile(net, simulator="nest", threads=1)
    got, clock = [], []
    for r in seq:
        got.append(kept.run(**r))
        clock.append(nest.biological_time)
    assert all(b > a for a, b in zip(clock, clock[1:]))  # one network: its time never went back to 0
    weights = {name: net.projection(name).weights for name in got[0].weights}
    for r, g in zip(seq, got):
        fresh = _backend().compile(net, simulator="nest", threads=1)
        fresh.set_weights(weights)
        want = fresh.run(**r)
        assert g.spike_set() == want.spike_set()
        for name in want.weights:
            np.testing.assert_allclose(g.weights[name], want.weights[name], atol=1e-6)
        weights = want.weights
    assert any(len(g.spikes[net.readout.population]) for g in got)


@pytest.mark.slow
def test_nest_threads_give_the_spikes_of_one_thread(traversal_runs):
    """local_num_threads 2 against 1 on the same runs: the same spikes, weights within 1e-9."""
    net, seq = _train_test_twice(traversal_runs)
    res = {}
    for threads in (1, 2):
        compiled = _backend().compile(net, simulator="nest", threads=threads)
        assert compiled.run(**seq[0]).settings["threads"] == threads
        res[threads] = [compiled.run(**r) for r in seq[1:]]
    for a, b in zip(res[1], res[2]):
        assert a.spike_set() == b.spike_set()
        for name in a.weights:
            np.testing.assert_allclose(a.weights[name], b.weights[name], rtol=0, atol=1e-9)


def test_threads_setting_is_checked():
    with pytest.raises(RankorderError, match="threads must be >= 1"):
        _backend().compile(scenarios.single_lif()[0], simulator="nest", threads=0)
    with pytest.raises(RankorderError, match="threads must be an integer"):
        _backend().compile(scenarios.single_lif()[0], simulator="nest", threads="two")


def test_layers_count_the_path_inside_a_population_onto_itself():
    """A chain inside one population (echo stages) counts once per synapse on it; a latch (a neuron onto
    itself) counts once more, it is silenced rather than waited out; a cycle between populations counts all."""
    from rankorder.backends.pynn.schedule import layers as _layers

    inp = SpikeInput("in", 1)
    a, b = LIF("a", 4, du=1.0, dv=1.0, vth=0.5), LIF("b", 4, du=1.0, dv=1.0, vth=0.5)
    feed = (Projection("i", "in", "a", "all_to_all", 1.0), Projection("ab", "a", "b", "one_to_one", 1.0))
    chain = Projection("aa", "a", "a", "explicit", 1.0, mask=np.eye(4, k=1, dtype=bool))
    latch = Projection("bb", "b", "b", "one_to_one", 1.0)
    assert _layers(Network((a, b), (inp,), feed)) == 2
    assert _layers(Network((a, b), (inp,), feed + (chain,))) == 2 + 3
    assert _layers(Network((a, b), (inp,), feed + (chain, latch))) == 2 + 3 + 2


def test_two_compiled_nest_networks_share_the_kernel():
    """NEST has one kernel per process: a compiled network whose kernel another one set up since builds its
    network again, and gives what it gave before."""
    net, runs = scenarios.single_lif()
    other, other_runs = scenarios.two_layers()
    a = _backend().compile(net, simulator="nest")
    b = _backend().compile(other, simulator="nest")
    first = a.run(**runs[0])
    b.run(**other_runs[0])
    again = a.run(**runs[0])
    assert again.spike_set() == first.spike_set() and len(first.spikes["n"]) > 0


def _pynn_lag():
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
    import pynn_lag

    return pynn_lag


@pytest.mark.parametrize("simulator", ["nest", pytest.param("brian2", marks=pytest.mark.slow)])
def test_trained_traversal_test_is_the_reference_with_order_one_step_later(simulator):
    """The declared departure on the trained traversal network's test (docs/backends.md, "The trained traversal
    network"): against the reference the detectors miss gate spikes; against the reference run of the same network
    with every order_c projection one step longer, every population's spikes are equal, trial, neuron and count,
    up to one constant shift of steps each (its reported lag)."""
    lag = _pynn_lag()
    trained, (run,) = scenarios.traversal_trained(8, 2, 1)
    got = _backend().compile(trained, simulator=simulator).run(**run)
    ref = REFERENCE.compile(trained).run(**run)
    late = REFERENCE.compile(lag.order_one_step_later(trained)).run(**run)
    by_pop = lag.compare(late, got)
    assert all(shift is not None for _, _, shift in by_pop.values()), by_pop
    assert by_pop["detect_0"][0] > 0 and by_pop["previous"][0] > 0
    # not vacuous: against the reference itself the detectors fire fewer spikes, and nothing else differs in count
    for pop in ref.spikes:
        if pop.startswith("detect_"):
            assert len(got.spikes[pop]) < len(ref.spikes[pop])
        else:
            assert len(got.spikes[pop]) == len(ref.spikes[pop]), pop


def test_small_traversal_is_the_reference_with_every_projection_one_step_later():
    """The declared departure on ``traversal_small`` (training and test, on NEST): against the reference `previous`
    fires more spikes; against the reference run of the same network with every projection out of a population one
    step longer, every population's spikes are equal, trial, neuron and count, up to one constant shift each, and
    the learned weights equal to 1e-12."""
    lag = _pynn_lag()
    net, runs = scenarios.traversal_small()
    compiled = _backend().compile(net, simulator="nest")
    got = [compiled.run(**r) for r in runs]
    late_net = REFERENCE.compile(lag.every_projection_one_step_later(net))
    late = [late_net.run(**r) for r in runs]
    ref_net = REFERENCE.compile(net)
    ref = [ref_net.run(**r) for r in runs]
    for a, b in zip(late, got):
        by_pop = lag.compare(a, b)
        assert all(shift is not None for _, _, shift in by_pop.values()), by_pop
    assert all(np.allclose(late_net.weights[k], compiled.weights[k], rtol=0, atol=1e-12) for k in late_net.weights)
    # not vacuous: against the reference itself `previous` fires more spikes on NEST
    assert sum(len(r.spikes["previous"]) for r in got) > sum(len(r.spikes["previous"]) for r in ref)


def test_fast_synapse_stand_in_leaves_no_residual_that_fires_a_neuron_just_below_threshold():
    """The stand-in for du = 1 keeps exp(-100) of a current for a further step: a neuron with a slow membrane that
    the reference leaves 2e-8 below threshold stays silent on NEST. At dt/16 (the stand-in before) it kept exp(-16)
    ~ 1.1e-7 and fired, as the reference with that du does (``with_stand_ins``; docs/backends.md, "The trained
    traversal network": the 18 spikes at 77 x 64)."""
    lag = _pynn_lag()
    _backend()
    dv, first = 2.0 ** -12, 0.6
    second = 1.0 - first * (1 - dv) - 2e-8  # the reference's v after the second input: 1 - 2e-8 (vth 1)
    net = Network((LIF("d", 1, du=1.0, dv=dv, vth=1.0),), (SpikeInput("in", 2),),
                  (Projection("w", "in", "d", "all_to_all", np.array([[first], [second]])),))
    stim = np.zeros((1, 12, 2), dtype=bool)
    stim[0, 2, 0] = stim[0, 3, 1] = True
    run = dict(steps=12, stimulus={"in": stim})
    ref = REFERENCE.compile(net).run(**run)
    assert len(ref.spikes["d"]) == 0
    assert lag.nest_run(net, run).spike_set() == ref.spike_set()
    before = lag.nest_run(net, run, fast_syn=1 / 16)
    assert before.spike_set() == REFERENCE.compile(lag.with_stand_ins(net, fast_syn=1 / 16)).run(**run).spike_set()
    assert len(before.spikes["d"]) == 1
