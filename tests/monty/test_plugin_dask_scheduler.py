"""The benchmark on an external ``dask scheduler`` with two ``dask worker`` processes gives the local run's table."""

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow


def _benchmark(out, env, *extra):
    cmd = [sys.executable, "-m", "rankorder.monty", "benchmark", "--objects", "bread,duck", "--arms", "stock,packet",
           "--quick", "--seeds", "1", "--noise-levels", "0.002", "--no-progress", "--out", str(out), *extra]
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=1500)
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads((out / "protocol.json").read_text())


def _episodes(result):
    return {k: [{f: e[f] for f in ("object", "result", "matching_steps", "monty_steps")} for e in v]
            for k, v in result["episodes"].items()}


def test_external_scheduler_gives_the_local_table(tmp_path, child_env):
    env = child_env(RANKORDER_CACHE=str(tmp_path / "cache"), MUJOCO_GL="egl", OMP_NUM_THREADS="1")
    local = _benchmark(tmp_path / "local", env)
    dask = str(Path(sys.executable).with_name("dask"))
    sched_file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen([dask, "scheduler", "--scheduler-file", str(sched_file), "--no-dashboard", "--port", "0"],
                              env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        for _ in range(600):
            if sched_file.is_file() and sched_file.stat().st_size:
                break
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        procs.append(subprocess.Popen([dask, "worker", address, "--nworkers", "2", "--nthreads", "1", "--no-dashboard"],
                                      env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        remote = _benchmark(tmp_path / "remote", env, "--scheduler", address)
    finally:
        for p in procs[::-1]:
            p.terminate()
            p.wait(timeout=60)
    assert (tmp_path / "remote" / "table.md").read_text() == (tmp_path / "local" / "table.md").read_text()
    assert _episodes(remote) == _episodes(local)
