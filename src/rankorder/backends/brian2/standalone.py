"""cpp_standalone: one binary per network structure, cached, executed chunk after chunk with the run's inputs
and the state at each chunk boundary as Brian2's run-time arguments."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from rankorder.backends.brian2.build import Build
from rankorder.backends.brian2.layout import Layout
from rankorder.io import write_json
from rankorder.model import Network

#: the modules whose code the binary is generated from (a change rebuilds it)
SOURCES = [Path(__file__).parent / n for n in ("mapping.py", "layout.py", "build.py", "standalone.py",
                                                  "templates/threshold.cpp")]
CODE = b"".join(f.read_bytes() for f in SOURCES)  # read once, with the modules this process runs


def cache_root(setting: str | os.PathLike | None = None) -> Path:
    """Where Brian2 keeps compiled code: ``cache_dir`` if given, else rankorder's cache root
    (:mod:`rankorder.cache`: $RANKORDER_CACHE, the checkout's ``.cache`` or the XDG cache dir)."""
    from rankorder import cache

    return Path(setting) if setting else cache.root()


class StandaloneRuns:
    """A run on cpp_standalone (mixed into CompiledBrian2)."""

    def _binary(self, history: bool) -> "Binary":
        """The standalone binary (built once; a second one, recording weights every step, only if asked)."""
        if history not in self._bins:
            t0 = time.perf_counter()
            self._bins[history] = Binary(self._b2, self.network, self._layout, self._cache, self._chunk, history)
            self.timings["compile_history_s" if history else "compile_s"] = time.perf_counter() - t0
        return self._bins[history]

    def _run_standalone(self, steps, stim, bias_all, learn, history):
        net = self.network
        bn = self._binary(history is not None)
        C = bn.chunk
        total = stim.shape[0]
        steps_out, idx_out = [], []
        hist_rows = {key: [] for key in bn.files["history"]}
        with tempfile.TemporaryDirectory(prefix="run-", dir=bn.project) as tmp:
            tmp = Path(tmp)
            res = [tmp / "r0", tmp / "r1"]
            f = tmp / "bias.dat"
            bias_all.astype(np.float64).tofile(f)
            fixed = [f"neurons.bias={f}", f"neurons.L={steps}", f"neurons.lrn={int(any(learn.values()))}"]
            w_files = {}
            for key, (w, on) in self._plastic_arrays(learn).items():
                sname = bn.names[key]
                w_files[key] = tmp / f"w_{sname}.dat"
                w.astype(np.float64).tofile(w_files[key])
                f = tmp / f"learn_{sname}.dat"
                on.astype(np.bool_).tofile(f)
                fixed += [f"{sname}.learn={f}"]
            prev = None
            for c, o in enumerate(range(0, total, C)):
                n = min(C, total - o)
                vals = np.zeros((C, stim.shape[1]))
                vals[:n] = stim[o:o + n]
                f = tmp / f"stim_{c % 2}.dat"
                vals.tofile(f)
                args = fixed + [f"stim.values={f}", f"neurons.koff={o % steps}", f"neurons.n_run={n}"]
                if prev is not None:  # carry the state across the chunk boundary
                    args += [f"neurons.{v}={prev / fn}" for v, fn in bn.files["state"].items()]
                for key, sname in bn.names.items():
                    if not key[1]:
                        continue
                    w = w_files[key] if prev is None else prev / bn.files["syn"][key]["w"]
                    args.append(f"{sname}.w={w}")
                out = res[c % 2]
                bn.execute(args, out)
                fi, ft = bn.files["monitor"]
                idx = np.fromfile(out / fi, dtype=np.int32).astype(np.int64)
                k = np.rint(np.fromfile(out / ft, dtype=np.float64) / net.dt).astype(np.int64)
                keep = k < n
                steps_out.append(k[keep] + o)
                idx_out.append(idx[keep])
                for key, fn in bn.files["history"].items():
                    w = np.fromfile(out / fn, dtype=np.float64)
                    hist_rows[key].append(w.reshape(-1, len(bn.expected[key][0]))[:n])
                prev = out
            for key in bn.files["syn"]:
                self._store_weights(key, np.fromfile(prev / bn.files["syn"][key]["w"], dtype=np.float64))
        if history is not None:
            self._append_history(history, {key: np.concatenate(r) for key, r in hist_rows.items()})
        return np.concatenate(steps_out), np.concatenate(idx_out)


def _keyed(d):
    """Synapse-group keys (delay, plastic) as strings, for the manifest of a standalone build."""
    if isinstance(d, dict):
        return {(f"{k[0]}|{int(k[1])}" if isinstance(k, tuple) else k): _keyed(v) for k, v in d.items()}
    return d


def _unkeyed(d):
    if isinstance(d, dict):
        out = {}
        for k, v in d.items():
            if "|" in k:
                a, b = k.split("|")
                k = (int(a), int(b))
            out[k] = _unkeyed(v)
        return out
    return tuple(d) if isinstance(d, list) else d


class Binary:
    """One cpp_standalone build: a binary simulating ``chunk`` steps, and the file names of its variables."""

    def __init__(self, b2, net: Network, layout: Layout, cache: Path, chunk: int, history: bool):
        from rankorder.model.fileformat import to_dict

        key = hashlib.sha256(json.dumps([to_dict(net), chunk, history, b2.__version__], sort_keys=True,
                                        default=str).encode() + CODE).hexdigest()[:16]
        self.project = cache / "standalone" / key
        self.chunk = chunk
        self.expected = {k: (lambda a: (a["i"], a["j"]))(layout.synapse_arrays(k)) for k in layout.groups}
        self._checked = False
        manifest = self.project / "rankorder-manifest.json"
        self.project.parent.mkdir(parents=True, exist_ok=True)
        from brian2.utils.filelock import FileLock

        with FileLock(str(self.project) + ".lock"):
            if not (manifest.exists() and (self.project / "main").exists()):
                self._build(b2, net, layout, history)
                write_json(manifest, {"files": _keyed(self.files), "names": _keyed(self.names)})
            m = json.loads(manifest.read_text())
        self.files = _unkeyed(m["files"])
        self.names = _unkeyed(m["names"])
        self.cached = not hasattr(self, "_built")  # True: an earlier build of the same network was reused

    def _build(self, b2, net: Network, layout: Layout, history: bool) -> None:
        from brian2.devices import device_module

        b2.set_device("cpp_standalone", directory=str(self.project), build_on_run=False)
        device = device_module.get_device()
        try:
            device.reinit()
            device.activate(directory=str(self.project), build_on_run=False)
            bd = Build(b2, net, layout, self.chunk, standalone=True)
            recorders = {}
            if history:
                for key, s in bd.syn.items():
                    if key[1]:
                        recorders[key] = b2.StateMonitor(s, "w", record=True, when="end", order=10**6,
                                                         name=f"{s.name}_w")
                        bd.network.add(recorders[key])
            bd.network.run(self.chunk * net.dt * b2.second, namespace={})
            device.build(directory=str(self.project), compile=True, run=False, with_output=False)
            fname = device.get_array_filename
            g = bd.group
            self.files = {
                "state": {v: fname(g.variables[v]) for v in g.variables
                          if v in ("u", "v", "ref_end") or (v[:1] in "bxy" and v[1:].isdigit())},
                "monitor": (fname(bd.monitor.variables["i"]), fname(bd.monitor.variables["t"])),
                "syn": {key: {"w": fname(s.variables["w"])} for key, s in bd.syn.items() if key[1]},
                "history": {key: fname(m.variables["w"]) for key, m in recorders.items()},
                "order": {key: (fname(s.variables["_synaptic_pre"]), fname(s.variables["_synaptic_post"]))
                          for key, s in bd.syn.items()},
            }
            self.names = {key: s.name for key, s in bd.syn.items()}
            self._built = True
        finally:
            device.reinit()
            b2.set_device("runtime")

    def execute(self, args: list[str], results: Path) -> None:
        results.mkdir(parents=True, exist_ok=True)
        cmd = [str(self.project / "main"), "--results_dir", str(results) + os.sep] + args
        r = subprocess.run(cmd, cwd=self.project, capture_output=True, text=True)
        if r.returncode != 0 or "Error" in r.stderr:
            raise RuntimeError(f"Brian2 standalone binary failed ({r.returncode}): {r.stderr[-2000:]}")
        if not self._checked:  # the synapses must exist in the order the weights are passed in
            for key, (fpre, fpost) in self.files["order"].items():
                pre = np.fromfile(results / fpre, dtype=np.int32)
                post = np.fromfile(results / fpost, dtype=np.int32)
                if not (np.array_equal(pre, self.expected[key][0]) and np.array_equal(post, self.expected[key][1])):
                    raise RuntimeError(f"Brian2 standalone created the synapses of {self.names[key]} in another order")
            self._checked = True
