"""Counts, NIX round trip, staged run directories and energy profiles, against independent computations."""

import json

import numpy as np
import pytest

from rankorder import backends, runs
from rankorder.backends.neo_io import read_runs, read_spikes, write_nix, write_results_nix
from rankorder.errors import RankorderError
from rankorder.model import LIF, STDP, Network, Projection, SpikeInput
from rankorder.reports import counts, energy


def small_network():
    mask = np.array([[1, 0, 1], [0, 1, 1]], dtype=bool)
    stdp = STDP(A_plus=0.05, A_minus=0.05, tau_plus=0.005, tau_minus=0.005, w_min=0.0, w_max=1.0)
    return Network(
        (LIF("a", 2, du=1.0, dv=1.0, vth=0.5), LIF("b", 3, du=0.5, dv=0.3, vth=0.6, bias=[0.0, 0.02, 0.0])),
        (SpikeInput("in", 2),),
        (Projection("e", "in", "a", "one_to_one", 1.0, delay=1),
         Projection("x", "a", "b", "explicit", np.array([[0.4, 0.0, 0.3], [0.0, 0.7, 0.0]]), delay=3, mask=mask),
         Projection("p", "in", "b", "all_to_all", 0.5, delay=1, plasticity=stdp)))


def stimulus(trials, steps, seed):
    rng = np.random.default_rng(seed)
    return {"in": rng.random((trials, steps, 2)) < 0.2}


def brute_counts(net, spikes, trials, steps, learning):
    """Per-synapse loops: what count_run computes with arrays."""
    spk = {p: np.zeros(trials, int) for p in spikes}
    events = {pr.name: np.zeros(trials, int) for pr in net.projections}
    acs = {pr.name: np.zeros(trials, int) for pr in net.projections}
    plastic = {pr.name: np.zeros(trials, int) for pr in net.projections}
    active = {p.name: set() for p in net.populations}
    for pop, s in spikes.items():
        for b, k, i in s:
            spk[pop][b] += 1
    for pr in net.projections:
        for b, k, i in spikes[pr.pre]:
            for j in range(pr.mask.shape[1]):
                if pr.mask[i, j]:
                    events[pr.name][b] += 1
                    acs[pr.name][b] += pr.weights[i, j] != 0
                    if k + pr.delay < steps:
                        active[pr.post].add((b, k + pr.delay, j))
                    if learning:
                        plastic[pr.name][b] += pr.plasticity is not None
        if learning and pr.plasticity is not None:
            for b, k, j in spikes[pr.post]:
                plastic[pr.name][b] += int(pr.mask[:, j].sum())
    act = {p: np.bincount([t[0] for t in v], minlength=trials) if v else np.zeros(trials, int)
           for p, v in active.items()}
    return spk, events, acs, plastic, act


@pytest.mark.parametrize("learning", [False, True])
def test_counts_match_per_synapse_loops(learning):
    net = small_network()
    trials, steps = (1, 60) if learning else (4, 60)
    compiled = backends.get("numpy").compile(net)
    r = compiled.run(steps, stimulus(trials, steps, 1), learning=learning)
    if learning:
        net = net.with_weights(compiled.weights)  # effective ACs use the weights the run ends with
    c = counts.count_run(net, r.spikes, r.trials, r.steps, learning=learning)
    spk, events, acs, plastic, act = brute_counts(net, r.spikes, trials, steps, learning)
    assert sum(spk["b"]) > 0 and sum(events["x"]) > 0  # the scenario exercises every projection
    for pop in spk:
        assert c["populations"][pop]["spikes"]["per_trial"] == spk[pop].tolist()
    for name in events:
        assert c["projections"][name]["events"]["per_trial"] == events[name].tolist()
        assert c["projections"][name]["plastic_updates"]["per_trial"] == plastic[name].tolist()
        if not learning:
            assert c["projections"][name]["effective_acs"]["per_trial"] == acs[name].tolist()
    for p in net.populations:
        assert c["populations"][p.name]["active_updates"]["per_trial"] == act[p.name].tolist()
        assert c["populations"][p.name]["neuron_updates"]["total"] == p.size * steps * trials
    assert c["totals"]["synaptic_events"]["total"] == sum(int(v.sum()) for v in events.values())
    lif_spikes = sum(int(spk[p.name].sum()) for p in net.populations)
    sparsity = 1 - lif_spikes / (5 * steps * trials)
    assert c["neurobench"]["activation_sparsity"]["mean"] == pytest.approx(sparsity)
    fp = c["neurobench"]["memory_footprint"]
    assert fp["parameters"]["synaptic_weights"] == 2 + 4 + 6
    assert fp["state"]["stdp_traces"] == 2 + 3


def test_zero_weights_are_not_effective_operations():
    net = small_network()
    net = net.with_weights({"p": np.array([[0.0, 0.5, 0.5], [0.5, 0.5, 0.5]])})
    spikes = {"in": np.array([[0, 3, 0]]), "a": np.zeros((0, 3), int), "b": np.zeros((0, 3), int)}
    c = counts.count_run(net, spikes, 1, 10)
    assert c["projections"]["p"]["events"]["total"] == 3
    assert c["projections"]["p"]["effective_acs"]["total"] == 2


def test_counts_reject_spikes_outside_the_run():
    net = small_network()
    spikes = {"in": np.array([[0, 12, 0]]), "a": np.zeros((0, 3), int), "b": np.zeros((0, 3), int)}
    with pytest.raises(RankorderError, match="outside"):
        counts.count_run(net, spikes, 1, 10)


def test_nix_round_trip_several_runs(tmp_path):
    net = small_network()
    compiled = backends.get("numpy").compile(net)
    r1 = compiled.run(30, stimulus(3, 30, 2))
    r2 = compiled.run(50, stimulus(1, 50, 3))
    write_results_nix({"first": r1, "second": r2}, tmp_path / "s.nix")
    back = read_runs(tmp_path / "s.nix")
    assert list(back) == ["first", "second"]
    for label, r in (("first", r1), ("second", r2)):
        got = back[label]
        assert (got.trials, got.steps, got.dt) == (r.trials, r.steps, net.dt)
        assert got.sizes == {p: net.size(p) for p in r.spikes}
        for pop in r.spikes:
            np.testing.assert_array_equal(got.spikes[pop], r.spikes[pop])
    write_nix(r1, tmp_path / "one.nix")
    assert set(read_spikes(tmp_path / "one.nix")) == set(r1.spikes)
    with pytest.raises(RankorderError, match="holds 2 runs"):
        read_spikes(tmp_path / "s.nix")


def test_staging_leaves_nothing_when_interrupted(tmp_path):
    final = tmp_path / "run"
    with runs.staging(final) as d:
        (d / "a.txt").write_text("old")
    with pytest.raises(KeyboardInterrupt):
        with runs.staging(final) as d:
            (d / "a.txt").write_text("new")
            raise KeyboardInterrupt
    assert (final / "a.txt").read_text() == "old"  # the complete earlier run is untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no partial directory left
    with runs.staging(final) as d:
        (d / "b.txt").write_text("newer")
    assert sorted(p.name for p in final.iterdir()) == ["b.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


@pytest.mark.parametrize("where", ["in mkdtemp, after its mkdir", "between mkdtemp and the yield"])
def test_staging_leaves_nothing_when_a_signal_comes_as_the_partial_folder_is_made(tmp_path, monkeypatch, where):
    """A SIGTERM (KeyboardInterrupt here) once the partial folder exists and before the run gets it: as when a
    signal is sent on seeing the folder appear (tests/reliability/test_signals.py)."""
    final = tmp_path / "run"
    if where.startswith("in mkdtemp"):
        real = runs.tempfile.mkdtemp

        def mkdtemp(**kw):
            real(**kw)
            raise KeyboardInterrupt

        monkeypatch.setattr(runs.tempfile, "mkdtemp", mkdtemp)
    else:
        monkeypatch.setattr(runs.os, "chmod", lambda *a: (_ for _ in ()).throw(KeyboardInterrupt()))
    with pytest.raises(KeyboardInterrupt):
        with runs.staging(final):
            pytest.fail("the run got the folder")
    assert list(tmp_path.iterdir()) == []


def test_builtin_profiles_cite_every_figure():
    profs = {p.name: p for p in energy.builtin_profiles()}
    assert set(profs) == {"loihi", "truenorth", "spinnaker1_system", "spinnaker1_incremental", "cpu_dense"}
    assert profs["loihi"].operations["synaptic_event"] == (23.6, profs["loihi"].operations["synaptic_event"][1])
    assert "Davies" in profs["loihi"].operations["synaptic_event"][1]
    assert "minimum" in profs["loihi"].operations["synaptic_event"][1]
    assert profs["truenorth"].operations["synaptic_event"][0] == 26.0
    assert "active plus passive" in profs["truenorth"].operations["synaptic_event"][1]
    assert profs["spinnaker1_system"].operations["synaptic_event"][0] == pytest.approx(5.9e6)
    assert "van Albada" in profs["spinnaker1_system"].operations["synaptic_event"][1]
    assert profs["spinnaker1_incremental"].operations["synaptic_event"][0] == pytest.approx(8.0e3)
    assert "Stromatias" in profs["spinnaker1_incremental"].operations["synaptic_event"][1]
    assert profs["cpu_dense"].operations["mac"][0] == 4.6 and profs["cpu_dense"].operations["ac"][0] == 0.9
    for p in profs.values():
        assert all(src.strip() for _, src in p.operations.values())


def test_price_charges_each_operation_once():
    ops = {"synaptic_event": 100.0, "ac": 100.0, "mac": 0.0, "neuron_update": 50.0, "neuron_update_active": 10.0,
           "neuron_update_inactive": 40.0, "plastic_update": 0.0, "spike": 7.0}
    loihi = {p.name: p for p in energy.builtin_profiles()}["loihi"]
    e = energy.price(ops, loihi)
    assert e["pj"] == pytest.approx(100 * 23.6 + 10 * 81 + 40 * 52 + 7 * 1.7)
    cpu = {p.name: p for p in energy.builtin_profiles()}["cpu_dense"]
    e = energy.price(ops, cpu)
    assert e["pj"] == pytest.approx(100 * 0.9 + 50 * 9.2) and e["unpriced"] == ["spike"]
    dense = energy.dense_operations(contacts=3, features=3, classes=2)
    assert dense == {"ac": 2 * 3 + 2 * 3, "mac": 2 * 3}
    assert energy.price(dense, cpu)["pj"] == pytest.approx(12 * 0.9 + 6 * 4.6)
    assert not energy.price(dense, loihi)["priced"]


ACCOUNTING = {k: {"counted": k != "system", "how": "measured on the whole chip"}
              for k in ("arithmetic", "memory", "static", "system")}


def test_every_builtin_profile_says_what_its_figures_include():
    profs = {p.name: p for p in energy.builtin_profiles()}
    for p in profs.values():
        assert set(p.accounting) == {"arithmetic", "memory", "static", "system"}
        assert all(how.strip() for _, how in p.accounting.values())
    counted = {name: {k for k, (c, _) in p.accounting.items() if c} for name, p in profs.items()}
    assert counted["truenorth"] == {"arithmetic", "memory", "static"}          # total energy, chip only
    assert counted["loihi"] == {"arithmetic", "memory"}                        # per operation, no static
    assert counted["spinnaker1_incremental"] == {"arithmetic", "memory"}       # the increment above baseline
    assert counted["spinnaker1_system"] == {"arithmetic", "memory", "static", "system"}
    assert counted["cpu_dense"] == {"arithmetic", "memory"}
    assert profs["truenorth"].counts() == "arithmetic yes, memory yes, static yes, system no"


def test_cpu_memory_reads_are_horowitz_45nm_per_32_bit_word():
    """Fig. 1.1.9 of Horowitz 2014: 10 / 20 / 100 pJ per 64-bit access of an 8 KB / 32 KB / 1 MB cache, DRAM
    1.3-2.6 nJ; a 32-bit word is half an access."""
    cpu = {p.name: p for p in energy.builtin_profiles()}["cpu_dense"]
    pj = {op: cpu.operations[op][0] for op, _ in energy.MEMORY_LEVELS}
    assert pj == {"read_sram_8kb": 5.0, "read_sram_32kb": 10.0, "read_sram_1mb": 50.0, "read_dram": 650.0}
    assert all("Horowitz" in cpu.operations[op][1] and "45 nm" in cpu.operations[op][1] for op in pj)


def test_an_array_is_read_from_the_smallest_memory_that_holds_it():
    """2048 words are 8 KB exactly; one word more needs the 32 KB memory; 262 145 words (1 MB + 4 B) are DRAM."""
    m = energy.memory_operations([(10, 2048), (3, 2049), (7, 262144), (1, 262145)])
    assert m == {"read_sram_8kb": 10.0, "read_sram_32kb": 3.0, "read_sram_1mb": 7.0, "read_dram": 1.0}


def test_baselines_read_their_input_and_every_centroid_word_once():
    # transition at k = 3, F = 64, C = 77: 192 input words (768 B), 77 x 64^2 = 315 392 centroid words (1.26 MB)
    assert energy.baseline_memory("transition", 3, 64, 77) == {"read_sram_8kb": 192.0, "read_sram_32kb": 0.0,
                                                                "read_sram_1mb": 0.0, "read_dram": 315392.0}
    # dense at k = 3, F = 3, C = 2: 9 input words, 2 x 3 centroid words, all in 8 KB
    assert energy.baseline_memory("dense", 3, 3, 2)["read_sram_8kb"] == 9 + 6
    assert energy.baseline_memory("ordered", 3, 3, 2)["read_sram_8kb"] == 9 + 2 * 9
    # the network on a CPU: a weight per synaptic event (1000 weights: 4 KB), u and v per update (2 x 3000: 24 KB)
    net = energy.network_memory({"synaptic_event": 40.0, "neuron_update": 300.0}, synapses=1000, neurons=3000)
    assert net == {"read_sram_8kb": 40.0, "read_sram_32kb": 600.0, "read_sram_1mb": 0.0, "read_dram": 0.0}


def test_user_profile_is_added_and_checked(tmp_path):
    good = {"format": "rankorder-energy-profile", "name": "mychip",
            "operations": {"synaptic_event": {"pj": 2.0, "source": "our lab measurement, 2026"}},
            "accounting": ACCOUNTING}
    (tmp_path / "p.json").write_text(json.dumps(good))
    profs = energy.profiles([tmp_path / "p.json"])
    assert [p.name for p in profs][-1] == "mychip" and len(profs) == len(energy.builtin_profiles()) + 1
    bad = dict(good, operations={"synaptic_event": {"pj": 2.0}})
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    with pytest.raises(RankorderError, match="source"):
        energy.load_profile(tmp_path / "bad.json")
    (tmp_path / "op.json").write_text(json.dumps(dict(good, operations={"flops": {"pj": 1, "source": "x"}})))
    with pytest.raises(RankorderError, match="unknown operation 'flops'"):
        energy.load_profile(tmp_path / "op.json")
    for broken, message in ((None, "accounting must say what the figures include"),
                            (dict(ACCOUNTING, static={"counted": "yes", "how": "x"}), "accounting.static must be an"),
                            (dict(ACCOUNTING, memory={"counted": True, "how": " "}), "accounting.memory.how"),
                            ({k: v for k, v in ACCOUNTING.items() if k != "system"}, "accounting.system"),
                            (dict(ACCOUNTING, io={"counted": True, "how": "x"}), "unknown accounting key 'io'")):
        (tmp_path / "acc.json").write_text(json.dumps(dict(good, accounting=broken)))
        with pytest.raises(RankorderError, match=message):
            energy.load_profile(tmp_path / "acc.json")


def test_interrupted_experiment_leaves_no_run_directory(tmp_path):
    from rankorder.experiments import traversal
    from rankorder.experiments.common import Options, write_outputs

    result = traversal.run(Options(trials=4, train=3, backend="numpy"))
    assert "_run" in result

    def broken_figure(path):
        raise KeyboardInterrupt  # e.g. Ctrl-C while the last file is written

    with pytest.raises(KeyboardInterrupt):
        write_outputs(tmp_path, "traversal", dict(result), traversal.table(result), broken_figure)
    assert list(tmp_path.iterdir()) == []
    d = write_outputs(tmp_path, "traversal", result, traversal.table(result), lambda p: p.write_bytes(b"png"))
    assert {p.name for p in tmp_path.iterdir()} == {"traversal"}
    assert json.loads((d / "metrics.json").read_text())["counts"]["trials"] == 8


def test_any_network_run_makes_a_reportable_run_directory(tmp_path):
    from rankorder.reports import compare as compare_mod
    from rankorder.reports import report as report_mod

    net = small_network()
    r = backends.get("numpy").compile(net).run(40, stimulus(3, 40, 5))
    d = runs.save_run(tmp_path / "plain", r, seed=5)
    rec = json.loads((d / "run.json").read_text())
    assert rec["backend"] == "numpy" and rec["seed"] == 5 and "spikes.nix" in rec["files"]
    md, page = report_mod.report(runs.load_run(d))
    text = md.read_text()
    rows = {c[0]: c for c in ([x.strip() for x in line.strip("|").split("|")] for line in text.splitlines()
                              if line.startswith("| ") and "| lif |" in line or "| input |" in line)}
    for pop in ("a", "b", "in"):  # population | kind | size | spikes (total) | ...
        assert int(rows[pop][3].replace(" ", "")) == len(r.spikes[pop]) > 0
    assert "Temporal vs dense" not in text  # no task shape for a plain network: no dense baseline
    assert "none published" in text and page.read_text().count("data:image/png") == text.count("![")


def test_compare_finds_the_spike_another_backend_missed(tmp_path):
    import dataclasses

    from rankorder.reports import compare as compare_mod
    from rankorder.reports import report as report_mod

    net = small_network()
    ref = backends.get("numpy").compile(net).run(40, stimulus(3, 40, 6))
    spikes = dict(ref.spikes)
    dropped = tuple(spikes["b"][len(spikes["b"]) // 2])
    spikes["b"] = np.delete(spikes["b"], len(spikes["b"]) // 2, axis=0)
    other = dataclasses.replace(ref, spikes=spikes, backend="other", settings={"precision": "fixed"})
    a = runs.save_run(tmp_path / "ref", ref, seed=0)
    b = runs.save_run(tmp_path / "other", other, seed=0)
    md, _ = compare_mod.compare(runs.load_run(a), runs.load_run(b), tmp_path / "cmp")
    text = md.read_text()
    assert "`other`" in text and "precision" in text
    rows = {c[0]: c for c in ([x.strip() for x in line.strip("|").split("|")] for line in text.splitlines())
            if len(c) == 8 and c[0] in ("a", "b", "in")}  # the spike-set table
    assert rows["a"][4:6] == ["0", "0"] and rows["in"][4:6] == ["0", "0"]
    assert rows["b"][4:6] == ["1", "0"]
    assert rows["b"][7] == f"trial {dropped[0]}, step {dropped[1]}, neuron {dropped[2]}"


def test_baseline_operations_at_a_hand_counted_size():
    """k = 3 contacts, F = 4 features, C = 5 classes."""
    assert energy.dense_operations(3, 4, 5) == {"ac": 2 * 4 + 5 * 4, "mac": 5 * 4}
    assert energy.ordered_operations(3, 4, 5) == {"ac": 5 * 12, "mac": 5 * 12}
    assert energy.transition_operations(3, 4, 5) == {"ac": 5 * 16, "mac": 2 * 16 + 5 * 16}
