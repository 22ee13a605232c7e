"""Signals: SIGTERM is Ctrl-C (exit 143, one line, nothing half-written); Lava's workers never outlive a run.

Each command runs in its own session, so that a signal can go to its whole
process group, as a terminal's Ctrl-C or ``timeout`` sends it.
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import rankorder

SRC = str(Path(rankorder.__file__).parents[1])  # this checkout's package, in the child process too


def _env():
    return {**{k: v for k, v in os.environ.items() if not k.startswith("RANKORDER_")}, "PYTHONPATH": SRC}


def _start(args, **kw):
    return subprocess.Popen([sys.executable, *args], env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, **kw)


def _alive(marker: str) -> list[int]:
    """Processes (not zombies) whose command line holds ``marker``: a forked worker keeps its parent's."""
    found = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            if marker in (d / "cmdline").read_bytes().decode(errors="replace") and \
                    (d / "stat").read_text().rsplit(")", 1)[1].split()[0] != "Z":
                found.append(int(d.name))
        except OSError:
            pass
    return found


def _poll(condition, timeout: float, what: str):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = condition()
        if value:
            return value
        time.sleep(0.005)
    pytest.fail(f"timed out after {timeout} s waiting for {what}")


def _cleanup(p, marker):
    if p.poll() is None:
        os.killpg(p.pid, signal.SIGKILL)
        p.wait()
    for pid in _alive(marker):
        os.kill(pid, signal.SIGKILL)


def test_sigterm_while_a_run_is_written_exits_143_and_removes_the_partial_folder(tmp_path):
    out = tmp_path / "out"
    p = _start(["-m", "rankorder", "experiment", "traversal", "--backend", "numpy", "--trials", "400",
                "--no-progress", "--out", str(out)])
    try:
        _poll(lambda: list(out.glob(".traversal.partial-*")), 300, "the partial run folder")
        os.killpg(p.pid, signal.SIGTERM)
        _, err = p.communicate(timeout=60)
    finally:
        _cleanup(p, str(out))
    assert p.returncode == 143 and err == "rankorder: terminated\n", (p.returncode, err[-2000:])
    assert not list(out.glob(".traversal.*")) and not (out / "traversal").exists()


def test_sigterm_during_the_computation_exits_143_and_leaves_nothing(tmp_path):
    """As ``timeout -s TERM 5 rankorder experiment traversal ...`` does, once the command runs (its OUT exists)."""
    out = tmp_path / "out"
    p = _start(["-m", "rankorder", "experiment", "traversal", "--backend", "numpy", "--trials", "4000",
                "--no-progress", "--out", str(out)])
    try:
        _poll(out.exists, 300, "the command to claim its OUT")
        os.killpg(p.pid, signal.SIGTERM)
        _, err = p.communicate(timeout=60)
    finally:
        _cleanup(p, str(out))
    assert p.returncode == 143 and err == "rankorder: terminated\n", (p.returncode, err[-2000:])
    assert not out.exists()  # the folder the command made for OUT, empty, is removed again


def _lava_run(out):
    return _start(["-m", "rankorder", "experiment", "traversal", "--backend", "lava", "--trials", "2", "--train",
                   "1", "--no-progress", "--out", str(out)])


@pytest.mark.slow
@pytest.mark.parametrize("sig, code, line", [(signal.SIGINT, 130, "rankorder: interrupted"),
                                             (signal.SIGTERM, 143, "rankorder: terminated")])
def test_an_interrupted_lava_run_stops_its_workers_and_exits(tmp_path, sig, code, line):
    pytest.importorskip("lava")
    out = str(tmp_path / "lava-out")
    p = _lava_run(out)
    try:
        _poll(lambda: len(_alive(out)) >= 4, 600, "Lava's workers")  # the runtime is up
        os.killpg(p.pid, sig)  # the whole group, workers too, as a terminal or timeout does
        t0 = time.monotonic()
        _, err = p.communicate(timeout=60)
        took = time.monotonic() - t0
        _poll(lambda: not _alive(out), 10, "the workers to exit")
    finally:
        _cleanup(p, out)
    assert p.returncode == code and err.splitlines()[-1:] == [line], (p.returncode, err[-2000:])
    assert len(err.splitlines()) <= 3 and "Traceback" not in err, err
    assert took < 10, took


@pytest.mark.slow
def test_lava_workers_die_with_a_killed_rankorder(tmp_path):
    pytest.importorskip("lava")
    out = str(tmp_path / "lava-out")
    p = _lava_run(out)
    try:
        _poll(lambda: len(_alive(out)) >= 4, 600, "Lava's workers")
        p.kill()  # SIGKILL to rankorder alone: no handler runs, only the kernel's parent-death signal
        p.wait(timeout=30)
        _poll(lambda: not _alive(out), 10, "the workers to die with their parent")
    finally:
        _cleanup(p, out)


@pytest.mark.slow
def test_lava_workers_die_with_a_killed_bundle_loader(tmp_path):
    pytest.importorskip("lava")
    from rankorder.deploy.loihi2 import export
    from rankorder.commands.export import loihi2_training
    from rankorder.traversal import traversal_network

    net = traversal_network(3, 2, levels=8)
    bundle = export(net, tmp_path / "killed-loader-bundle", training=loihi2_training(net)).parent
    np.savez(tmp_path / "stim.npz", contacts=np.zeros((1, 200000, 3), bool))
    p = _start([str(bundle / "load_bundle.py"), str(bundle), "--stimulus", str(tmp_path / "stim.npz"), "--steps",
                "200000", "--out", str(tmp_path / "o.npz")])
    try:
        _poll(lambda: len(_alive(str(bundle))) >= 4, 600, "the loader's Lava workers")
        p.kill()
        p.wait(timeout=30)
        _poll(lambda: not _alive(str(bundle)), 10, "the workers to die with the loader")
    finally:
        _cleanup(p, str(bundle))
