"""One error path: each bad input is one stderr line and exit 2; Ctrl-C is exit 130; outputs never mix."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from rankorder import runs
from tests.reliability.corpus import BASE, assert_refused_in_one_line, run_cli

SRC = str(Path(runs.__file__).parents[1])  # this checkout's package, in a child process too


def _refused(args, fragment=""):
    code, out, err = run_cli([str(a) for a in args])
    assert_refused_in_one_line(code, err, args)
    assert fragment in err, err
    return err


def _net(tmp_path, name="n.json", **top):
    p = tmp_path / name
    p.write_text(json.dumps({**BASE, **top}))
    return p


def test_bad_network_files(tmp_path):
    (tmp_path / "bin.json").write_bytes(os.urandom(64) + b"\x00")
    (tmp_path / "u16.json").write_text(json.dumps(BASE), encoding="utf-16")
    (tmp_path / "deep.json").write_text("[" * 100_000 + "]" * 100_000)
    doc = json.loads(json.dumps(BASE))
    k = next(i for i, p in enumerate(doc["projections"]) if p["connector"] == "explicit")
    doc["projections"][k]["synapses"] = "0,1"
    (tmp_path / "syn.json").write_text(json.dumps(doc))
    doc["projections"][k]["synapses"] = [[0.5, 1]]
    (tmp_path / "half.json").write_text(json.dumps(doc))
    for name, fragment in [("bin.json", "is binary"), ("u16.json", "is UTF-16"), ("deep.json", "nested too deeply"),
                           ("syn.json", f"projections[{k}].synapses must be a list"),
                           ("half.json", "synapses[0] must hold integer indices")]:
        _refused(["network", "show", tmp_path / name], fragment)
    _refused(["network", "show", _net(tmp_path, projection=[])], "unknown field 'projection'; did you mean "
                                                                 "'projections'?")
    _refused(["network", "show", _net(tmp_path, dt=10.0)], "network.dt must be a finite number in [1e-06, 0.1]")


def test_sizes_and_counts_are_bounded(tmp_path):
    _refused(["network", "build", "--classes", "1000000000", "--out", tmp_path / "n.json"], "--classes must be <=")
    _refused(["network", "build", "--classes", "20000", "--features", "50", "--out", tmp_path / "n.json"],
             "needs an estimated")
    _refused(["network", "build", "--out", tmp_path], "is a directory")
    _refused(["experiment", "traversal", "--trials", "99999999999999999999", "--out", tmp_path],
             "--trials must be <=")
    _refused(["experiment", "noise", "--repeats", "100000000000", "--out", tmp_path], "--repeats must be <=")
    _refused(["--max-memory", "1K", "network", "show", _net(tmp_path, "show.json")], "more than the 1 KiB of --max-memory")
    assert not (tmp_path / "n.json").exists()


def test_options_that_do_not_apply_are_refused(tmp_path):
    _refused(["experiment", "traversal", "--target", "bogus", "--out", tmp_path], "takes no backend settings")
    _refused(["experiment", "traversal", "--precision", "fixed", "--out", tmp_path], "takes no backend settings")
    _refused(["experiment", "h1", "--method", "temporal,,dense", "--out", tmp_path], "empty method name")
    (tmp_path / "file").write_text("x")
    _refused(["experiment", "traversal", "--out", tmp_path / "file"], "exists and is not a directory")
    _refused(["experiment", "traversal", "--out", ""], "--out must not be empty")


def test_import_nir_of_random_bytes(tmp_path):
    (tmp_path / "g.nir").write_bytes(os.urandom(4096))
    _refused(["import", "nir", tmp_path / "g.nir"], "g.nir")
    assert not (tmp_path / "g.json").exists()


def test_export_never_mixes_two_artifacts(tmp_path):
    net, out = _net(tmp_path), tmp_path / "out"
    assert run_cli(["export", str(net), "--target", "nir", "--out", str(out)])[0] == 0
    first = sorted(p.name for p in out.iterdir())
    _refused(["export", net, "--target", "loihi2", "--out", out], "is not empty")
    assert sorted(p.name for p in out.iterdir()) == first
    assert run_cli(["export", str(net), "--target", "loihi2", "--out", str(out), "--force"])[0] == 0
    again = sorted(p.name for p in out.iterdir())
    assert "manifest.json" in again and not set(first) & set(again)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_a_second_writer_is_refused_and_partials_are_removed(tmp_path):
    (tmp_path / ".traversal.partial-dead").mkdir()
    (tmp_path / ".traversal.partial-dead" / "result.json").write_text("{}")
    child = subprocess.Popen([sys.executable, "-c", "import sys, time; from rankorder import runs; "
                              "runs.claim(sys.argv[1]); print('held', flush=True); time.sleep(30)", str(tmp_path)],
                             stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "held"
        _refused(["experiment", "traversal", "--trials", "2", "--train", "2", "--out", tmp_path],
                 "another rankorder process is writing")
    finally:
        child.kill()
        child.wait()
    code, _, err = run_cli(["experiment", "traversal", "--trials", "2", "--train", "2", "--out", str(tmp_path),
                            "--no-progress"])
    assert code == 0, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["traversal"]  # the killed run's partial folder is gone
    runs.release()


def test_exact_stderr_of_a_bad_file(tmp_path):
    (tmp_path / "bin.json").write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00")
    p = subprocess.run([sys.executable, "-m", "rankorder", "network", "show", str(tmp_path / "bin.json")],
                       capture_output=True, text=True)
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr == f"rankorder: error: network file {str(tmp_path / 'bin.json')!r} is binary (a NUL byte at " \
                       f"offset 8), not text\n"


def test_ctrl_c_exits_130_and_says_so(tmp_path):
    p = subprocess.Popen([sys.executable, "-m", "rankorder", "experiment", "noise", "--trials", "20000", "--repeats",
                          "50", "--out", str(tmp_path), "--no-progress"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    time.sleep(3)
    if p.poll() is not None:
        pytest.fail(f"finished before the interrupt: {p.returncode} {p.stderr.read()}")
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130 and err == "rankorder: interrupted\n"
    assert not list(tmp_path.iterdir())  # nothing half-written


def test_a_missing_required_number_is_named_as_missing(tmp_path):
    doc = {k: v for k, v in BASE.items() if k != "schema_version"}
    (tmp_path / "n.json").write_text(json.dumps(doc))
    err = _refused(["network", "show", tmp_path / "n.json"], "network: missing field 'schema_version'")
    assert "Ellipsis" not in err


def test_an_overflowing_sigma_is_one_line_without_a_warning_or_an_array(tmp_path):
    err = _refused(["experiment", "traversal", "--sigma", "1e308", "--trials", "2", "--train", "2", "--out",
                    tmp_path], "sigma = 1e+308 makes the noisy features overflow")
    assert "Warning" not in err and "[[" not in err
    from rankorder import validation

    with pytest.raises(runs.RankorderError) as e:
        a = np.ones((300, 300))
        a[7, 3] = -np.inf
        validation.features(a, ndim=None)
    assert str(e.value) == "feature_vector must be finite, got -inf at index [7, 3] of an array of shape (300, 300)"


def test_nir_export_is_refused_before_anything_is_allocated(tmp_path):
    import tracemalloc

    from rankorder.deploy.nir.exporting import to_graph
    from rankorder.model import LIF, Network, Projection

    n = 2_000_000  # a one-to-one projection; NIR's Linear is dense: 2e6 x 2e6
    net = Network((LIF("a", n, du=1.0, dv=1.0, vth=1.0), LIF("b", n, du=1.0, dv=1.0, vth=1.0)),
                  projections=(Projection("p", "a", "b", "one_to_one", 0.5),))
    tracemalloc.start()
    try:
        with pytest.raises(runs.RankorderError, match="projection 'p' as a dense NIR Linear of 2,000,000 x"):
            to_graph(net)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 4 * 2**20, peak  # a population's fields alone would be 16 MB each


def _holding(code: str, folder):
    """A second process that runs ``code`` (holding a lock under ``folder``) and keeps it."""
    p = subprocess.Popen([sys.executable, "-c", "import sys, time; from rankorder import runs; d = sys.argv[1]; "
                          f"{code}; print('held', flush=True); time.sleep(60)", str(folder)],
                         stdout=subprocess.PIPE, text=True, env={**os.environ, "PYTHONPATH": SRC})
    assert p.stdout.readline().strip() == "held"
    return p


def test_an_export_locks_its_out_folder_not_the_folder_above(tmp_path):
    net = _net(tmp_path)
    holder = _holding("held = runs.locked(d); held.__enter__()", tmp_path)  # what an export into a sibling held
    try:
        code, _, err = run_cli(["export", str(net), "--target", "nir", "--out", str(tmp_path / "b")])
        assert code == 0, err
    finally:
        holder.kill()
        holder.wait()
    holder = _holding("runs.claim(d + '/b')", tmp_path)
    try:
        _refused(["export", net, "--target", "nir", "--out", tmp_path / "b", "--force"],
                 "another rankorder process is writing into")
    finally:
        holder.kill()
        holder.wait()
