import json
import subprocess
import sys

import pytest


def rankorder(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "rankorder", *args], capture_output=True, text=True, cwd=cwd)


def test_traversal_json_and_files(tmp_path):
    p = rankorder("experiment", "traversal", "--trials", "30", "--train", "10", "--out", str(tmp_path), "--json")
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    assert r["temporal_accuracy"] >= 0.9 and "dense_accuracy" in r and "per_object" in r
    d = tmp_path / "traversal"
    assert json.loads((d / "result.json").read_text()) == r
    assert (d / "traversal.png").read_bytes()[:4] == b"\x89PNG"
    assert "Temporal (paper)" in (d / "table.md").read_text()
    assert not list(d.glob(".*tmp"))


def test_reproduce_writes_report(tmp_path):
    p = rankorder("reproduce", "--out", str(tmp_path))
    assert p.returncode == 0, p.stderr
    report = (tmp_path / "REPORT.md").read_text()
    for name in ("traversal", "noise", "lambda", "network/traversal"):
        d = tmp_path / name
        table = (d / "table.md").read_text().strip()
        assert table and table in report, name  # the report shows each run's own table, not a copy of old numbers
        assert (d / f"{d.name}.png").stat().st_size > 0 and (d / "REPORT.md").exists()
    metrics = json.loads((tmp_path / "network" / "traversal" / "metrics.json").read_text())
    for row in metrics["energy"]:  # every priced profile of the network run is in the energy table
        assert f"`{row['profile']}`" in report
    assert {"spinnaker1_system", "spinnaker1_incremental"} <= {row["profile"] for row in metrics["energy"]}


@pytest.mark.parametrize("args, fragment", [
    (["experiment", "traversal", "--trials", "-3"], "trials must be >= 1, got -3"),
    (["experiment", "traversal", "--trials", "abc"], "--trials"),
    (["experiment", "noise", "--train", "0"], "train"),
    (["experiment", "lambda", "--alpha", "2"], "alpha"),
    (["experiment", "traversal", "--backend", "nope"], "backend"),
    (["experiment", "traversal", "--sigma", "-1"], "sigma"),
    (["experiment", "nope"], "No such command"),
    (["experiment", "traversal", "--backend", "numpy", "--contact-interval", "0.005", "--trials", "2", "--train", "2"],
     "training traversal 0, contact 1 comes 0.005 s after contact 0; the network needs at least 0.021 s"),
    (["experiment", "traversal", "--contact-interval", "0"], "contact_interval"),
])
def test_user_mistakes_exit_2_with_one_line(args, fragment, tmp_path):
    p = rankorder(*args, "--out", str(tmp_path)) if args[1] != "nope" else rankorder(*args)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in p.stderr
    assert fragment in lines[0]
    assert not list(tmp_path.rglob("result.json"))


def test_network_build_show_and_malformed_file(tmp_path):
    p = rankorder("network", "build", "--out", str(tmp_path / "n.json"), "--classes", "3")
    assert p.returncode == 0, p.stderr
    p = rankorder("network", "show", str(tmp_path / "n.json"))
    assert p.returncode == 0 and "detect_2" in p.stdout and "STDP" in p.stdout
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "rankorder-network", "schema_version": 1, "dt": 0.001, '
                   '"populations": [{"name": "a", "size": 2}]}')
    p = rankorder("network", "show", str(bad))
    assert p.returncode == 2 and p.stderr.strip().count("\n") == 0
    assert "populations[0]: missing field 'du'" in p.stderr


def test_traversal_on_the_network_writes_a_run_directory(tmp_path):
    p = rankorder("experiment", "traversal", "--backend", "numpy", "--trials", "10", "--train", "5",
                  "--out", str(tmp_path), "--json")
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    assert "agreement_with_algorithm" in r
    from rankorder.runs import network_from

    trained = network_from(tmp_path / "traversal")
    assert trained.projection("order_0").weights.max() > 1.0  # learned away from w_init = 1
