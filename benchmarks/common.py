"""Shared by the benchmark scripts: the machine, peak memory, counting synaptic events, writing results.

Every measurement runs in a fresh Python process (``child``), so that its
peak memory (``ru_maxrss``) is its own and one backend's caches cannot help
another. Results go to benchmarks/results/ as JSON, written atomically.
"""

from __future__ import annotations

import json
import os
import platform
import resource
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS = Path(os.environ.get("RANKORDER_BENCH_RESULTS", HERE / "results"))  # tests point it elsewhere
CACHE = ROOT / ".cache" / "benchmarks"
sys.path.insert(0, str(ROOT / "src"))

from rankorder import io  # noqa: E402


def machine() -> dict:
    """What ran the benchmark: CPU, cores, memory, Python and library versions."""
    cpu = platform.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = None
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal"):
                mem = round(int(line.split()[1]) / 2**20, 1)
    except OSError:
        pass
    from importlib import metadata

    versions = {}
    for dist in ("numpy", "scipy", "Brian2", "lava-nc", "PyNN", "nest-simulator", "sPyNNaker"):
        try:
            versions[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            versions[dist] = None
    try:
        from rankorder.backends.numpy import kernel

        reference_engine = "c" if kernel.load() is not None else f"numpy ({kernel.error()})"
    except Exception as e:  # reported, not fatal
        reference_engine = f"unknown: {e}"
    return {"cpu": cpu, "cores": os.cpu_count(), "memory_gib": mem, "platform": platform.platform(),
            "python": platform.python_version(), "versions": versions,
            "reference_engine": reference_engine,
            "load_average_at_start": list(os.getloadavg()), "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ",
                                                                                     time.gmtime())}


def child_env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src"), str(ROOT)] + env.get("PYTHONPATH", "").split(os.pathsep))
    env.setdefault("MPLCONFIGDIR", str(ROOT / ".cache" / "matplotlib"))
    env["HOME"] = str(CACHE / "home")  # simulators that write configs or caches under HOME write them here
    (CACHE / "home").mkdir(parents=True, exist_ok=True)
    return env


def child(script: str, *args: str, timeout: float = 3600) -> dict:
    """Run ``python benchmarks/<script> --child args...``; it prints one JSON object as its last line."""
    cmd = [sys.executable, str(HERE / script), "--child", *args]
    t = time.perf_counter()
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=child_env(), cwd=ROOT)
    except subprocess.TimeoutExpired:
        return {"ok": False, "error": f"timed out after {timeout:.0f} s", "args": list(args)}
    wall = time.perf_counter() - t
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    if out.returncode != 0 or not lines:
        tail = (out.stderr or out.stdout).strip().splitlines()[-3:]
        return {"ok": False, "error": " | ".join(tail) or f"exit {out.returncode}", "args": list(args)}
    r = json.loads(lines[-1])
    r.setdefault("ok", True)
    r["process_wall_s"] = wall
    return r


_BASELINE: list[float] = []


def current_rss_mib() -> float:
    try:
        return int(Path("/proc/self/statm").read_text().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError):
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def mark_baseline() -> None:
    """Call after the imports: ``emit`` then also reports the peak above this resident size, and the peak
    of this process's whole tree (sampled every 0.2 s)."""
    _BASELINE[:] = [current_rss_mib()]
    threading.Thread(target=_sample_tree, daemon=True).start()


_TREE = {"peak_rss_mib": 0.0, "peak_processes": 0}


def _descendants(pid: int) -> list[int]:
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        try:
            for task in Path(f"/proc/{p}/task").iterdir():
                todo += [int(c) for c in (task / "children").read_text().split()]
        except OSError:
            pass
    return out


def live_descendants_cpu() -> float:
    """CPU seconds of the processes below this one that have not been waited for yet (user and system, their
    own and that of their waited-for children: fields 14-17 of /proc/PID/stat). Once such a process is waited
    for, its seconds move to RUSAGE_CHILDREN: every second is counted once."""
    total = 0
    for pid in _descendants(os.getpid())[1:]:
        try:
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue  # ended (and waited for) since it was listed
        total += sum(int(f) for f in fields[11:15])  # utime stime cutime cstime (fields 14-17)
    return total / os.sysconf("SC_CLK_TCK")


def _sample_tree() -> None:
    """The largest total resident size of this process and all its descendants (a Lava graph runs one Python
    process per Lava process; a Brian2 standalone binary is one child), and how many processes that was."""
    page = os.sysconf("SC_PAGE_SIZE") / 2**20
    while True:
        total, n = 0.0, 0
        for p in _descendants(os.getpid()):
            try:
                total += int(Path(f"/proc/{p}/statm").read_text().split()[1]) * page
                n += 1
            except (OSError, ValueError, IndexError):
                pass
        if total > _TREE["peak_rss_mib"]:
            _TREE.update(peak_rss_mib=total, peak_processes=n)
        _TREE["max_processes"] = max(_TREE.get("max_processes", 0), n)
        time.sleep(0.2)


def peak_rss_mib() -> float:
    """This process's peak resident size (VmHWM: unlike ru_maxrss, not inherited from the parent over exec)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except (OSError, ValueError):
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def emit(result: dict) -> None:
    """A child's last line: its result, with its own peak memory and that of its largest child process (a Brian2
    standalone binary, or a compiler while it builds one); ``peak_above_baseline_mib`` adds the two."""
    result["peak_rss_mib"] = peak_rss_mib()
    # the largest child process (a Brian2 standalone binary), which runs while this process holds its own arrays
    result["children_peak_rss_mib"] = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    if _TREE["peak_processes"]:
        result["tree_peak_rss_mib"] = _TREE["peak_rss_mib"]  # this process and its descendants, sampled
        result["tree_processes_at_peak"] = _TREE["peak_processes"]
        result["tree_max_processes"] = _TREE.get("max_processes", 0)
    if _BASELINE:
        result["baseline_rss_mib"] = _BASELINE[0]
        result["peak_above_baseline_mib"] = result["peak_rss_mib"] - _BASELINE[0] + result["children_peak_rss_mib"]
    sys.stdout.write("\n" + json.dumps(result, default=io._json_default) + "\n")
    sys.stdout.flush()


def run_sampled(cmd: list[str], cwd) -> tuple[float, float | None]:
    """Run ``cmd``; (wall seconds, its peak resident MiB sampled from /proc every millisecond, None if unseen)."""
    t = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    peak = None
    status = Path(f"/proc/{proc.pid}/status")
    while proc.poll() is None:
        try:
            for line in status.read_text().splitlines():
                if line.startswith("VmHWM:"):
                    peak = max(peak or 0.0, int(line.split()[1]) / 1024)
        except (OSError, ValueError):
            pass
        time.sleep(0.001)
    wall = time.perf_counter() - t
    if proc.returncode != 0:
        raise RuntimeError(f"{cmd[0]} exited with {proc.returncode}")
    return wall, peak


def synaptic_events(network, result) -> int:
    """Spikes sent times the synapses each one crosses, over every projection (all trials)."""
    total = 0
    for p in network.projections:
        s = result.spikes[p.pre]
        if len(s):
            out_degree = p.fan_out()
            total += int(out_degree[s[:, 2]].sum())
    return total


def timed(fn, *args, **kwargs):
    """(result, wall seconds, CPU seconds of this process)."""
    w, c = time.perf_counter(), time.process_time()
    r = fn(*args, **kwargs)
    return r, time.perf_counter() - w, time.process_time() - c


def write(name: str, data: dict) -> Path:
    return io.write_json(RESULTS / f"{name}.json", data)


def pyplot():
    os.environ.setdefault("MPLCONFIGDIR", str(ROOT / ".cache" / "matplotlib"))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, name: str) -> Path:
    path = RESULTS / f"{name}.png"
    io.atomic_write(path, lambda p: fig.savefig(p, format="png", dpi=120, bbox_inches="tight"))
    return path


def backend_names() -> list[str]:
    from rankorder import backends

    return list(backends.names())


def available(name: str) -> str | None:
    """None if backend ``name`` can be used here, else why not."""
    from rankorder import backends

    try:
        backends.get(name)
    except Exception as e:  # BackendUnavailable or an import failure: reported, not fatal
        return str(e)
    return None


def rng(seed: int) -> np.random.Generator:
    return np.random.default_rng(seed)
