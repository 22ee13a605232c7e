"""Brian2 backend: every construct of docs/semantics.md written as custom Brian2 code.

No Brian2 neuron model or integration method is used: each LIF population is
a NeuronGroup of plain variables updated by a ``run_regularly`` block in the
``groups`` slot, in exactly the order of docs/semantics.md. How each model
construct maps is the table :data:`MAPPING` (docs/backends.md explains it).

Time layout. Trials of a run are laid out back to back in simulated time; a
per-trial step counter ``kk = (timestep + koff) % L`` (``L`` = steps per
trial) clears every state variable at ``kk == 0``, so each trial starts from
rest. A projection with delay ``d`` adds, at the step its pre spike happens,
``sign * w`` into slot ``b<d>`` of its post population's delay line; the
line shifts by one slot per step and slot 1 is the next step's ``a_in``.
Weights are therefore read when the spike is sent, as the semantics require
(Brian2's own synaptic delays read them on arrival), and every piece of state
is an ordinary variable, which is what lets cpp_standalone run in chunks.

Targets. ``numpy`` and ``cython`` build one Brian2 Network at compile time
and reuse it for every run (inputs are SpikeGeneratorGroups re-filled with
``set_spikes``). ``cpp_standalone`` builds one binary that simulates a chunk
of ``chunk_steps`` steps; every run is a sequence of executions of that
binary, the inputs (TimedArrays), biases, switches and the state at the chunk
boundary passed with Brian2's run-time arguments. The binary is built once
per network structure and cached.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Mapping

import numpy as np

from rankorder.backends.base import Result, learning_switches, run_biases, spikes_from_raster
from rankorder.errors import RankorderError
from rankorder.model import Network, check_stimulus

TARGETS = ("numpy", "cython", "cpp_standalone")

#: The one parameter mapping: Brian2 variable -> (declaration, value from the model or the run).
#: LIF populations (NeuronGroup ``lif<i>``):
MAPPING = {
    "lif": {
        "u": ("u : 1", "current; zeroed at kk == 0 and at reset steps"),
        "v": ("v : 1", "voltage; zeroed at kk == 0, reset steps and after a spike"),
        "bias": ("bias : 1", "run bias (model bias unless the run replaces it), per neuron"),
        "ref_end": ("ref_end : integer", "last refractory step; -1 at kk == 0"),
        "cu": ("cu : 1 (shared)", "1 - du"),
        "cv": ("cv : 1 (shared)", "1 - dv"),
        "vth": ("vth : 1 (shared)", "vth (threshold v > vth, strict)"),
        "b<j>": ("b<j> : 1", "delay-line slot j: input arriving j steps from now"),
        "koff": ("koff : integer (shared)", "offset so that (timestep + koff) % L is the trial's step"),
        "L": ("L : integer (shared)", "steps per trial"),
    },
    # projections (Synapses ``syn<k>``), one synapse per True entry of the mask:
    "projection": {
        "w": ("w : 1", "weight magnitude; sign goes into the delivery code (+= or -=)"),
        "x": ("x : 1", "pre trace (tau_plus), per synapse"),
        "y": ("y : 1", "post trace (tau_minus), per synapse"),
        "dw": ("dw : 1", "this step's A_plus x s_post - A_minus s_pre y, applied in the 'end' slot"),
        "dx": ("dx : 1 (shared)", "exp(-dt / tau_plus)"),
        "dy": ("dy : 1 (shared)", "exp(-dt / tau_minus)"),
        "Ap": ("Ap : 1 (shared)", "A_plus"),
        "Am": ("Am : 1 (shared)", "A_minus"),
        "wlo": ("wlo : 1 (shared)", "w_min"),
        "whi": ("whi : 1 (shared)", "w_max"),
        "learn": ("learn : 1 (shared)", "1 when the run has learning on for this projection, else 0"),
        "n_active": ("n_active : integer (shared)", "weights change only at timestep < n_active"),
        "skoff": ("skoff : integer (shared)", "koff, for the synapses (names must differ from the post's)"),
        "sL": ("sL : integer (shared)", "L, for the synapses"),
    },
}

# Schedule inside one Brian2 time step (= one step k of docs/semantics.md):
#   groups          LIF update (delay line -> a_in, reset, u, v)         run_regularly, order = population index
#   thresholds      inputs emit; LIF s = v > vth
#   before_synapses STDP traces decay (and clear at kk == 0)             run_regularly, order = projection index
#   synapses        deliveries b<d>_post += sign w; x += s_pre; y += s_post
#   after_synapses  dw -= A_minus y (pre spikes); dw += A_plus x (post spikes)
#   resets          v = 0, ref_end = kk + refractory
#   end             w = clip(w + dw, w_min, w_max) where learning is on; dw = 0


def cache_root(setting: str | os.PathLike | None = None) -> Path:
    """Where Brian2 keeps compiled code: ``cache_dir`` if given, else $RANKORDER_CACHE, else the
    project's ``.cache`` (a source checkout), else ``./.cache``. Never $HOME."""
    if setting:
        return Path(setting)
    if os.environ.get("RANKORDER_CACHE"):
        return Path(os.environ["RANKORDER_CACHE"])
    repo = Path(__file__).resolve().parents[4]
    if (repo / "pyproject.toml").exists():
        return repo / ".cache"
    return Path.cwd() / ".cache"


def _delay_slots(net: Network) -> dict[str, int]:
    return {p.name: max([pr.delay for pr in net.projections if pr.post == p.name], default=1)
            for p in net.populations}


def _lif_code(p, slots: int) -> tuple[str, str, str]:
    """(update code, threshold, reset) for one population; ``p`` a model LIF."""
    lines = ["g = timestep(t, dt)", "kk = (g + koff) % L", "first = int(kk == 0)"]
    if p.reset_interval:
        lines.append(f"clr = int(first == 1 or kk % {p.reset_interval} == {p.reset_offset})")
    else:
        lines.append("clr = first")
    lines.append("ain = b1 * (1 - first)")
    for j in range(1, slots):
        lines.append(f"b{j} = b{j + 1} * (1 - first)")
    lines.append(f"b{slots} = 0")
    lines += ["u0 = u * (1 - clr)", "v0 = v * (1 - clr)", "u = u0 * cu + ain", "vt = v0 * cv + u", "vn = vt + bias"]
    reset = "v = 0"
    if p.refractory:
        lines += ["refe = ref_end * (1 - first) - first", "free = int(refe < kk)",
                  "v = vn * free + v0 * (1 - free)", "ref_end = refe"]
        reset += f"\nref_end = (timestep(t, dt) + koff) % L + {p.refractory}"
    else:
        lines.append("v = vn")
    return "\n".join(lines), "v > vth", reset


_TRACE_CODE = "\n".join(["g = timestep(t, dt)", "kk = (g + skoff) % sL", "keep = 1 - int(kk == 0)",
                         "x = x * dx * keep", "y = y * dy * keep"])
_WEIGHT_CODE = "\n".join(["la = learn * int(timestep(t, dt) < n_active)", "wn = clip(w + dw, wlo, whi)",
                          "w = wn * la + w * (1 - la)", "dw = 0"])


class _Build:
    """The Brian2 objects of one network (either device)."""

    def __init__(self, b2, net: Network, standalone: bool, chunk: int):
        dt = net.dt * b2.second
        self.net = net
        slots = _delay_slots(net)
        self.groups, self.inputs, self.timed, self.syn, self.mon = {}, {}, {}, {}, {}
        objs = []
        for i, p in enumerate(net.populations):
            m = MAPPING["lif"]
            eqs = [m[k][0] for k in ("u", "v", "bias", "ref_end", "cu", "cv", "vth", "koff", "L")]
            eqs += [f"b{j} : 1" for j in range(1, slots[p.name] + 1)]
            update, threshold, reset = _lif_code(p, slots[p.name])
            g = b2.NeuronGroup(p.size, "\n".join(eqs), threshold=threshold, reset=reset, dt=dt, name=f"lif{i}")
            g.cu = 1.0 - p.du
            g.cv = 1.0 - p.dv
            g.vth = p.vth
            g.bias = p.bias
            g.ref_end = -1
            g.L = 1
            g.run_regularly(update, dt=dt, when="groups", order=i, name=f"lif{i}_update")
            self.groups[p.name] = g
            self.mon[p.name] = b2.SpikeMonitor(g, name=f"mon{i}")
            objs += [g, self.mon[p.name]]
        for i, inp in enumerate(net.inputs):
            if standalone:
                ta = b2.TimedArray(np.zeros((chunk, inp.size)), dt=dt, name=f"stim{i}")
                g = b2.NeuronGroup(inp.size, "", threshold=f"stim{i}(t, i) > 0.5", dt=dt, name=f"inp{i}",
                                   namespace={f"stim{i}": ta})
                self.timed[inp.name] = ta
            else:
                g = b2.SpikeGeneratorGroup(inp.size, np.zeros(0, dtype=int), np.zeros(0) * b2.second, dt=dt,
                                           name=f"inp{i}")
            self.inputs[inp.name] = g
            objs.append(g)
        self.index = {}
        for k, pr in enumerate(net.projections):
            pre = self.groups.get(pr.pre, self.inputs.get(pr.pre))
            post = self.groups[pr.post]
            op = "+=" if pr.sign == "excitatory" else "-="
            on_pre = {"pre": f"b{pr.delay}_post {op} w"}
            on_post = {}
            m = MAPPING["projection"]
            model = [m["w"][0]]
            if pr.plasticity is not None:
                model += [m[k_][0] for k_ in ("x", "y", "dw", "dx", "dy", "Ap", "Am", "wlo", "whi", "learn",
                                              "n_active", "skoff", "sL")]
                on_pre["pre"] += "\nx += 1"
                on_pre["pre_dw"] = "dw -= Am * y"
                on_post = {"post": "y += 1", "post_dw": "dw += Ap * x"}
            s = b2.Synapses(pre, post, "\n".join(model), on_pre=on_pre, on_post=on_post or None, dt=dt,
                            name=f"syn{k}")
            ii, jj = np.nonzero(pr.mask)
            s.connect(i=ii, j=jj)
            s.w = pr.weights[ii, jj]
            self.index[pr.name] = (ii, jj)
            for path in ("pre", "post"):
                if hasattr(s, path) and (path == "pre" or on_post):
                    getattr(s, path).when, getattr(s, path).order = "synapses", k
            if pr.plasticity is not None:
                st = pr.plasticity
                s.dx, s.dy = st.trace_decay(net.dt)
                s.Ap, s.Am, s.wlo, s.whi = st.A_plus, st.A_minus, st.w_min, st.w_max
                s.sL = 1
                s.pre_dw.when, s.pre_dw.order = "after_synapses", k
                s.post_dw.when, s.post_dw.order = "after_synapses", k
                s.run_regularly(_TRACE_CODE, dt=dt, when="before_synapses", order=k, name=f"syn{k}_traces")
                s.run_regularly(_WEIGHT_CODE, dt=dt, when="end", order=k, name=f"syn{k}_weights")
            self.syn[pr.name] = s
            objs.append(s)
        self.network = b2.Network(objs)


def _segments(biases: dict[str, np.ndarray], trials: int) -> list[tuple[int, int]]:
    """Runs of consecutive trials with the same biases (one Brian2 run or chunk sequence each)."""
    cuts = [0]
    for b in range(1, trials):
        if any(not np.array_equal(v[b], v[b - 1]) for v in biases.values()):
            cuts.append(b)
    cuts.append(trials)
    return list(zip(cuts[:-1], cuts[1:]))


class CompiledBrian2:
    """One Brian2 build of a network, reused by every run."""

    def __init__(self, network: Network, target: str, cache_dir=None, chunk_steps: int = 8192):
        import brian2 as b2

        self.network = network
        self.target = target
        self.settings = {"target": target}
        self._b2 = b2
        self._plastic = [p for p in network.projections if p.plasticity is not None]
        self._w = {p.name: np.array(p.weights, dtype=float) for p in self._plastic}
        self.timings: dict[str, float] = {}
        cache = cache_root(cache_dir) / "brian2"
        t0 = time.perf_counter()
        b2.prefs.logging.file_log = False
        b2.prefs.logging.delete_log_on_exit = True
        b2.prefs.codegen.cpp.extra_compile_args_gcc = ["-w", "-O3", "-std=c++11"]  # no -ffast-math: IEEE order
        if target == "cpp_standalone":
            self._compile_standalone(b2, cache, chunk_steps)
        else:
            b2.prefs.codegen.runtime.cython.cache_dir = str(cache / "cython")
            b2.prefs.codegen.runtime.cython.multiprocess_safe = True
            b2.set_device("runtime")
            b2.prefs.codegen.target = target
            self._build = _Build(b2, network, standalone=False, chunk=0)
            self._build.network.run(0 * b2.second, namespace={})  # generate (and for cython compile) every code object now
        self.timings["compile_s"] = time.perf_counter() - t0

    # weights -------------------------------------------------------------------------------------------
    @property
    def weights(self) -> dict[str, np.ndarray]:
        return {k: v.copy() for k, v in self._w.items()}

    def set_weights(self, weights: Mapping[str, np.ndarray]) -> None:
        for name, w in weights.items():
            if name not in self._w:
                raise RankorderError(f"set_weights: {name!r} is not a plastic projection")
            w = np.asarray(w, dtype=float)
            if w.shape != self._w[name].shape:
                raise RankorderError(f"set_weights: {name!r} needs shape {self._w[name].shape}, got {w.shape}")
            self._w[name] = w * self.network.projection(name).mask

    # a run ---------------------------------------------------------------------------------------------
    def run(self, steps: int, stimulus: Mapping[str, np.ndarray] | None = None,
            learning: bool | Mapping[str, bool] = False, bias: Mapping[str, np.ndarray] | None = None,
            record_weights: bool = False) -> Result:
        net = self.network
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
            raise RankorderError(f"steps must be a positive integer, got {steps!r}")
        steps = int(steps)
        rasters, trials = check_stimulus(net, stimulus, steps)
        learn = learning_switches(net, learning)
        if any(learn.values()) and trials != 1:
            raise RankorderError(f"learning runs take one trial (weights are shared), got {trials}")
        biases = run_biases(net, bias, trials)
        if record_weights and self.target == "cpp_standalone" and self._plastic:
            raise RankorderError("record_weights is not available on the Brian2 cpp_standalone target; "
                                 "use --target numpy or cython")
        t0 = time.perf_counter()
        spikes = {p.name: [] for p in net.populations}
        history = {p.name: [] for p in self._plastic} if record_weights else None
        for lo, hi in _segments(biases, trials):
            seg = {name: r[lo:hi].reshape(-1, r.shape[2]) for name, r in rasters.items()}
            bseg = {name: np.array(b[lo], dtype=float) for name, b in biases.items()}
            if self.target == "cpp_standalone":
                got = self._run_standalone(steps, (hi - lo) * steps, seg, learn, bseg)
            else:
                got = self._run_runtime(steps, (hi - lo) * steps, seg, learn, bseg, history)
            for name, (gstep, idx) in got.items():
                spikes[name].append(np.stack([lo + gstep // steps, gstep % steps, idx], axis=1))
        self.timings["last_run_s"] = time.perf_counter() - t0
        out = {}
        for p in net.populations:
            s = np.concatenate(spikes[p.name]) if spikes[p.name] else np.zeros((0, 3), dtype=np.int64)
            s = s.astype(np.int64)
            out[p.name] = s[np.lexsort((s[:, 2], s[:, 1], s[:, 0]))] if len(s) else s.reshape(0, 3)
        for name, r in rasters.items():
            out[name] = spikes_from_raster(r)
        hist = None
        if history is not None:
            hist = {name: np.concatenate(h) if h else np.empty((0,) + self._w[name].shape)
                    for name, h in history.items()}
        return Result(net, steps, trials, out, self.weights, hist, backend="brian2", settings=dict(self.settings))

    # runtime targets -----------------------------------------------------------------------------------
    def _run_runtime(self, steps, total, seg, learn, bseg, history):
        b2 = self._b2
        bd = self._build
        b2.set_device("runtime")
        b2.prefs.codegen.target = self.target
        dt = self.network.dt
        g0 = int(round(float(bd.network.t_) / dt))
        koff = (-g0) % steps
        for name, g in bd.groups.items():
            g.koff = koff
            g.L = steps
            g.bias = bseg[name]
        for p in self._plastic:
            s = bd.syn[p.name]
            s.skoff, s.sL, s.n_active = koff, steps, g0 + total
            s.learn = 1.0 if learn[p.name] else 0.0
            ii, jj = bd.index[p.name]
            s.w = self._w[p.name][ii, jj]
        for name, g in bd.inputs.items():
            kk, idx = np.nonzero(seg[name])
            g.set_spikes(idx, (g0 + kk) * dt * b2.second)
        n_before = {name: m.num_spikes for name, m in bd.mon.items()}
        monitors = []
        if history is not None:
            for p in self._plastic:
                sm = b2.StateMonitor(bd.syn[p.name], "w", record=True, when="end", order=10**6)
                monitors.append((p.name, sm))
                bd.network.add(sm)
        bd.network.run(total * dt * b2.second, namespace={})
        for name, sm in monitors:
            ii, jj = bd.index[name]
            w = np.zeros((total,) + self._w[name].shape)
            w[:, ii, jj] = np.asarray(sm.w_).T
            history[name].append(w)
            bd.network.remove(sm)
        for p in self._plastic:
            ii, jj = bd.index[p.name]
            self._w[p.name][ii, jj] = np.asarray(bd.syn[p.name].w_)
        got = {}
        for name, m in bd.mon.items():
            n0 = n_before[name]
            idx = np.asarray(m.i[n0:], dtype=np.int64)
            gstep = np.rint(np.asarray(m.t_[n0:]) / dt).astype(np.int64) - g0
            got[name] = (gstep, idx)
        return got

    # cpp_standalone ------------------------------------------------------------------------------------
    def _compile_standalone(self, b2, cache: Path, chunk: int):
        from brian2.devices import device_module

        net = self.network
        chunk = int(chunk)
        if chunk < 1:
            raise RankorderError(f"chunk_steps must be a positive integer, got {chunk}")
        from rankorder.model.fileformat import to_dict

        code = Path(__file__).read_bytes()  # the generated code depends on this module
        key = hashlib.sha256(json.dumps([to_dict(net), chunk, b2.__version__], sort_keys=True, default=str).encode()
                             + code).hexdigest()[:16]
        project = cache / "standalone" / key
        b2.set_device("cpp_standalone", directory=str(project), build_on_run=False)
        try:
            device = device_module.get_device()
            device.reinit()
            device.activate(directory=str(project), build_on_run=False)
            bd = _Build(b2, net, standalone=True, chunk=chunk)
            bd.network.run(chunk * net.dt * b2.second, namespace={})
            device.build(directory=str(project), compile=True, run=False, with_output=False)

            def fname(var):
                return device.get_array_filename(var)

            self._files = {
                "lif": {name: {v: fname(g.variables[v]) for v in g.variables
                               if v in ("u", "v", "ref_end", "bias", "koff", "L") or
                               (v.startswith("b") and v[1:].isdigit())}
                        for name, g in bd.groups.items()},
                "mon": {name: (fname(m.variables["i"]), fname(m.variables["t"])) for name, m in bd.mon.items()},
                "syn": {p.name: {v: fname(bd.syn[p.name].variables[v]) for v in ("w", "x", "y",
                                                                                    "_synaptic_pre",
                                                                                    "_synaptic_post")}
                        for p in self._plastic},
            }
            self._names = {
                "lif": {name: g.name for name, g in bd.groups.items()},
                "syn": {p.name: bd.syn[p.name].name for p in self._plastic},
                "timed": {name: ta.name for name, ta in bd.timed.items()},
            }
            self._slots = _delay_slots(net)
            self._index = bd.index
            self._project = project
            self._chunk = chunk
            self._checked_order = False
        finally:
            device.reinit()
            b2.set_device("runtime")

    def _exec(self, args: list[str], results: Path) -> None:
        results.mkdir(parents=True, exist_ok=True)
        cmd = [str(self._project / "main"), "--results_dir", str(results) + os.sep] + args
        r = subprocess.run(cmd, cwd=self._project, capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"Brian2 standalone binary failed ({r.returncode}): {r.stderr[-2000:]}")

    def _run_standalone(self, steps, total, seg, learn, bseg):
        net = self.network
        C = self._chunk
        got = {p.name: ([], []) for p in net.populations}
        with tempfile.TemporaryDirectory(prefix="run-", dir=self._project) as tmp:
            tmp = Path(tmp)
            res = [tmp / "r0", tmp / "r1"]
            fixed = []
            for name, gname in self._names["lif"].items():
                f = tmp / f"bias_{gname}.dat"
                np.ascontiguousarray(bseg[name], dtype=np.float64).tofile(f)
                fixed += [f"{gname}.bias={f}", f"{gname}.L={steps}"]
            for p in self._plastic:
                sname = self._names["syn"][p.name]
                fixed += [f"{sname}.learn={1.0 if learn[p.name] else 0.0!r}", f"{sname}.sL={steps}"]
            w_files = {}
            for p in self._plastic:
                ii, jj = self._index[p.name]
                f = tmp / f"w_{p.name}.dat"
                np.ascontiguousarray(self._w[p.name][ii, jj], dtype=np.float64).tofile(f)
                w_files[p.name] = f
            prev = None
            for c, o in enumerate(range(0, total, C)):
                n = min(C, total - o)
                args = list(fixed)
                for name, tname in self._names["timed"].items():
                    vals = np.zeros((C, seg[name].shape[1]))
                    vals[:n] = seg[name][o:o + n]
                    f = tmp / f"stim_{tname}_{c % 2}.dat"
                    vals.tofile(f)
                    args.append(f"{tname}.values={f}")
                for name, gname in self._names["lif"].items():
                    args.append(f"{gname}.koff={o % steps}")
                    if prev is not None:  # carry the state across the chunk boundary
                        for v, fn in self._files["lif"][name].items():
                            if v in ("u", "v", "ref_end") or (v.startswith("b") and v[1:].isdigit()):
                                args.append(f"{gname}.{v}={prev / fn}")
                for p in self._plastic:
                    sname = self._names["syn"][p.name]
                    files = self._files["syn"][p.name]
                    args += [f"{sname}.skoff={o % steps}", f"{sname}.n_active={n}"]
                    args.append(f"{sname}.w={w_files[p.name] if prev is None else prev / files['w']}")
                    if prev is not None:
                        args += [f"{sname}.x={prev / files['x']}", f"{sname}.y={prev / files['y']}"]
                out = res[c % 2]
                self._exec(args, out)
                if not self._checked_order:
                    self._check_synapse_order(out)
                for name, (fi, ft) in self._files["mon"].items():
                    idx = np.fromfile(out / fi, dtype=np.int32).astype(np.int64)
                    k = np.rint(np.fromfile(out / ft, dtype=np.float64) / net.dt).astype(np.int64)
                    keep = k < n
                    got[name][0].append(k[keep] + o)
                    got[name][1].append(idx[keep])
                prev = out
            for p in self._plastic:
                ii, jj = self._index[p.name]
                self._w[p.name][ii, jj] = np.fromfile(prev / self._files["syn"][p.name]["w"], dtype=np.float64)
        return {name: (np.concatenate(a) if a else np.zeros(0, np.int64), np.concatenate(b) if b else
                       np.zeros(0, np.int64)) for name, (a, b) in got.items()}

    def _check_synapse_order(self, out: Path) -> None:
        for p in self._plastic:
            ii, jj = self._index[p.name]
            files = self._files["syn"][p.name]
            pre = np.fromfile(out / files["_synaptic_pre"], dtype=np.int32)
            post = np.fromfile(out / files["_synaptic_post"], dtype=np.int32)
            if not (np.array_equal(pre, ii) and np.array_equal(post, jj)):
                raise RuntimeError(f"Brian2 standalone created the synapses of {p.name!r} in another order")
        self._checked_order = True


class Brian2Backend:
    name = "brian2"
    conformance = "exact"
    SETTINGS = ("target", "cache_dir", "chunk_steps")

    def compile(self, network: Network, **settings) -> CompiledBrian2:
        unknown = set(settings) - set(self.SETTINGS)
        if unknown:
            raise RankorderError(f"backend 'brian2' takes settings {self.SETTINGS}, got {sorted(unknown)}")
        target = settings.get("target") or "numpy"
        if target not in TARGETS:
            raise RankorderError(f"backend 'brian2': target must be one of {TARGETS}, got {target!r}")
        chunk = settings.get("chunk_steps", 8192)
        if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
            raise RankorderError(f"backend 'brian2': chunk_steps must be a positive integer, got {chunk!r}")
        return CompiledBrian2(network, target, settings.get("cache_dir"), int(chunk))


BACKEND = Brian2Backend()
