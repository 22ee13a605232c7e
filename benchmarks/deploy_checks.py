"""What the SpiNNaker bundle and the NIR graph do outside rankorder: writes benchmarks/results/deploy_checks.json.

- SpiNNaker: a traversal network trained on the reference, exported with ``export --target spinnaker``
  (no board mapping), its ``run_spinnaker.py --simulator nest`` agreement with the reference: as exported,
  with the pulse-ending ``.tail`` projections removed from data/network.json, with noisier example
  traversals (sigma 0.15, where the reference itself errs), and with the integrators' membrane stand-in
  (the ``spinnaker`` profile's slow tau_m) set to 2^15 dt; and the wall time of each;
- NIR: spyx 0.1.20 (``from_nir``) on exported graphs against the reference: the traversal network's input
  chain, and a 4 -> 3 -> 2 chain of fractional decays (total spikes and first-spike agreement per neuron);
- NIR, the whole graph: the trained traversal network's inference graph (``--nir-profile snntorch`` / ``spyx``)
  run whole on snntorch 1.0.0 and spyx 0.1.20, each row of rankorder.deploy.nir.declared graded
  (rankorder.conformance.foreign), spikes per population and decisions. This part alone, in about a minute,
  into benchmarks/results/nir_foreign.json:

    python benchmarks/deploy_checks.py --nir-foreign

- Loihi 2 on-chip learning (``loihi2_learning``): the trained traversal network's run directory exported with
  ``rankorder export --target loihi2``, then ``python B/load_bundle.py B --learn --stimulus S --out W`` on one
  training trial per class (``--train`` noisy traversals of each object, the bundle's training schedule), against
  the ``lava`` backend's and the reference's fixed-point training with the same seed (the rule's ``rng_seed``):
  ``bit_identical`` with the lava backend, and the mean signed weight difference from the reference in mantissa
  steps.

    python benchmarks/deploy_checks.py                          # every section
    python benchmarks/deploy_checks.py --only loihi2_learning   # that section, merged into the file
"""

from __future__ import annotations

import copy
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402

from rankorder.backends.numpy import BACKEND as REFERENCE  # noqa: E402
from rankorder.backends.pynn import translation as tr  # noqa: E402
from rankorder.deploy import nir as dnir  # noqa: E402
from rankorder.deploy import spinnaker  # noqa: E402
from rankorder.deploy.spinnaker.alpha_bound import alpha_bounds  # noqa: E402
from rankorder.deploy.spinnaker.voltage_scale import voltage_scales  # noqa: E402
from rankorder.conformance.scenarios import trained_example  # noqa: E402
from rankorder.synthetic import NOISE_SIGMA, TRAVERSAL_OBJECTS, example_traversals  # noqa: E402
from rankorder.model import LIF, Network, Projection, SpikeInput  # noqa: E402
from rankorder.traversal import test_stimulus  # noqa: E402


def trained_traversal(seed: int = 0):
    net, test_x, _ = trained_example(train=50, test=20, seed=seed)
    return net, test_x


#: an integrator's membrane stand-in to compare with the spinnaker profile's slow one (2^15 dt: 1 - 2^-15 per
#: step, one s16.15 step below 1, still within sPyNNaker's |x| < 65536 for dt = 1 ms)
SLOW_MEM_ALT = 2.0 ** 15


def without_pulse_tails(data: dict) -> None:
    data["projections"] = [p for p in data["projections"] if "tail_of" not in p]


def slower_integrators(data: dict) -> None:
    """tau_m of the populations on the profile's slow stand-in -> SLOW_MEM_ALT dt, weights rescaled by 1 / P21,
    and their voltage scale raised as far as the longer tau_m's alpha bound needs (the script refuses it else)."""
    dt = data["dt_ms"]
    slow, alt = data["profile"]["slow_mem"] * dt, SLOW_MEM_ALT * dt
    scale = {}
    for p in data["populations"]:
        q = p["params"]
        if abs(q["tau_m"] - slow) < 1e-9:
            scale[p["name"]] = tr.p21(slow, q["tau_syn_E"], dt) / tr.p21(alt, q["tau_syn_E"], dt)
            q["tau_m"] = alt
    for pr in data["projections"]:
        if pr["post"] in scale:
            pr["connections"] = [[a, b, w * scale[pr["post"]], d] for a, b, w, d in pr["connections"]]
    more = voltage_scales(data)  # on top of the exported scales: every voltage of the bound is linear in 1/s
    for p in data["populations"]:
        k, q = more[p["name"]], p["params"]
        if k > 1:
            p["v_scale"] *= k
            q.update(cm=q["cm"] * k, v_thresh=(np.asarray(q["v_thresh"]) / k).tolist())


def spinnaker_on_nest(net) -> dict:
    out = {}
    default = NOISE_SIGMA
    for edit, sigma, key in ((None, default, "as_exported"), (without_pulse_tails, default, "pulse_tails_removed"),
                             (None, 0.15, "as_exported_noise_0.15"),
                             (slower_integrators, default, "integrators_tau_m_2^15_dt"),
                             (slower_integrators, 0.15, "integrators_tau_m_2^15_dt_noise_0.15")):
        with tempfile.TemporaryDirectory() as d:
            b = Path(d)
            features, labels = example_traversals(2, sigma=sigma)
            spinnaker.export(net, b, map_board=False, examples=(*test_stimulus(net, features), labels))
            f = b / "data" / "network.json"
            data = json.loads(f.read_text())
            if edit is not None:
                edit(data)
                f.write_text(json.dumps(data))
            t = time.perf_counter()
            p = subprocess.run([sys.executable, str(b / spinnaker.SCRIPT), "--simulator", "nest"], cwd=b,
                               capture_output=True, text=True, timeout=900)
            wall = time.perf_counter() - t
            if p.returncode != 0:
                raise SystemExit(p.stderr[-2000:])
            r = json.loads((b / "results-nest.json").read_text())
            stim = json.loads((b / "data" / "stimulus.json").read_text())
            labels = [t["label"].startswith(TRAVERSAL_OBJECTS[1].name) for t in stim["trials"]]
            out[key] = {
                "differing_trials": [race(net, stim, r, k) for k, (x, y) in
                                     enumerate(zip(r["decisions"], r["reference_decisions"])) if x != y],
                "noise_sigma": sigma, "trials": len(r["decisions"]), "agreement": r["agreement"],
                "reference_accuracy": float(np.mean(np.array(r["reference_decisions"]) == np.array(labels, int))),
                "wall_s": round(wall, 2), "voltage_scales": voltage_scales(data),
                "decisions": r["decisions"], "reference_decisions": r["reference_decisions"]}
    return out


def voltage_scales(data: dict) -> dict:
    """The populations on a voltage scale s > 1: s, the alpha bound at s (mV) and V's s16.15 step / v_thresh."""
    out = {}
    for b in alpha_bounds(data):
        s = next(p["v_scale"] for p in data["populations"] if p["name"] == b["population"])
        if s > 1:
            row = out.setdefault(b["population"], {"v_scale": s, "alpha_bound_mV": 0.0,
                                                   "v_step_of_threshold": b["v_step_of_threshold"]})
            row["alpha_bound_mV"] = round(max(row["alpha_bound_mV"], abs(b["alpha_mV"]), abs(b["alpha_minus_v_mV"])),
                                          1)
    return out


def race(net, stim, res, k) -> dict:
    """Trial k of a bundle: the accumulators' first spikes and the detectors' spike counts, reference and NEST."""
    dt, steps = net.dt * 1e3, stim["steps"]
    rasters = {}
    for name, trains in stim["trials"][k]["spike_times"].items():
        a = np.zeros((1, steps, len(trains)), dtype=bool)
        for n, times in enumerate(trains):
            a[0, [int(round(t / dt)) - spinnaker.T0 for t in times], n] = True
        rasters[name] = a
    ref = REFERENCE.compile(net).run(steps, rasters)
    acc = ref.raster("accumulator")[0]
    nest = res["trials"][k]["spikes"]
    n_cls = acc.shape[1]
    return {"trial": k, "reference_accumulator_first_spike": [int(acc[:, c].argmax()) if acc[:, c].any() else None
                                                              for c in range(n_cls)],
            "nest_accumulator_first_spike": [min(st) if st else None for st in nest["accumulator"]],
            "reference_detector_spikes": [int(ref.raster(f"detect_{c}").sum()) for c in range(n_cls)],
            "nest_detector_spikes": [sum(len(st) for st in nest[f"detect_{c}"]) for c in range(n_cls)]}


def run_spyx(graph, raster, dt):
    import jax.numpy as jnp
    import spyx.nir

    x = jnp.asarray(raster, dtype=jnp.float32)
    snn, params = spyx.nir.from_nir(copy.deepcopy(graph), x, dt)
    return np.asarray(snn.apply(params, x)[0]) > 0


def chain(graph, first_input, nodes):
    import nir

    sub = {"input": graph.nodes[first_input], **{n: graph.nodes[n] for n in nodes}}
    sub["output"] = nir.Output(output_type={"output": np.array([np.asarray(graph.nodes[nodes[-1]].v_threshold).size])})
    path = ["input", *nodes, "output"]
    return nir.NIRGraph(nodes=sub, edges=list(zip(path[:-1], path[1:])))


def emulate(net, raster, reset: str) -> np.ndarray:
    """spyx's CuBaLIF equations (spike from the previous V, current before voltage) on the exported fields, for a
    chain; ``reset`` "spyx" subtracts the threshold as spyx does, "zero" resets to v_reset = 0 as NIR says."""
    from rankorder.deploy.nir.encoding import NO_DECAY

    cur = raster.astype(float)
    for p, pr in zip(net.populations, net.projections):
        a, b = 1 - max(p.du, NO_DECAY), 1 - max(p.dv, NO_DECAY)
        V = np.zeros((cur.shape[0], p.size))
        current = np.zeros_like(V)
        out = np.zeros((cur.shape[0], cur.shape[1], p.size))
        for k in range(cur.shape[1]):
            s = (V > p.vth).astype(float)
            out[:, k] = s
            current = a * current + cur[:, k] @ pr.signed_weights
            V = b * (V - s * p.vth) + current - s * p.vth if reset == "spyx" else b * np.where(s > 0, 0, V) + current
        cur = out
    return cur > 0


def first(r):
    return np.where(r.any(axis=1), r.argmax(axis=1), -1)


def nir_on_spyx(net, test_x) -> dict:
    stim, steps = test_stimulus(net, test_x)
    ref = REFERENCE.compile(net).run(steps, stim).raster("features")
    got = run_spyx(chain(dnir.to_graph(net), "input_contacts", ["relay", "features"]), stim["contacts"], net.dt)
    out = {"traversal_input_chain": {"trials": len(test_x), "reference_spikes": int(ref.sum()),
                                     "spyx_spikes": int(got.sum()), "mismatched_spikes": int((ref != got).sum())}}
    rows = []
    rng = np.random.default_rng(1)
    for du, dv in [(1.0, 1.0), (0.5, 0.2), (0.3, 0.1), (0.0, 1.0)]:
        chain_net = Network((LIF("a", 3, du=du, dv=dv, vth=1.0), LIF("b", 2, du=du, dv=dv, vth=1.0)),
                            (SpikeInput("in", 4),),
                            (Projection("p1", "in", "a", "all_to_all", rng.uniform(0.5, 1.5, (4, 3))),
                             Projection("p2", "a", "b", "all_to_all", rng.uniform(0.5, 1.5, (3, 2)))))
        raster = rng.random((3, 200, 4)) < 0.15
        res = REFERENCE.compile(chain_net).run(200, {"in": raster})
        g = dnir.to_graph(chain_net)
        got_a = run_spyx(chain(g, "input", ["p1", "a"]), raster, chain_net.dt)
        got_b = run_spyx(chain(g, "input", ["p1", "a", "p2", "b"]), raster, chain_net.dt)
        rows.append({"du": du, "dv": dv, "reference_spikes_b": int(res.raster("b").sum()),
                     "spyx_spikes_b": int(got_b.sum()),
                     "first_layer_first_spikes_equal": bool(np.array_equal(first(got_a), first(res.raster("a")))),
                     "first_layer_spikes_reference": int(res.raster("a").sum()),
                     "first_layer_spikes_spyx": int(got_a.sum()),
                     "spyx_equals_its_equations_emulated": bool(np.array_equal(got_b, emulate(chain_net, raster,
                                                                                                "spyx"))),
                     "same_equations_reset_to_zero_equal_reference": bool(np.array_equal(
                         emulate(chain_net, raster, "zero"), res.raster("b")))})
    out["chain_4_3_2"] = rows
    return out


def versions() -> dict:
    from importlib.metadata import version

    from rankorder.deploy.nir import consumers

    out = {k: version(k) for k in ("spyx", "jax", "nir")}
    try:
        py = consumers.interpreter("snntorch")
    except Exception as e:  # noqa: BLE001 - reported, not fatal
        return {**out, "snntorch": str(e)}
    p = subprocess.run([py, "-c", "from importlib.metadata import version as v; "
                        "print(v('snntorch'), v('nirtorch'), v('torch'), v('nir'))"], capture_output=True, text=True)
    sn, nt, torch, nir_torch_side = p.stdout.split()
    return {**out, "snntorch": sn, "nirtorch": nt, "torch": torch, "nir_in_snntorch_env": nir_torch_side}


def nir_foreign() -> dict:
    """Every foreign row on the whole traversal inference graph: its grade, claims, spikes per population."""
    from rankorder.conformance import foreign
    from rankorder.deploy.nir import profiles
    from rankorder.deploy.nir.declared import ROWS

    net, steps, stim = foreign.traversal_inference()
    ref = REFERENCE.compile(net).run(steps, stim)
    blocks = profiles.layout(net)
    rows = []
    for row in ROWS:
        cell = foreign.cell(row, (net, steps, stim))
        err = cell.errors
        rows.append({"row": row.to_json(), "grade": cell.grade, "ok": cell.ok, "seconds": round(cell.seconds, 1),
                     "claims": err.get("claims"), "decisions_equal": err.get("decisions_equal"),
                     "spikes_missing_extra_by_population": err.get("spikes_by_population"),
                     "reason": cell.reason})
    return {"scenario": foreign.SCENARIO, "trials": ref.trials, "steps": steps,
            "graph": {"neurons": sum(s for _, s in blocks.values()), "blocks": len(blocks),
                      "populations": len(net.populations), "projections": len(net.projections)},
            "reference_spikes_by_population": {k: int(len(v)) for k, v in ref.spikes.items()},
            "reference_decisions": ref.decisions().tolist(), "versions": versions(), "rows": rows}


def _counts(raster: np.ndarray) -> list[int]:
    return [int(r.sum()) for r in raster]


def loihi2_learning(net, train: int = 1, seed: int = 0, data_seed: int = 0, bundle_dir=None) -> dict:
    """The bundle's on-chip training of ``net`` (trained) against the lava backend's and the reference's."""
    from rankorder import backends
    from rankorder.synthetic import dataset
    from rankorder.runs import write_network
    from rankorder.traversal import params_of, teacher_bias, training_stimulus

    classes = params_of(net).n_classes
    x, y = dataset(TRAVERSAL_OBJECTS, 0.05, train, np.random.default_rng(data_seed), "feature")
    runs = [training_stimulus(net, x[y == c]) for c in range(classes)]
    steps = runs[0][1]
    assert all(st == steps for _, st in runs)
    stim = {k: np.concatenate([r[0][k] for r in runs]) for k in runs[0][0]}
    with tempfile.TemporaryDirectory(dir=bundle_dir) as d:
        d = Path(d)
        write_network(d / "run", net)
        env = {**__import__("os").environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1] / "src")}
        p = subprocess.run([sys.executable, "-m", "rankorder", "export", "--target", "loihi2", str(d / "run"),
                            "--out", str(d / "B")], capture_output=True, text=True, env=env)
        if p.returncode:
            raise SystemExit(p.stderr)
        manifest = json.loads((d / "B" / "manifest.json").read_text())
        np.savez(d / "S.npz", **stim)
        t = time.perf_counter()
        p = subprocess.run([sys.executable, str(d / "B" / "load_bundle.py"), str(d / "B"), "--learn", "--stimulus",
                            str(d / "S.npz"), "--out", str(d / "W.npz")], capture_output=True, text=True, cwd=d)
        loader_s = time.perf_counter() - t
        if p.returncode:
            raise SystemExit(p.stderr[-3000:])
        got = dict(np.load(d / "W.npz"))
    sides = {}
    for name in ("lava", "numpy"):
        c = backends.get(name).compile(net, precision="fixed", seed=seed)
        t = time.perf_counter()
        try:
            results = [c.run(st, s_, learning=True, bias=teacher_bias(net, k)) for k, (s_, st) in enumerate(runs)]
        finally:
            getattr(c, "close", lambda: None)()
        q = c.quantised
        sides[name] = {"seconds": round(time.perf_counter() - t, 2), "results": results,
                       "weights": {pr.name: q.weights_to_lava(pr.name, c.weights[pr.name]).T
                                   for pr in net.plastic_projections}}
    start = {e["name"]: np.asarray(e["weights"]) for e in manifest["graph"]["projections"]}
    out = {"network": "traversal_network(3, 2), trained on the reference (trained_example(50, 20, 0))",
           "train_per_object": train, "seed": seed, "data_seed": data_seed, "trials": classes, "steps": steps,
           "command": "python B/load_bundle.py B --learn --stimulus S.npz --out W.npz",
           "schedule": {"order": manifest["training"]["order"],
                        "phases": {ph["name"]: sorted(ph["bias"]) for ph in manifest["training"]["phases"]}},
           "w_max_mantissa": {e["name"]: e["learning"]["w_max"] for e in manifest["graph"]["projections"]
                              if e["learning"]},
           "seconds": {"loader": round(loader_s, 2), "lava": sides["lava"]["seconds"],
                       "reference": sides["numpy"]["seconds"]},
           "spikes_per_trial": {}, "projections": {}}
    for pop in net.populations:
        out["spikes_per_trial"][pop.name] = {
            "loader": _counts(got[pop.name]),
            "lava": [int(r.raster(pop.name).sum()) for r in sides["lava"]["results"]],
            "reference": [int(r.raster(pop.name).sum()) for r in sides["numpy"]["results"]]}
    out["spikes_equal"] = {
        side: all(np.array_equal(got[pop.name][k], sides[side]["results"][k].raster(pop.name)[0])
                  for pop in net.populations for k in range(classes)) for side in ("lava", "numpy")}
    for pr in net.plastic_projections:
        w = got[f"weights:{pr.name}"]
        ref = sides["numpy"]["weights"][pr.name]
        diff = (w - ref).astype(float)
        out["projections"][pr.name] = {
            "weights": int(w.size), "changed_on_chip": int((w != start[pr.name]).sum()),
            "bit_identical": bool(np.array_equal(w, sides["lava"]["weights"][pr.name])),
            "differ_from_reference": int((diff != 0).sum()),
            "mean_signed_diff_steps": float(diff.mean()), "mean_abs_diff_steps": float(np.abs(diff).mean()),
            "at_w_max": int((w == out["w_max_mantissa"][pr.name]).sum())}
    out["bit_identical"] = all(v["bit_identical"] for v in out["projections"].values())
    out["mean_signed_diff_steps"] = max((v["mean_signed_diff_steps"] for v in out["projections"].values()),
                                        key=abs)
    return out


SECTIONS = ("spinnaker_bundle_on_nest", "nir_on_spyx", "nir_whole_graph", "loihi2_learning")


def main(argv=None) -> None:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=SECTIONS, action="append", help="run only these sections and merge them "
                    "into the existing file")
    ap.add_argument("--train", type=int, default=1, help="loihi2_learning: noisy traversals per object")
    ap.add_argument("--nir-foreign", action="store_true", help="only the foreign NIR rows, into nir_foreign.json")
    a = ap.parse_args(argv)
    if a.nir_foreign:
        result = {"machine": common.machine(), "command": "python benchmarks/deploy_checks.py --nir-foreign",
                  "nir_whole_graph": nir_foreign()}
        path = common.RESULTS / "nir_foreign.json"
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(json.dumps(result, indent=1) + "\n")
        tmp.replace(path)
        print(json.dumps(result["nir_whole_graph"]["rows"], indent=1)[:3000])
        print(f"wrote {path}")
        return
    net, test_x = trained_traversal()
    run = {"spinnaker_bundle_on_nest": lambda: spinnaker_on_nest(net), "nir_on_spyx": lambda: nir_on_spyx(net, test_x),
           "nir_whole_graph": nir_foreign,
           "loihi2_learning": lambda: loihi2_learning(net, train=a.train)}
    common.RESULTS.mkdir(parents=True, exist_ok=True)
    path = common.RESULTS / "deploy_checks.json"
    result = json.loads(path.read_text()) if a.only and path.exists() else {"machine": common.machine()}
    for key in a.only or SECTIONS:
        result[key] = run[key]()
        if a.only:  # measured apart from the file's other sections
            result[key]["machine"] = common.machine()
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(result, indent=1) + "\n")
    tmp.replace(path)
    print(json.dumps({k: v for k, v in result.items() if k != "machine"}, indent=1)[:3000])
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
