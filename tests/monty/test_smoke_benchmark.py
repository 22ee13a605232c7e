"""Monty's protocol end to end in real Monty, quick: ten objects, every Done-when key, resumed without rework."""

import csv
import json
import os
import subprocess
import sys

KEYS = ("accuracy", "episodes", "paired_vs_stock", "rotation_error_deg", "matching_steps", "cpu_s_per_episode")


def test_quick_protocol_prints_every_key_and_resumes(tmp_path, child_env):
    out = tmp_path / "monty"
    env = child_env(RANKORDER_CACHE=str(tmp_path / "cache"), MUJOCO_GL="egl")
    cmd = [sys.executable, "-m", "rankorder.monty", "benchmark", "--protocol", "10distinctobj", "--arms", "stock,packet",
           "--seeds", "1", "--quick", "--json", "--no-progress", "--out", str(out)]
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=1500)
    assert r.returncode == 0, r.stderr[-2000:]
    result = json.loads(r.stdout)
    assert len(result["objects"]) >= 10 and len(set(result["objects"])) == len(result["objects"])
    assert 0.0 <= result["training_pose"]["stock"]["accuracy"] <= 1.0
    assert result["training_pose"]["stock"]["episodes"] == 10
    for arm in ("stock", "packet"):
        a = result["arms"][arm]
        assert all(k in a for k in KEYS) and isinstance(a["episodes"], int) and a["episodes"] == 10
        assert 0.0 <= a["paired_vs_stock"]["p"] <= 1.0 and a["cpu_s_per_episode"] > 0
        rows = list(csv.DictReader((out / "eval" / arm / "noise0.002" / "seed0" / "rot0" / "eval_stats.csv").open()))
        # accuracy is Monty's own primary_performance
        assert a["accuracy"] == sum(row["primary_performance"] in ("correct", "correct_mlh") for row in rows) / 10
        assert sorted(row["primary_target_object"] for row in rows) == sorted(result["objects"])
    assert result["arms"]["stock"]["paired_vs_stock"]["p"] == 1.0  # stock against itself
    assert len(result["noise_sweep"]) >= 2
    assert all(set(level["arms"]) == {"stock", "packet"} for level in result["noise_sweep"])
    # the packet model learned lambdas and STDP weights, and says how often each neuron is silent
    pm = result["packet_model"]
    assert set(pm["lambdas"]) == set(result["objects"]) and any(abs(v - 0.5) > 1e-9 for v in pm["lambdas"].values())
    assert set(pm["silent_fraction"]) >= {"k1+", "shape", "red"} and "self_identification" in pm
    # every task rendered in its worker's own thread, and says so
    assert {json.loads(p.read_text())["render_threads"] for p in out.rglob("done.json")} == \
        {os.environ.get("LP_NUM_THREADS", "0")}
    # a rerun reuses every task and gives the same table
    table = (out / "table.md").read_text()
    stamps = {p: p.stat().st_mtime_ns for p in out.rglob("done.json")}
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert (out / "table.md").read_text() == table
    assert {p: p.stat().st_mtime_ns for p in out.rglob("done.json")} == stamps
