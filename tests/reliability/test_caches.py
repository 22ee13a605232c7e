"""Caches that cannot be planted: one variable, private folders, the compiled kernel checked before loading."""

import hashlib
import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from rankorder import cache

SRC = str(Path(cache.__file__).parents[1])

KERNEL = """
import sys
from rankorder.backends.numpy import kernel
lib = kernel.load()
print(kernel.error() or lib.path)
"""


def _load_kernel(env):
    p = subprocess.run([sys.executable, "-c", KERNEL], capture_output=True, text=True, env=env, timeout=900)
    assert p.returncode == 0, p.stderr
    return p.stdout.strip()


@pytest.fixture
def env(tmp_path):
    e = {k: v for k, v in os.environ.items() if not k.startswith("RANKORDER_")}
    e["RANKORDER_CACHE"] = str(tmp_path / "cache")
    e["PYTHONPATH"] = SRC  # this checkout's package in the child too
    return e


def test_one_variable_names_every_cache(tmp_path, monkeypatch):
    from rankorder.backends.brian2.simulator import cache_root

    monkeypatch.setenv("RANKORDER_CACHE", str(tmp_path / "c"))
    assert cache.root() == tmp_path / "c" and cache_root() == tmp_path / "c"
    monkeypatch.delenv("RANKORDER_CACHE")
    default = cache.root()  # the tests run from a writable checkout: its own .cache/, wherever the checkout is
    assert default == Path(cache.__file__).resolve().parents[2] / ".cache" and cache_root() == default
    assert not default.name.startswith("rankorder-")  # never the old predictable /tmp/rankorder-<uid>


def test_kernel_is_built_private_and_a_planted_library_is_rebuilt(env, tmp_path):
    loaded = _load_kernel(env)
    if not loaded.endswith(".so"):
        pytest.skip(f"no compiled kernel here: {loaded}")
    d = tmp_path / "cache" / "numpy-kernel"
    so = d / os.path.basename(loaded)
    assert os.path.dirname(loaded) == str(d) and stat.S_IMODE(d.stat().st_mode) == 0o700
    assert so.with_suffix(".sha256").read_text().strip() == hashlib.sha256(so.read_bytes()).hexdigest()
    marker = tmp_path / "planted-ran"
    src = tmp_path / "evil.c"
    src.write_text(f'#include <stdio.h>\n__attribute__((constructor)) static void f(void) '
                   f'{{ FILE *o = fopen("{marker}", "w"); if (o) fclose(o); }}\n')
    subprocess.run(["cc", "-shared", "-fPIC", str(src), "-o", str(so)], check=True)
    assert _load_kernel(env) == str(so)  # rebuilt in place: the recorded sha256 did not match
    assert not marker.exists()


def test_a_folder_others_can_write_is_not_trusted(env, tmp_path):
    d = tmp_path / "cache" / "numpy-kernel"
    d.mkdir(parents=True)
    os.chmod(d, 0o777)
    loaded = _load_kernel(env)
    if not loaded.endswith(".so"):
        pytest.skip(f"no compiled kernel here: {loaded}")
    assert os.path.dirname(loaded) != str(d) and not list(d.iterdir())
    assert cache.unsafe(d) is not None


def _plant(so, marker, tmp_path, body=""):
    """A library at ``so`` whose constructor writes ``marker``, with the sha256 record a real build leaves."""
    src = tmp_path / "planted.c"
    src.write_text(f'#include <stdio.h>\n__attribute__((constructor)) static void f(void) '
                   f'{{ FILE *o = fopen("{marker}", "w"); if (o) fclose(o); }}\n{body}\n')
    subprocess.run(["cc", "-shared", "-fPIC", str(src), "-o", str(so)], check=True)
    so.with_suffix(".sha256").write_text(hashlib.sha256(so.read_bytes()).hexdigest() + "\n")


def _kernel_here(env):
    loaded = _load_kernel(env)
    if not loaded.endswith(".so"):
        pytest.skip(f"no compiled kernel here: {loaded}")
    return Path(loaded)


def test_a_root_others_can_write_is_never_used_for_the_kernel(env, tmp_path):
    """The kernel folder is private, but its parent is world-writable: whoever can write the parent can swap the
    folder, so a planted library there, with its sha256 recorded as a build would, is never loaded."""
    so = _kernel_here(env)
    root = tmp_path / "cache"
    marker = tmp_path / "planted-ran"
    _plant(so, marker, tmp_path)
    os.chmod(root, 0o777)
    p = subprocess.run([sys.executable, "-c", KERNEL], capture_output=True, text=True, env=env, timeout=900)
    assert p.returncode == 0 and not marker.exists(), p.stderr
    assert not p.stdout.strip().startswith(str(root)) and p.stdout.strip().endswith(".so"), p.stdout
    assert p.stderr == (f"rankorder: warning: not using the cache folder {str(so.parent)!r}: {str(root)!r} is "
                        f"writable by others (mode 777); using a private temporary folder for this run\n")
    os.chmod(root, 0o755)  # a root only its owner can write is used again
    os.chmod(so.parent, 0o770)  # ... but not with a kernel folder its group can write
    p = subprocess.run([sys.executable, "-c", KERNEL], capture_output=True, text=True, env=env, timeout=900)
    assert p.returncode == 0 and not marker.exists() and "writable by others (mode 770)" in p.stderr, p.stderr


@pytest.mark.parametrize("kind", ["no entry points", "not a library"])
def test_a_broken_library_with_its_recorded_sha256_is_rebuilt(env, tmp_path, kind):
    so = _kernel_here(env)
    if kind == "no entry points":
        _plant(so, tmp_path / "ran", tmp_path, "int not_the_kernel = 1;")
    else:
        so.write_bytes(b"\x7fELF garbage")
        so.with_suffix(".sha256").write_text(hashlib.sha256(so.read_bytes()).hexdigest())
    p = subprocess.run([sys.executable, "-c", KERNEL], capture_output=True, text=True, env=env, timeout=900)
    assert p.returncode == 0 and p.stderr == "", p.stderr
    assert p.stdout.strip().endswith(".so") and p.stdout.strip() != str(so)  # a fresh path: dlopen keeps the old
    assert not so.exists()  # removed: the next process builds it again in the cache
    assert _load_kernel(env) == str(so)


def _cli_with_cache(value, tmp_path):
    env = {k: v for k, v in os.environ.items() if not k.startswith("RANKORDER_")}
    env.update(RANKORDER_CACHE=value, PYTHONPATH=SRC)
    net = tmp_path / "n.json"
    if not net.exists():
        from rankorder.model import LIF, Network, save

        save(Network((LIF("n", 1, du=1.0, dv=1.0, vth=1.0),)), net)
    return subprocess.run([sys.executable, "-m", "rankorder", "network", "show", str(net)], capture_output=True,
                          text=True, env=env, timeout=900)


def test_a_cache_variable_that_cannot_hold_a_cache_is_one_line_and_exit_2(tmp_path):
    (tmp_path / "file").write_text("x")
    for value, why in [("", "must name a folder"), (str(tmp_path / "file"), "exists and is not a folder"),
                       (str(tmp_path / "file" / "under"), "Not a directory"),
                       ("/proc/rankorder-cache", "cannot hold a cache")]:
        p = _cli_with_cache(value, tmp_path)
        assert p.returncode == 2 and p.stdout == "", (value, p.stderr)
        assert p.stderr.startswith(f"rankorder: error: RANKORDER_CACHE") and p.stderr.count("\n") == 1, p.stderr
        assert why in p.stderr and "Traceback" not in p.stderr, (value, p.stderr)
    p = _cli_with_cache(str(tmp_path / "fresh"), tmp_path)
    assert p.returncode == 0 and (tmp_path / "fresh").is_dir(), p.stderr
