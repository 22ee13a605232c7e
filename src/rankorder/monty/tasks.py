"""The benchmark's units of work: one training run, or one chunk of evaluation episodes, each a Dask task.

A task is a plain dict (it travels to any worker): ``kind`` (``train`` or
``eval``), its folder ``dir`` relative to the benchmark's ``OUT``, and what
:func:`rankorder.monty.run.compose` needs. :func:`execute` runs one in the
calling process, writes Monty's outputs and then ``done.json`` (renamed into
place last), and returns its record; a task whose ``done.json`` exists is
not run again, so a benchmark resumes where it stopped and a rerun gives the
same table.
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import shutil
import sys
import time
from pathlib import Path

from rankorder import io

CORRECT = ("correct", "correct_mlh")


def rotations_all() -> list[list[float]]:
    """Monty's ``constants.rotations_all``: the 14 training rotations of its benchmarks, read from tbp.monty."""
    from importlib.resources import files

    import yaml

    return [list(map(float, r)) for r in yaml.safe_load((files("tbp.monty.conf") / "constants" / "defaults.yaml")
                                                        .read_text())["rotations_all"]]


def eval_rotations(seed: int, n: int) -> list[list[float]]:
    """``n`` random rotations for evaluation seed ``seed``, drawn as Monty's ``RandomRotation`` draws them
    (``RandomState(seed).uniform(0, 360, 3)`` per episode, xyz Euler degrees), rounded to 3 decimals."""
    import numpy as np

    euler = np.random.RandomState(seed).uniform(0, 360, (n, 3))
    return [[round(float(a), 3) for a in r] for r in euler]


def done(out: Path, task: dict) -> dict | None:
    f = out / task["dir"] / "done.json"
    return json.loads(f.read_text()) if f.is_file() else None


@contextlib.contextmanager
def quiet(log: Path):
    """Send the process's stdout and stderr (Monty prints to both, also from C) to ``log`` meanwhile."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    with open(log, "a") as f:
        os.dup2(f.fileno(), 1)
        os.dup2(f.fileno(), 2)
        try:
            with contextlib.redirect_stdout(f), contextlib.redirect_stderr(f):
                yield
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            for fd, s in zip((1, 2), saved):
                os.dup2(s, fd)
                os.close(s)


def episodes(stats: Path, trace: list[dict], task: dict) -> list[dict]:
    """One record per evaluation episode of the task, from Monty's ``eval_stats.csv`` and the step trace."""
    rows = list(csv.DictReader(stats.open()))
    n_obj = len(task["objects"])
    out = []
    for i, row in enumerate(rows):
        rot = task["rotation_index"][min(i // n_obj, len(task["rotation_index"]) - 1)]
        err = row.get("rotation_error")
        out.append({
            "seed": task["seed"], "rotation": rot, "object": row["primary_target_object"],
            "result": row["primary_performance"], "correct": row["primary_performance"] in CORRECT,
            "most_likely_object": row["most_likely_object"],
            "matching_steps": int(float(row["num_steps"])), "monty_steps": int(float(row["monty_steps"])),
            "rotation_error_deg": float(err) if err not in (None, "", "None", "nan") else None,
            "goals_attempted": int(float(row.get("goal_states_attempted") or 0)),
            "goals_achieved": int(float(row.get("goal_state_achieved") or 0)),
            "mlh": trace[i]["mlh"] if i < len(trace) else [],
        })
    return out


def execute(task: dict, out: str, *after) -> dict:
    """Run ``task`` (unless done) in this process; returns its ``done.json`` record. ``after``: the
    records of the tasks it waits for (Dask passes the training's record to its evaluations)."""
    from rankorder.monty import experiments
    from rankorder.monty import run as monty_run

    out = Path(out)
    record = done(out, task)
    if record is not None:
        return record
    d = out / task["dir"]
    if d.exists():  # a run cut off before its done.json: Monty would append to its files
        shutil.rmtree(d)
    d.mkdir(parents=True)
    model = out / task["model"] if task.get("model") else None
    cfg = monty_run.compose(task["kind"], task["arm"], data_path=Path(task["data_path"]), objects=task["objects"],
                            rotations=task["rotations"], seed=task["seed"],
                            exploration_steps=task["exploration_steps"], max_eval_steps=task["max_eval_steps"],
                            output_dir=d, model_path=model, location_noise=task.get("location_noise", 0.0),
                            noise=task.get("noise", False))
    experiments.TRACES.clear()
    t0 = time.time()
    with quiet(d / "monty.log"):
        cpu = monty_run.run(cfg)
    record = {"task": task, "cpu_s": cpu, "wall_s": time.time() - t0,
              "finished": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
              "render_threads": os.environ.get("LP_NUM_THREADS")}
    if task["kind"] == "eval":
        record["episodes"] = episodes(d / "eval_stats.csv", list(experiments.TRACES), task)
    io.write_json(d / "done.json", record)
    return record
