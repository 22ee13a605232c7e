"""cpp_standalone: one binary per network structure, cached, run as one process that executes chunk after chunk
with the run's inputs as Brian2's run-time arguments, keeping the synapses, weights and state in memory."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import tempfile
import time
import weakref
from pathlib import Path

import numpy as np

from rankorder.backends.brian2.build import Build
from rankorder.backends.brian2.layout import Layout
from rankorder.backends.brian2.loop import DONE, loop_code, outputs
from rankorder.io import write_json
from rankorder.model import Network

#: the modules whose code the binary is generated from (a change rebuilds it)
SOURCES = [Path(__file__).parent / n for n in ("mapping.py", "layout.py", "build.py", "standalone.py", "loop.py",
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
        """One run: an execution per chunk, by the binary's process, which keeps the weights and the state from
        one execution to the next (the weights are sent only when the process does not hold these)."""
        net = self.network
        bn = self._binary(history is not None)
        C = bn.chunk
        total = stim.shape[0]
        steps_out, idx_out = [], []
        hist_rows = {key: [] for key in bn.files["history"]}
        with tempfile.TemporaryDirectory(prefix="run-", dir=bn.project) as tmp:
            tmp = Path(tmp)
            f = tmp / "bias.dat"
            bias_all.astype(np.float64).tofile(f)
            first = [f"neurons.bias={f}", f"neurons.L={steps}", f"neurons.lrn={int(any(learn.values()))}"]
            for key, on in self._learning_switches(learn).items():
                f = tmp / f"learn_{bn.names[key]}.dat"
                on.astype(np.bool_).tofile(f)
                first.append(f"{bn.names[key]}.learn={f}")
            if bn.holds != self._w_version:  # the process's weights are not the compiled network's
                for key, w in self._plastic_weights().items():
                    f = tmp / f"w_{bn.names[key]}.dat"
                    w.astype(np.float64).tofile(f)
                    first.append(f"{bn.names[key]}.w={f}")
            bn.holds = None  # until the run has ended
            for c, o in enumerate(range(0, total, C)):
                n = min(C, total - o)
                vals = np.zeros((C, stim.shape[1]))
                vals[:n] = stim[o:o + n]
                f = tmp / f"stim_{c % 2}.dat"
                vals.tofile(f)
                # every execution starts with every neuron updated and no spike in its steps (as a fresh one)
                args = (first if c == 0 else []) + [f"stim.values={f}", f"neurons.koff={o % steps}",
                                                     f"neurons.n_run={n}", "neurons.act=1", "neurons.sk=-1"]
                out = tmp / f"r{c % 2}"
                bn.run(args, out)
                fi, ft = bn.files["monitor"]
                idx = np.fromfile(out / fi, dtype=np.int32).astype(np.int64)
                k = np.rint(np.fromfile(out / ft, dtype=np.float64) / net.dt).astype(np.int64)
                keep = k < n
                steps_out.append(k[keep] + o)
                idx_out.append(idx[keep])
                for key, fn in bn.files["history"].items():
                    w = np.fromfile(out / fn, dtype=np.float64)
                    hist_rows[key].append(w.reshape(-1, len(bn.expected[key][0]))[:n])
            for key in bn.files["syn"]:
                self._store_weights(key, np.fromfile(out / bn.files["syn"][key]["w"], dtype=np.float64))
        self._w_version += 1
        bn.holds = self._w_version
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
    """One cpp_standalone build: a binary simulating up to ``chunk`` steps per execution, the names of its
    synapse groups and the files an execution writes; and the process running it (loop.py), started at the
    first execution and kept until this object goes (or an execution fails)."""

    def __init__(self, b2, net: Network, layout: Layout, cache: Path, chunk: int, history: bool):
        from rankorder.model.fileformat import to_dict

        key = hashlib.sha256(json.dumps([to_dict(net), chunk, history, b2.__version__], sort_keys=True,
                                        default=str).encode() + CODE).hexdigest()[:16]
        self.project = cache / "standalone" / key
        self.chunk = chunk
        self.expected = {k: (lambda a: (a["i"], a["j"]))(layout.synapse_arrays(k)) for k in layout.groups}
        self.holds = None  # which version of the compiled network's weights the process holds (None: unknown)
        self._process = None
        self._checked = False
        manifest = self.project / "rankorder-manifest.json"
        self.project.parent.mkdir(parents=True, exist_ok=True)
        from brian2.utils.filelock import FileLock

        with FileLock(str(self.project) + ".lock"):
            if not (manifest.exists() and (self.project / "main").exists()):
                self._build(b2, net, layout, history)
                write_json(manifest, {"names": _keyed(self.names)})
            m = json.loads(manifest.read_text())
        self.names = _unkeyed(m["names"])
        self.files = outputs(self.names, history)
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
            self.names = {key: s.name for key, s in bd.syn.items()}
            before, after = loop_code(device, bd, recorders, outputs(self.names, history))
            device.insert_code("before_network_run", before)
            device.insert_code("after_network_run", after)
            bd.network.run(self.chunk * net.dt * b2.second, namespace={})
            device.build(directory=str(self.project), compile=True, run=False, with_output=False)
            self._built = True
        finally:
            device.reinit()
            b2.set_device("runtime")

    def run(self, args: list[str], results: Path) -> None:
        """One execution with Brian2 run-time arguments ``args`` (``name=value``), its outputs in ``results``."""
        results.mkdir(parents=True, exist_ok=True)
        if self._process is None or self._process.owner != os.getpid():  # none yet, or a forked copy's
            self._process = Process(self.project)
            self._checked = False
        try:
            self._process.execute([str(results) + os.sep] + args)
        except RuntimeError:
            self._process.stop()
            self._process, self.holds = None, None
            raise
        if not self._checked:  # the synapses must exist in the order the weights are passed in
            for key, (fpre, fpost) in self.files["order"].items():
                pre = np.fromfile(results / fpre, dtype=np.int32)
                post = np.fromfile(results / fpost, dtype=np.int32)
                if not (np.array_equal(pre, self.expected[key][0]) and np.array_equal(post, self.expected[key][1])):
                    raise RuntimeError(f"Brian2 standalone created the synapses of {self.names[key]} in another order")
            self._checked = True


class Process:
    """The standalone binary running, reading one execution per command on its stdin (loop.py)."""

    def __init__(self, project: Path):
        self.owner = os.getpid()
        self.proc = subprocess.Popen([str(project / "main")], cwd=project, stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self._finalizer = weakref.finalize(self, _stop, self.proc, self.owner)

    def execute(self, lines: list[str]) -> None:
        if any("\n" in ln for ln in lines):
            raise RuntimeError(f"a run-time argument of the Brian2 standalone binary contains a newline: {lines!r}")
        said = []
        try:
            self.proc.stdin.write("\n".join(lines) + "\n\n")
            self.proc.stdin.flush()
            for line in self.proc.stdout:
                if line.rstrip("\n") == DONE:
                    break
                said.append(line)
            else:
                raise RuntimeError("ended")
        except (OSError, RuntimeError):
            code = self.proc.wait()
            raise RuntimeError(f"Brian2 standalone binary failed ({code}): {''.join(said)[-2000:]}") from None
        if any("Error" in ln or "Could not" in ln for ln in said):
            raise RuntimeError(f"Brian2 standalone binary failed: {''.join(said)[-2000:]}")

    def stop(self) -> None:
        self._finalizer()


def _stop(proc, owner: int) -> None:
    """End the binary's process: end of input ends its loop; killed if it does not end within 10 s. Only by
    the process that started it (not by a forked copy of that one)."""
    if os.getpid() != owner:
        return
    try:
        proc.stdin.close()
        proc.wait(timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        proc.kill()
        proc.wait()
    finally:
        if proc.stdout:
            proc.stdout.close()
