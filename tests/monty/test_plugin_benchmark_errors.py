"""A mistake on ``rankorder monty benchmark``'s command line: one line naming the option and its value, exit 2, nothing written."""

import pytest

from rankorder import cluster
from rankorder.monty.__main__ import main

BASE = ["benchmark", "--protocol", "10distinctobj", "--arms", "stock", "--seeds", "1", "--quick", "--no-progress"]


def _replace(argv, option, value):
    if option in argv:
        i = argv.index(option)
        return argv[:i + 1] + [value] + argv[i + 2:]
    return [*argv, option, value]


@pytest.mark.parametrize("option, value, says", [
    ("--protocol", "5lm", "--protocol must be 10distinctobj, got '5lm'"),
    ("--arms", "stock,bogus", "--arms: unknown arm bogus"),
    ("--seeds", "0", "--seeds must be >= 1, got 0"),
    ("--objects", "mug,mug", "--objects: give distinct object names, got 'mug,mug'"),
    ("--rotations", "15", "--rotations must be in 1..14, got 15"),
    ("--eval-rotations", "0", "--eval-rotations must be in 1..100, got 0"),
    ("--exploration-steps", "2", "steps must be >= 3"),
    ("--noise-levels", "0.005,0.01", "--noise-levels must start with Monty's 0.002 m"),
    ("--noise-levels", "0.002,lots", "--noise-levels must be numbers separated by commas, got '0.002,lots'"),
    ("--workers", "0", "--workers must be >= 1, got 0"),
    ("--scheduler", "tcp://127.0.0.1:1", "--scheduler 'tcp://127.0.0.1:1': no Dask scheduler answers there"),
])
def test_a_bad_option_is_one_line_naming_it_and_nothing_is_written(option, value, says, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("RANKORDER_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "out"
    assert main(_replace([*BASE, "--out", str(out)], option, value)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("rankorder: error: ") and says in err[0], err
    assert not out.exists()


def test_an_out_that_is_a_file_is_refused_and_kept(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("RANKORDER_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "results"
    out.write_text("mine\n")
    assert main([*BASE, "--summarise-only", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"rankorder: error: --out {str(out)!r} exists and is not a directory"]
    assert out.read_text() == "mine\n"


def test_a_summary_that_fails_as_its_figure_is_drawn_leaves_the_previous_files_whole(tmp_path, monkeypatch):
    from rankorder.monty import summary

    monkeypatch.setenv("RANKORDER_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "out"
    assert main([*BASE, "--summarise-only", "--out", str(out)]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert set(before) == {"protocol.json", "table.md", "monty.png"}

    def half_drawn(result, path):
        path.write_bytes(b"\x89PNG half")
        raise KeyboardInterrupt

    monkeypatch.setattr(summary, "figure", half_drawn)
    assert main([*BASE, "--summarise-only", "--out", str(out)]) == 130
    assert {p.name: p.read_bytes() for p in out.iterdir()}["monty.png"] == before["monty.png"]
    assert sorted(p.name for p in out.iterdir()) == sorted(before)


def test_local_workers_that_would_not_fit_in_memory_are_refused_before_any_start(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("RANKORDER_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("RANKORDER_MAX_MEMORY", "2G")

    def no_cluster(*a, **kw):
        raise AssertionError("a cluster was started")

    monkeypatch.setattr(cluster, "client", no_cluster)
    out = tmp_path / "out"
    assert main([*BASE, "--workers", "2", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["rankorder: error: --workers 2: 2 local Monty worker processes at about 1.25 GiB each needs an "
                   "estimated 2.5 GiB, more than the 2 GiB of available memory (rankorder --max-memory SIZE overrides)"]
    assert not out.exists()
    # nothing is refused when nothing is to run
    monkeypatch.setenv("RANKORDER_MAX_MEMORY", "1.3G")
    assert main([*BASE, "--workers", "2", "--summarise-only", "--out", str(out)]) == 0
