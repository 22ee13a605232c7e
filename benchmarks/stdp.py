"""The classic STDP benchmark: 100 Poisson inputs at 20 Hz -> 1000 LIF, 100k plastic synapses, 1 s.

Measured side by side in one run, each in its own process: the NumPy
reference (rankorder.backends.numpy), Brian2 cpp_standalone and Brian2's
numpy target. The Brian2 model is written here, directly, with the same
discrete semantics (docs/semantics.md): per step, u = u (1 - du) + a_in,
v = v (1 - dv) + u + bias, spike if v > vth, reset v; a spike reaches a_in in
the next step; traces x = x dx + s_pre, y = y dy + s_post, then
W = clip(W + A+ x s_post - A- s_pre y). Every variant gets the same input
raster and initial weights, and the script checks that the spikes agree.

    python benchmarks/stdp.py            # writes benchmarks/results/stdp.json and stdp.png
"""

from __future__ import annotations

import argparse
import shutil
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402

N_IN, N_OUT, RATE, DURATION, DT = 100, 1000, 20.0, 1.0, 0.001
TAU_SYN, TAU_MEM, VTH, W_MAX = 0.005, 0.020, 1.0, 0.01
A_PLUS, A_MINUS, TAU_PRE, TAU_POST = 0.01 * W_MAX, 0.0105 * W_MAX, 0.020, 0.020
SEED = 2026
STEPS = int(round(DURATION / DT))
VARIANTS = ("reference", "brian2_cpp_standalone", "brian2_numpy")


def inputs():
    """The shared input raster (steps, 100) and initial weights (100, 1000)."""
    rng = np.random.default_rng(SEED)
    raster = rng.random((STEPS, N_IN)) < RATE * DT
    w0 = rng.uniform(0.0, W_MAX, (N_IN, N_OUT))
    return raster, w0


def network(w0):
    from rankorder.model import LIF, STDP, Network, Projection, SpikeInput

    stdp = STDP(A_plus=A_PLUS, A_minus=A_MINUS, tau_plus=TAU_PRE, tau_minus=TAU_POST, w_min=0.0, w_max=W_MAX)
    return Network((LIF.from_time_constants("neurons", N_OUT, TAU_SYN, TAU_MEM, DT, VTH),), (SpikeInput("poisson", N_IN),),
                   (Projection("stdp", "poisson", "neurons", "all_to_all", w0, plasticity=stdp),), dt=DT,
                   name="stdp_benchmark")


def run_reference(repeats: int) -> dict:
    from rankorder.backends.numpy import BACKEND

    raster, w0 = inputs()
    stim = {"poisson": raster[None]}
    best = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        net = network(w0)
        compiled, t_compile, _ = common.timed(BACKEND.compile, net)
        result, t_run, c_run = common.timed(compiled.run, STEPS, stim, learning=True)
        total = time.perf_counter() - t0
        if best is None or t_run < best["run_s"]:
            best = {"run_s": t_run, "run_cpu_s": c_run, "compile_s": t_compile, "total_s": total,
                    "result": result, "weights": compiled.weights["stdp"]}
    r = best.pop("result")
    w = best.pop("weights")
    save_spikes("reference", r.spikes["poisson"][:, 1:], r.spikes["neurons"][:, 1:], w)
    return {**best, "pre_spikes": len(r.spikes["poisson"]), "post_spikes": len(r.spikes["neurons"]),
            "synaptic_events": common.synaptic_events(net, r)}


def brian2_model(b2, raster, w0):
    """The same network in Brian2: discrete updates written out, traces on the neurons, STDP per event."""
    b2.defaultclock.dt = DT * b2.second
    ref = network(w0)  # the reference's own constants, to the last bit
    lif, rule = ref.populations[0], ref.projections[0].plasticity
    keep_u, keep_v = 1.0 - lif.du, 1.0 - lif.dv
    dx, dy = rule.trace_decay(DT)
    ns = dict(keep_u=keep_u, keep_v=keep_v, vth=VTH, dx=dx, dy=dy, Aplus=A_PLUS, Aminus=A_MINUS, wmin=0.0,
              wmax=W_MAX)
    stim = b2.TimedArray(raster.astype(float), dt=DT * b2.second)
    ns["stim"] = stim
    inp = b2.NeuronGroup(N_IN, "x : 1\nspk : 1", threshold="spk > 0.5", namespace=ns, name="poisson")
    inp.run_regularly("spk = stim(t, i)\nx = x*dx + spk", when="groups")
    out = b2.NeuronGroup(N_OUT, "u : 1\nv : 1\na_in : 1\ny : 1\nspk : 1", threshold="v > vth", reset="v = 0",
                         namespace=ns, name="neurons")
    # one statement per rounding step, so code generation cannot reassociate a sum
    out.run_regularly("u = u*keep_u + a_in\na_in = 0\nv = v*keep_v + u\nspk = int(v > vth)\ny = y*dy + spk",
                      when="groups")
    syn = b2.Synapses(inp, out, "w : 1", namespace=ns, name="stdp",
                      on_pre="a_in_post += w\n"
                             "dw = Aplus*x_pre*spk_post - Aminus*y_post\n"
                             "w = clip(w + dw, wmin, wmax)",
                      # columns of post spikes, except the rows of this step's pre spikes (done by on_pre)
                      on_post="dwp = Aplus*x_pre - Aminus*spk_pre*y_post\n"
                              "w = spk_pre*w + (1 - spk_pre)*clip(w + dwp, wmin, wmax)")
    syn.connect(i=np.repeat(np.arange(N_IN), N_OUT), j=np.tile(np.arange(N_OUT), N_IN))  # row-major: w0.ravel()
    syn.w = w0.ravel()
    mon_in, mon_out = b2.SpikeMonitor(inp), b2.SpikeMonitor(out)
    return b2.Network(inp, out, syn, mon_in, mon_out), syn, mon_in, mon_out


def _b2_outputs(syn, mon_in, mon_out):
    w = np.zeros((N_IN, N_OUT))
    w[np.asarray(syn.i[:]), np.asarray(syn.j[:])] = np.asarray(syn.w[:])
    pre = np.stack([np.rint(np.asarray(mon_in.t[:]) / DT), np.asarray(mon_in.i[:])], axis=1).astype(np.int64)
    post = np.stack([np.rint(np.asarray(mon_out.t[:]) / DT), np.asarray(mon_out.i[:])], axis=1).astype(np.int64)
    return pre, post, w


def run_brian2_numpy(repeats: int) -> dict:
    import brian2 as b2

    b2.prefs.codegen.target = "numpy"
    raster, w0 = inputs()
    best = None
    for _ in range(repeats):
        b2.start_scope()
        t0 = time.perf_counter()
        net, syn, mon_in, mon_out = brian2_model(b2, raster, w0)
        t_build = time.perf_counter() - t0
        _, t_run, c_run = common.timed(net.run, DURATION * b2.second)
        total = time.perf_counter() - t0
        if best is None or t_run < best["run_s"]:
            pre, post, w = _b2_outputs(syn, mon_in, mon_out)
            best = {"run_s": t_run, "run_cpu_s": c_run, "compile_s": t_build, "total_s": total}
    save_spikes("brian2_numpy", pre, post, w)
    return {**best, "pre_spikes": len(pre), "post_spikes": len(post), "synaptic_events": len(pre) * N_OUT}


def run_brian2_cpp(repeats: int) -> dict:
    import brian2 as b2

    directory = common.CACHE / "brian2_stdp_standalone"
    shutil.rmtree(directory, ignore_errors=True)  # a fresh build: "including compile" means all of it
    raster, w0 = inputs()
    t0 = time.perf_counter()
    b2.set_device("cpp_standalone", directory=str(directory), build_on_run=False)
    net, syn, mon_in, mon_out = brian2_model(b2, raster, w0)
    net.run(DURATION * b2.second)
    b2.device.build(directory=str(directory), compile=True, run=True, with_output=False)
    total = time.perf_counter() - t0
    first_run = float(b2.device._last_run_time)
    pre, post, w = _b2_outputs(syn, mon_in, mon_out)
    save_spikes("brian2_cpp_standalone", pre, post, w)
    runs, walls, cpus, peaks = [first_run], [], [], []
    for _ in range(repeats - 1):  # the binary again, from its initial state
        c = _children_cpu()
        wall, peak = common.run_sampled(["./main"], directory)
        walls.append(wall)
        peaks.append(peak)
        cpus.append(_children_cpu() - c)
        info = (directory / "results" / "last_run_info.txt").read_text().split()
        runs.append(float(info[0]))
    return {"run_s": min(runs), "run_s_all": runs, "binary_process_wall_s": min(walls) if walls else None,
            "binary_process_cpu_s": min(cpus) if cpus else None,
            "binary_peak_rss_mib": max([p for p in peaks if p] or [None]),
            "total_s": total, "compile_s": total - first_run, "pre_spikes": len(pre), "post_spikes": len(post),
            "synaptic_events": len(pre) * N_OUT}


def _children_cpu() -> float:
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def rerun_brian2_cpp(repeats: int) -> dict:
    """The already built cpp_standalone binary, run again ``repeats`` times (each from its initial state)."""
    directory = common.CACHE / "brian2_stdp_standalone"
    runs = []
    peaks = []
    for _ in range(repeats):
        _, peak = common.run_sampled(["./main"], directory)
        peaks.append(peak)
        runs.append(float((directory / "results" / "last_run_info.txt").read_text().split()[0]))
    return {"run_s": min(runs), "run_s_all": runs, "binary_peak_rss_mib": max([p for p in peaks if p] or [None])}


def save_spikes(variant, pre, post, w):
    d = common.CACHE / "stdp"
    d.mkdir(parents=True, exist_ok=True)
    np.savez(d / f"{variant}.npz", pre=pre, post=post, w=w)


def load_spikes(variant):
    with np.load(common.CACHE / "stdp" / f"{variant}.npz") as f:
        return {k: f[k] for k in f.files}


def agreement(variant) -> dict:
    ref, got = load_spikes("reference"), load_spikes(variant)
    same = {k: ref[k].shape == got[k].shape and bool(np.array_equal(_sorted(ref[k]), _sorted(got[k])))
            for k in ("pre", "post")}
    return {"same_input_spikes": same["pre"], "same_output_spikes": same["post"],
            "max_weight_difference": float(np.abs(ref["w"] - got["w"]).max())}


def _sorted(a):
    return a[np.lexsort(a.T[::-1])]


def child(variant: str, repeats: int) -> None:
    fn = {"reference": run_reference, "brian2_cpp_standalone": run_brian2_cpp, "brian2_numpy": run_brian2_numpy,
          "rerun_cpp": rerun_brian2_cpp}
    r = fn[variant](repeats)
    if variant == "rerun_cpp":
        common.emit(r)
        return
    r["variant"] = variant
    r["steps"] = STEPS
    r["steps_per_s"] = STEPS / r["run_s"]
    r["synaptic_events_per_s"] = r["synaptic_events"] / r["run_s"]
    r["synaptic_events_per_s_including_compile"] = r["synaptic_events"] / r["total_s"]
    common.emit(r)


def figure(data: dict) -> None:
    plt = common.pyplot()
    rows = [v for v in VARIANTS if data["variants"].get(v, {}).get("ok")]
    fig, ax = plt.subplots(figsize=(6.5, 3.2))
    y = np.arange(len(rows))
    run = [data["variants"][v]["synaptic_events_per_s"] for v in rows]
    tot = [data["variants"][v]["synaptic_events_per_s_including_compile"] for v in rows]
    ax.barh(y + 0.2, run, 0.4, label="simulation only")
    ax.barh(y - 0.2, tot, 0.4, label="including compile")
    ax.set_yticks(y, [r.replace("_", " ") for r in rows])
    ax.set_xscale("log")
    ax.set_xlabel("synaptic events per second")
    ax.set_title(f"STDP benchmark: {N_IN} Poisson -> {N_OUT} LIF, {N_IN * N_OUT // 1000}k plastic synapses, 1 s")
    ax.legend(fontsize=8)
    common.save_figure(fig, "stdp")


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--variant", choices=VARIANTS + ("rerun_cpp",))
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--rounds", type=int, default=4, help="interleaved rounds of reference and cpp_standalone runs")
    a = ap.parse_args(argv)
    if a.child:
        child(a.variant, a.repeats)
        return {}
    data = {"benchmark": "stdp", "network": {"inputs": N_IN, "rate_hz": RATE, "neurons": N_OUT,
                                             "plastic_synapses": N_IN * N_OUT, "duration_s": DURATION, "dt_s": DT,
                                             "seed": SEED},
            "machine": common.machine(), "repeats": a.repeats,
            "timing": "run_s: best of all repeats over interleaved rounds, simulation only (Brian2 cpp_standalone: the "
                      "binary's own run timer; the reference: the whole compiled.run call); total_s: network "
                      "construction + code generation + compile + one run, from a fresh build directory",
            "variants": {}}
    for v in VARIANTS:
        reps = a.repeats if v != "brian2_numpy" else max(1, min(a.repeats, 3))
        data["variants"][v] = common.child("stdp.py", "--variant", v, "--repeats", str(reps))
        print(f"stdp {v}: {data['variants'][v].get('run_s', data['variants'][v].get('error'))}", file=sys.stderr)
    ref, cpp = data["variants"]["reference"], data["variants"]["brian2_cpp_standalone"]
    if ref.get("ok") and cpp.get("ok"):
        # the load on a shared machine changes by the second: alternate the two, keep each one's best run
        ref_runs, cpp_runs = [ref["run_s"]], list(cpp["run_s_all"])
        for _ in range(a.rounds):
            r = common.child("stdp.py", "--variant", "reference", "--repeats", str(a.repeats))
            c = common.child("stdp.py", "--variant", "rerun_cpp", "--repeats", str(a.repeats))
            if r.get("ok") and c.get("ok"):
                ref_runs.append(r["run_s"])
                cpp_runs += c["run_s_all"]
        data["interleaved"] = {"rounds": a.rounds, "reference_best_per_round_s": ref_runs,
                               "cpp_standalone_runs_s": cpp_runs}
        for v, best in (("reference", min(ref_runs)), ("brian2_cpp_standalone", min(cpp_runs))):
            d = data["variants"][v]
            d["run_s"] = best
            d["steps_per_s"] = STEPS / best
            d["synaptic_events_per_s"] = d["synaptic_events"] / best
    for v in VARIANTS[1:]:
        got = data["variants"][v]
        if ref.get("ok") and got.get("ok"):
            got.update(agreement(v))
            data[f"ratio_reference_over_{v}"] = ref["synaptic_events_per_s"] / got["synaptic_events_per_s"]
            data[f"ratio_reference_over_{v}_including_compile"] = (
                ref["synaptic_events_per_s_including_compile"] / got["synaptic_events_per_s_including_compile"])
    common.write("stdp", data)
    figure(data)
    return data


if __name__ == "__main__":
    main()
