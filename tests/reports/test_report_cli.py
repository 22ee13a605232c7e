"""`rankorder experiment traversal --backend numpy` then `rankorder report`: counts checked against the NIX spikes."""

import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest

from pathlib import Path

import rankorder as rankorder_pkg
from rankorder.model import load
from tests.reports.test_report_html import CHROMIUM, in_chromium, markdown_counts


SRC = str(Path(rankorder_pkg.__file__).resolve().parents[1])  # the code under test, not an installed copy


def rankorder(*args, cwd=None):
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.run([sys.executable, "-m", "rankorder", *args], capture_output=True, text=True, cwd=cwd,
                          env=env)


def cli(*args):
    """``rankorder ARGS`` in this process: (exit code, stdout, stderr)."""
    import contextlib
    import io

    from rankorder.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), pytest.raises(SystemExit) as e:
        main(list(args))
    return e.value.code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def runs_dir(tmp_path_factory):
    """a: the command line in a fresh process; b (same seed), c (seed 1), alg (host algorithm): in process."""
    root = tmp_path_factory.mktemp("runs")
    small = ["--trials", "12", "--train", "8", "--no-progress"]
    p = rankorder("experiment", "traversal", *small, "--backend", "numpy", "--out", str(root / "a"))
    assert p.returncode == 0, p.stderr
    for name, extra in (("b", ["--backend", "numpy"]), ("c", ["--backend", "numpy", "--seed", "1"]), ("alg", [])):
        code, _, err = cli("experiment", "traversal", *small, *extra, "--out", str(root / name))
        assert code == 0, err
    return root


def nix_spikes_by_neo(path):
    """Spikes straight from the NIX file with neo, without rankorder's reader."""
    from neo.io import NixIO

    with NixIO(str(path), mode="ro") as f:
        block = f.read_block()
    (seg,) = block.segments
    out = {}
    for st in seg.spiketrains:
        steps = np.rint(st.times.rescale("s").magnitude / block.annotations["dt_s"]).astype(int)
        out[st.name] = np.column_stack([st.array_annotations["trial"], steps, st.array_annotations["neuron"]])
    return out, int(seg.annotations["trials"])


def md_table(report, first_header, column=None):
    """Rows of the Markdown table whose header starts with ``first_header`` (and has ``column``): {first cell: cells}."""
    lines = report.splitlines()
    start = next(i for i, l in enumerate(lines) if l.startswith(f"| {first_header} |")
                 and (column is None or f"| {column} |" in l))
    header = [c.strip() for c in lines[start].strip("|").split("|")]
    rows = {}
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip("|").split("|")]
        rows[cells[0]] = dict(zip(header, cells))
    return rows


def as_int(cell):
    return int(cell.replace(" ", ""))


def test_run_directory_is_complete(runs_dir):
    d = runs_dir / "a" / "traversal"
    files = {p.name for p in d.iterdir()}
    assert {"run.json", "network.json", "spikes.nix", "training.nix", "metrics.json", "result.json", "table.md",
            "traversal.png"} <= files
    rec = json.loads((d / "run.json").read_text())
    assert rec["backend"] == "numpy" and rec["seed"] == 0 and rec["settings"] == {}
    assert rec["versions"]["packages"]["numpy"] == np.__version__ and rec["versions"]["packages"]["neo"]
    assert not [p for p in (runs_dir / "a").iterdir() if p.name.startswith(".")]  # no staging left behind


def test_report_counts_equal_counts_from_the_nix_spikes(runs_dir):
    d = runs_dir / "a" / "traversal"
    p = rankorder("report", str(d))
    assert p.returncode == 0, p.stderr
    report = (d / "REPORT.md").read_text()
    page = (d / "report.html").read_text()
    spikes, trials = nix_spikes_by_neo(d / "spikes.nix")
    net = load(d / "network.json")
    assert trials == 24
    pops = md_table(report, "population")
    projs = md_table(report, "projection")
    metrics = json.loads((d / "metrics.json").read_text())["counts"]
    for pop, s in spikes.items():
        assert as_int(pops[pop]["spikes (total)"]) == len(s)
        assert metrics["populations"][pop]["spikes"]["total"] == len(s)
        per_trial = np.bincount(s[:, 0], minlength=trials).tolist() if len(s) else [0] * trials
        assert metrics["populations"][pop]["spikes"]["per_trial"] == per_trial
    total_events = 0
    for pr in net.projections:
        s = spikes[pr.pre]
        events = int(pr.mask.sum(axis=1)[s[:, 2]].sum()) if len(s) else 0
        total_events += events
        assert as_int(projs[pr.name]["synaptic events (total)"]) == events
        assert metrics["projections"][pr.name]["events"]["total"] == events
    totals = md_table(report, "count")
    assert as_int(totals["synaptic events"]["test run (total)"]) == total_events
    assert as_int(totals["spikes"]["test run (total)"]) == sum(len(s) for s in spikes.values())
    # the html is self-contained: every figure embedded, nothing fetched
    assert len(re.findall(r"src=[\"']data:image/png;base64,", page)) == report.count("![")
    assert not re.search(r"src=['\"](?!data:)", page) and "<link" not in page

    # the energy table: every profile with its source, the unpublished ones said so; dense vs temporal
    energy_rows = md_table(report, "profile")
    for name, source in (("loihi", "Davies et al. 2018"), ("truenorth", "Merolla et al. 2014"),
                         ("spinnaker1_system", "van Albada et al. 2018"),
                         ("spinnaker1_incremental", "Stromatias"), ("cpu_dense", "Horowitz 2014")):
        row = next(r for k, r in energy_rows.items() if f"`{name}`" in k)
        assert source in row["sources"] and row["spiking network / inference"] != "-"
    assert energy_rows["Loihi 2"]["spiking network / inference"] == "none published"
    assert energy_rows["SpiNNaker 2"]["spiking network / inference"] == "none published"
    assert "proxies" in report
    ops = md_table(report, "operation")
    assert as_int(ops["multiply-accumulates (MAC)"]["dense baseline"]) == 2 * 3
    assert as_int(ops["accumulates (AC)"]["dense baseline"]) == 2 * 3 + 2 * 3
    m = json.loads((d / "metrics.json").read_text())
    acs = float(ops["accumulates (AC)"]["spiking network"].replace(" ", ""))
    assert acs == pytest.approx(m["counts"]["totals"]["effective_acs"]["per_inference"], abs=0.05)


@pytest.mark.skipif(CHROMIUM is None, reason="no headless Chromium (make test installs chromium-headless-shell)")
def test_the_run_report_renders_in_headless_chromium(runs_dir, tmp_path):
    """Every table, cell, heading and code span of REPORT.md is in the DOM Chromium builds; every figure decodes."""
    d = runs_dir / "a" / "traversal"
    if not (d / "report.html").exists():
        assert rankorder("report", str(d)).returncode == 0
    want = markdown_counts((d / "REPORT.md").read_text())
    seen = in_chromium(d / "report.html", tmp_path)
    assert want["tables"] >= 5 and want["images"] >= 3 and len(want["headings"]) >= 5
    assert seen == dict(want, decoded=want["images"], scripts=0)


def test_compare_two_runs(runs_dir, tmp_path):
    a, b, c = (runs_dir / x / "traversal" for x in "abc")
    code, _, err = cli("report", "--compare", str(a), str(b), "--out", str(tmp_path / "same"))
    assert code == 0, err
    same = md_table((tmp_path / "same" / "REPORT.md").read_text(), "population", "Jaccard")
    net = json.loads((a / "network.json").read_text())
    assert len(same) == len(net["populations"]) + len(net["inputs"])
    for pop, r in same.items():  # the same seed on the same backend: the same spikes
        assert r["only A"] == "0" and r["only B"] == "0" and r["A"] == r["B"], pop
        assert r["Jaccard"] == ("1" if r["A"] == "0" else "1.0000"), pop  # a population silent in both: "1"
    p = rankorder("report", "--compare", str(a), str(c), "--out", str(tmp_path / "seeds"))
    assert p.returncode == 0, p.stderr
    text = (tmp_path / "seeds" / "REPORT.md").read_text()
    diff = md_table(text, "population", "Jaccard")
    assert any(r["only A"] != "0" for r in diff.values())  # another seed: other spikes
    sa, _ = nix_spikes_by_neo(a / "spikes.nix")
    sc, _ = nix_spikes_by_neo(c / "spikes.nix")
    for pop in sa:
        both = len(set(map(tuple, sa[pop])) & set(map(tuple, sc[pop])))
        assert as_int(diff[pop]["in both"]) == both
        assert as_int(diff[pop]["only A"]) == len(sa[pop]) - both
    assert "`numpy`" in text and "`1`" in text
    assert (tmp_path / "seeds" / "report.html").read_text().count("data:image/png;base64,") == 2  # energy, raster
    code, _, err = cli("report", "--compare", str(a), str(runs_dir / "alg" / "traversal"), "--out",
                       str(tmp_path / "alg"))
    assert code == 0, err
    assert "B recorded no spikes" in (tmp_path / "alg" / "REPORT.md").read_text()


def test_report_of_a_run_without_spikes(runs_dir):
    d = runs_dir / "alg" / "traversal"
    assert cli("report", str(d))[0] == 0
    assert "recorded no spikes" in (d / "REPORT.md").read_text()


@pytest.mark.parametrize("args, fragment", [
    (["report"], "needs a RUN_DIR"),
    (["report", "/nonexistent/run"], "no such run directory"),
    (["report", "--compare", "/nonexistent/a"], "--compare"),
])
def test_report_mistakes_exit_2(args, fragment):
    code, _, err = cli(*args)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], err


def test_report_of_a_directory_that_is_not_a_run(tmp_path):
    (tmp_path / "x").mkdir()
    code, _, err = cli("report", str(tmp_path / "x"))
    assert code == 2 and "not a complete run directory" in err


def test_report_with_a_bad_profile_exits_2(runs_dir, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    code, _, err = cli("report", str(runs_dir / "alg" / "traversal"), "--profile", str(bad))
    assert code == 2 and "energy profile" in err and len(err.strip().splitlines()) == 1


@pytest.mark.slow  # the whole demo; tests/test_cli.py runs reproduce in the default suite
def test_reproduce_includes_run_reports(tmp_path):
    code, _, err = cli("reproduce", "--out", str(tmp_path), "--no-progress")
    assert code == 0, err
    top = (tmp_path / "REPORT.md").read_text()
    for name in ("traversal", "noise", "lambda", "network/traversal"):
        assert (tmp_path / name / "report.html").exists() and f"({name}/REPORT.md)" in top
    net_report = (tmp_path / "network" / "traversal" / "REPORT.md").read_text()
    assert "## Energy proxies" in net_report and "## Temporal vs dense" in net_report
    assert "| Loihi 2 | none published |" in top
