"""The benchmark scripts run and record what they claim (no timing is asserted: speed lives in benchmarks/)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def bench(tmp_path, script, *args, timeout=600):
    env = dict(os.environ, RANKORDER_BENCH_RESULTS=str(tmp_path), MPLCONFIGDIR=str(tmp_path / "mpl"))
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / script), *args], capture_output=True, text=True,
                         env=env, cwd=ROOT, timeout=timeout)
    assert out.returncode == 0, out.stderr[-2000:]
    return out


def test_scale_counts_the_networks_own_synapses(tmp_path):
    bench(tmp_path, "scale.py", "--backends", "numpy", "--features", "3", "4", "--classes", "2", "--train", "1",
          "--test", "1")
    data = json.loads((tmp_path / "scale.json").read_text())
    rows = data["points"]["numpy"]
    assert [(r["n_features"], r["n_classes"]) for r in rows] == [(3, 2), (4, 2)]
    for r in rows:
        assert r["ok"], r
        assert r["plastic_synapses"] == r["plastic_synapses_predicted"] == 2 * r["n_features"] ** 2 * 32
        assert r["train"]["runs"] == 2 and r["test"]["runs"] == 1
        assert r["train"]["synaptic_events"] > 0 and r["peak_rss_mib"] > 0
    assert data["fits"]["numpy"]["plastic_synapses_match_prediction"] is True
    assert (tmp_path / "scale.png").stat().st_size > 0


def test_scale_runs_merge_and_a_point_measured_alone_is_added(tmp_path):
    small = ("--backends", "numpy", "--classes", "2", "--train", "1", "--test", "1")
    bench(tmp_path, "scale.py", *small, "--features", "3")
    bench(tmp_path, "scale.py", *small, "--features", "4")  # keeps the F = 3 point
    out = bench(tmp_path, "scale.py", "--child", "--backend", "numpy", "--features", "5", "--classes", "2",
                "--train", "1", "--test", "1", "--test-limit", "1")
    (tmp_path / "point.txt").write_text(out.stdout)
    bench(tmp_path, "scale.py", "--add-point", str(tmp_path / "point.txt"), "--train", "1", "--test", "1")
    rows = json.loads((tmp_path / "scale.json").read_text())["points"]["numpy"]
    assert [(r["n_features"], r["n_classes"]) for r in rows] == [(3, 2), (4, 2), (5, 2)]
    assert [r["test_trials"] for r in rows] == [2, 2, 1]
    assert rows[2]["test"]["trial_steps"] == rows[2]["test"]["steps"]  # one test trial
    bad = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "scale.py"), "--add-point",
                          str(tmp_path / "point.txt"), "--train", "2", "--test", "1"], capture_output=True, text=True,
                         env=dict(os.environ, RANKORDER_BENCH_RESULTS=str(tmp_path)), cwd=ROOT, timeout=120)
    assert bad.returncode != 0 and "train/test 1/1" in bad.stderr


def test_stdp_reference_child_counts_events(tmp_path):
    out = bench(tmp_path, "stdp.py", "--child", "--variant", "reference", "--repeats", "1")
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert r["steps"] == 1000
    assert r["synaptic_events"] == r["pre_spikes"] * 1000  # all-to-all onto 1000 neurons
    assert 1000 < r["pre_spikes"] < 3000  # 100 inputs at 20 Hz for 1 s
    assert r["post_spikes"] > 0


@pytest.mark.slow
def test_stdp_brian2_models_give_the_reference_spikes(tmp_path):
    pytest.importorskip("brian2")
    bench(tmp_path, "stdp.py", "--repeats", "1", timeout=1200)
    data = json.loads((tmp_path / "stdp.json").read_text())
    for v in ("brian2_cpp_standalone", "brian2_numpy"):
        got = data["variants"][v]
        assert got["ok"], got
        assert got["same_input_spikes"] and got["same_output_spikes"], v
        assert got["max_weight_difference"] < 1e-12


def test_lava_points_beyond_the_machine_are_not_attempted(monkeypatch, tmp_path):
    """A scale point is skipped for Lava only on the figures lava_fit.py measured at that point."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import harness
    import scale

    parts = {c: scale.counts(64, c)["populations_predicted"] + scale.counts(64, c)["projections_predicted"]
             for c in (2, 77)}
    mem = {"host_pss_mib": 900.0, "workers": 135, "workers_pss_mib": 3000.0, "worker_pss_mib_median": 12.0,
           "worker_pss_mib_max": 700.0, "load_average": [20.0, 20.0, 20.0]}
    fit = {"populations": 87, "projections": 498, "copies": 1, "estimate_s": {"learning": 5000.0, "test": 9000.0},
           "workload": {"learning_steps": 66374, "test_trials": 154, "test_trial_steps": 4239},
           "graphs": {"learning": {"processes": 66, "s_per_step": 0.075, "memory_after": mem},
                      "test": {"processes": 66, "s_per_step": 0.02, "memory_after": mem}}}
    assert parts[77] == 87 + 498
    path = tmp_path / "fit.json"
    path.write_text(json.dumps(fit))
    monkeypatch.setattr(harness, "LAVA_FIT", path)
    monkeypatch.setattr(harness, "_available_mib", lambda: 20 * 1024.0)
    assert harness.not_attempted("lava", parts[2]) is None  # not the measured point
    why = harness.not_attempted("lava", parts[77])
    assert why.startswith("not attempted") and "66 Lava processes" in why and "75 ms per learning step" in why
    assert "about 4 h" in why
    assert harness.not_attempted("numpy", parts[77]) is None
    fit["estimate_s"] = {"learning": 3000.0, "test": 3000.0}  # within the budget and the memory: attempted
    path.write_text(json.dumps(fit))
    assert harness.not_attempted("lava", parts[77]) is None
    monkeypatch.setattr(harness, "_available_mib", lambda: 4000.0)  # 3.8 GiB for the tree > 0.8 of 3.9 GiB
    assert "over 0.8 of the 3.9 GiB available" in harness.not_attempted("lava", parts[77])


def test_energy_scale_prices_the_network_and_every_dense_baseline(tmp_path):
    bench(tmp_path, "energy_scale.py", "--features", "3", "--classes", "2", "--train", "1", "--test-trials", "2")
    data = json.loads((tmp_path / "energy_scale.json").read_text())
    (r,) = data["points"]
    assert (r["n_features"], r["n_classes"], r["test_trials"]) == (3, 2, 2)
    names = set(r["pj_per_inference"]["network"])
    assert {"spinnaker1_system", "spinnaker1_incremental", "loihi", "truenorth", "cpu_dense"} <= names
    # the baselines' arithmetic at k = 3, F = 3, C = 2 on the CPU profile: MAC 4.6 pJ, AC 0.9 pJ
    assert r["pj_per_inference"]["dense"]["cpu_dense"] == pytest.approx(6 * 4.6 + 12 * 0.9)
    assert r["pj_per_inference"]["transition"]["cpu_dense"] == pytest.approx((2 * 9 + 2 * 9) * 4.6 + 2 * 9 * 0.9)
    ratio = r["pj_per_inference"]["network"]["spinnaker1_system"] / r["pj_per_inference"]["network"]["spinnaker1_incremental"]
    assert ratio == pytest.approx(5.9e6 / 8e3)  # both price synaptic events only
    assert (tmp_path / "energy_scale.png").stat().st_size > 0
    # memory: dense reads 9 input and 6 centroid words, transition 9 and 18, all from 8 KB at 5 pJ a word
    mem = r["pj_per_inference_with_memory"]
    assert mem["dense"]["cpu_dense"] == pytest.approx(6 * 4.6 + 12 * 0.9 + 15 * 5.0)
    assert mem["transition"]["cpu_dense"] == pytest.approx((2 * 9 + 2 * 9) * 4.6 + 2 * 9 * 0.9 + 27 * 5.0)
    assert mem["network"]["truenorth"] == r["pj_per_inference"]["network"]["truenorth"]  # on-chip memory included
    assert mem["network"]["cpu_dense"] > r["pj_per_inference"]["network"]["cpu_dense"]
    # accuracies on this run's own test (no scale.json here), matched within one point, and both ratios
    test = r["accuracy_matched_test"]
    assert (test["source"], test["n"], test["network"]) == ("this run", 2, r["accuracy"])
    for b in ("dense", "ordered", "transition"):
        assert r["matched"][b] == (abs(test["network"] - test[b]) <= 0.01)
        q = r["ratio_network_over_baseline"]["truenorth"][b]
        assert q["without_memory"] == pytest.approx(r["pj_per_inference"]["network"]["truenorth"]
                                                    / r["pj_per_inference"][b]["cpu_dense"])
        assert q["with_memory"] == pytest.approx(mem["network"]["truenorth"] / mem[b]["cpu_dense"])
        assert q["matched"] == r["matched"][b]
    assert data["matched_points"]["dense"] == ([[3, 2]] if r["matched"]["dense"] else [])


def test_energy_scale_matches_accuracy_on_the_largest_committed_test(tmp_path):
    """--reprice: scale.json's test of the point (4 traversals against this run's 2) is the one compared, with the
    baselines rerun on its traversals; a network 1.5 points below a perfect baseline is unmatched, 1 point is not."""
    bench(tmp_path, "energy_scale.py", "--features", "3", "--classes", "2", "--train", "1", "--test-trials", "2")
    scale = {"train_per_class": 1, "seed": 0, "sigma": 0.05,
             "points": {"numpy": [{"n_features": 3, "n_classes": 2, "ok": True, "accuracy": 0.985, "test_trials": 4,
                                   "train_per_class": 1, "test_per_class": 2}]}}
    (tmp_path / "scale.json").write_text(json.dumps(scale))
    bench(tmp_path, "energy_scale.py", "--reprice")
    (r,) = json.loads((tmp_path / "energy_scale.json").read_text())["points"]
    test = r["accuracy_matched_test"]
    assert test["n"] == 4 and test["network"] == 0.985 and test["source"].startswith("scale.json")
    perfect = [b for b in ("dense", "ordered", "transition") if test[b] == 1.0]
    assert perfect and not any(r["matched"][b] for b in perfect)
    scale["points"]["numpy"][0]["accuracy"] = 0.99
    (tmp_path / "scale.json").write_text(json.dumps(scale))
    bench(tmp_path, "energy_scale.py", "--reprice")
    (r,) = json.loads((tmp_path / "energy_scale.json").read_text())["points"]
    assert all(r["matched"][b] for b in perfect)


def test_sparse_projection_runs_a_one_to_one_network_with_dense_views_refused(tmp_path):
    bench(tmp_path, "sparse_projection.py", "--neurons", "20000", "--steps", "5")
    r = json.loads((tmp_path / "sparse_projection.json").read_text())["result"]
    assert r["ok"] and r["spikes_as_expected"] and r["spikes"] == {"a": 20, "b": 10}
    assert r["synapses"] == 40000 and set(r["stages"]) == {"build", "save", "load", "compile", "run"}


def test_predictions_records_the_command_and_its_accuracies(tmp_path):
    bench(tmp_path, "predictions.py", "h3", "--task", "synthetic", "--seeds", "2", "--method", "temporal,dense")
    d = json.loads((tmp_path / "predictions" / "h3-synthetic-seeds-2-method-temporal_dense.json").read_text())
    assert d["command"] == "rankorder experiment h3 --task synthetic --seeds 2 --method temporal,dense --json"
    assert d["cpu_s"] > 0 and d["seeds"] == 2 and d["result"]["methods"] == ["temporal", "dense"]
    got = {(e["method"], e["perturbation"]["arrangements"]): (e["accuracy"], e["n"]) for e in d["accuracies"]}
    row = d["result"]["rows"][0]
    assert got == {(m, arr): (row[m][key]["mean"], 2) for m in ("temporal", "dense")
                   for arr, key in (("held out", "accuracy"), ("seen", "seen_accuracy"))}


def test_cpu_counts_a_live_child_once(tmp_path):
    """benchmarks/harness.py's CPU seconds count a child still running (Brian2's standalone binary lives as long
    as its compiled network), and count it once after it is waited for."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import harness

    burn = "import sys\nx = 0\nfor i in range(3_000_000): x += i\nprint(1, flush=True)\nsys.stdin.read()"
    before = harness._cpu()
    p = subprocess.Popen([sys.executable, "-c", burn], stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    p.stdout.readline()
    live = harness._cpu() - before
    p.stdin.close()
    p.wait()
    p.stdout.close()
    done = harness._cpu() - before
    assert live >= 0.05  # the child's loop, while it runs
    assert abs(done - live) < 0.05 + 0.5 * live  # waited for: moved to RUSAGE_CHILDREN, not counted twice
