"""Backends declared in one place: settings checked by their declaration, `rankorder backends` printing it,
the conformance matrix reading it."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rankorder import backends
from rankorder.backends.numpy import BACKEND as REFERENCE
from rankorder.backends.numpy import kernel
from rankorder.commands.backends import backend_table
from rankorder.conformance import scenarios
from rankorder.conformance.matrix import configurations, declaration
from rankorder.errors import BackendUnavailable, RankorderError

ENV = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[2] / "src"))


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "rankorder", *args], capture_output=True, text=True, env=ENV)


def test_every_backend_declares_itself_and_compile_reads_it():
    for name in backends.names():
        d = declaration(name)
        assert d.name == name and d.settings and d.configurations
        try:
            assert backends.get(name).declaration is d
        except BackendUnavailable:
            pass
    for name, cfg in configurations():
        assert declaration(name).check(cfg.settings)  # every setting a configuration uses is declared


def test_settings_are_checked_by_name_and_choice():
    net, _ = scenarios.single_lif()
    with pytest.raises(RankorderError, match=r"engine must be one of \['auto', 'c', 'numpy'\], got 'gpu'"):
        REFERENCE.compile(net, engine="gpu")
    with pytest.raises(RankorderError, match="takes settings precision, engine, seed, quantised, threads; got"):
        REFERENCE.compile(net, target="numpy")
    with pytest.raises(RankorderError, match="seed must be an integer"):
        REFERENCE.compile(net, precision="fixed", seed="x")


def test_numpy_engine_is_a_setting():
    net, runs = scenarios.delays_and_inhibition()
    assert REFERENCE.compile(net, engine="numpy").engine == "numpy"
    if kernel.load() is None:
        with pytest.raises(RankorderError, match="engine 'c' is not available"):
            REFERENCE.compile(net, engine="c")
        return
    assert REFERENCE.compile(net, engine="c").engine == "c"
    assert REFERENCE.compile(net).engine == "c"  # auto: the kernel when it builds


def test_result_times_are_steps_times_dt():
    net, runs = scenarios.single_lif()
    r = REFERENCE.compile(net).run(**runs[0])
    assert np.array_equal(r.times("n"), r.spikes["n"][:, 1] * net.dt) and r.times("n").size > 0
    assert np.allclose(r.times("in"), np.array([1, 2, 3, 10, 20]) * 1e-3)


def test_missing_package_names_what_to_install(monkeypatch):
    monkeypatch.setitem(backends.REGISTRY, "ghost", ("rankorder.backends.ghost", "no_such_package_xyz",
                                                     "no-such-package"))
    with pytest.raises(BackendUnavailable, match="pip install no-such-package"):
        backends.get("ghost")
    rows = {r["name"]: r for r in backend_table()}
    assert rows["ghost"]["available"] is False and rows["ghost"]["install"] == "pip install no-such-package"
    assert [c["level"] for c in rows["brian2"]["configurations"]] == ["exact"] * 3


def test_backends_command_lists_every_backend():
    p = _cli("backends")
    assert p.returncode == 0, p.stderr
    for name in backends.names():
        assert any(line.startswith(name + " ") for line in p.stdout.splitlines()), p.stdout
    assert "target=numpy|cython|cpp_standalone" in p.stdout and "pynn-nest" in p.stdout


def test_backends_json_lists_settings_with_types_and_choices_and_a_level_per_configuration():
    p = _cli("backends", "--json")
    assert p.returncode == 0, p.stderr
    rows = {r["name"]: r for r in json.loads(p.stdout)}
    lava = {s["name"]: s for s in rows["lava"]["settings"]}
    assert lava["precision"]["choices"] == ["floating", "fixed"] and lava["graph"]["choices"] == ["stock", "cpu-custom"]
    assert lava["quantised"]["hidden"] and lava["max_batch"]["type"] == "int"
    assert {s["name"]: s["choices"] for s in rows["numpy"]["settings"]}["engine"] == ["auto", "c", "numpy"]
    levels = {c["id"]: c["level"] for r in rows.values() for c in r["configurations"]}
    assert levels == {"numpy-engines": "exact", "lava": "exact", "lava-fixed": "exact", "lava-cpu-custom": "exact",
                      "lava-cpu-custom-fixed": "exact", "pynn-nest": "statistical",
                      "pynn-brian2": "statistical", "brian2-numpy": "exact", "brian2-cython": "exact",
                      "brian2-cpp_standalone": "exact"}
    fixed = next(c for c in rows["lava"]["configurations"] if c["id"] == "lava-fixed")
    assert fixed["learning"] is None  # fixed-point learning too is exact: Lava's random numbers, reproduced
