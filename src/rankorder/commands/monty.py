"""``rankorder monty ...``: the tbp.monty plugin, run by the Python 3.11 interpreter of ``make monty``.

tbp.monty cannot share rankorder's Python 3.10 environment (see docs/monty.md),
so this command starts ``.venv-monty/bin/python -m rankorder.monty`` with
rankorder's source on its path and passes every argument through.
``RANKORDER_MONTY_PYTHON`` names another interpreter.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import typer

import rankorder
from rankorder import budget
from rankorder.errors import RankorderError

SRC = Path(rankorder.__file__).resolve().parents[1]
REPO = SRC.parent
PASS_THROUGH = {"allow_extra_args": True, "ignore_unknown_options": True, "help_option_names": []}


def monty_python() -> Path:
    given = os.environ.get("RANKORDER_MONTY_PYTHON")
    py = Path(given) if given else REPO / ".venv-monty" / "bin" / "python"
    if not (py.is_file() and os.access(py, os.X_OK)):
        raise RankorderError(f"the Monty environment is missing ({py} not found): run `make monty` in {REPO}")
    return py


def run_in_monty(args: list[str]) -> int:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(SRC)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    env.setdefault("MUJOCO_GL", "egl")
    env.setdefault("RANKORDER_CACHE", str(REPO / ".cache"))
    if budget.override() is not None:  # rankorder --max-memory SIZE monty ...: the limit holds in there too
        env["RANKORDER_MAX_MEMORY"] = str(budget.override())
    child = subprocess.Popen([str(monty_python()), "-m", "rankorder.monty", *args], env=env)
    try:
        return child.wait()
    except BaseException:  # Ctrl-C or SIGTERM here: the child stops too
        if child.poll() is None:
            child.send_signal(signal.SIGTERM)
            try:
                child.wait(timeout=60)
            except subprocess.TimeoutExpired:
                child.kill()
        if child.returncode in (130, 143):  # rankorder.monty stopped and said so itself: one line, its code
            raise SystemExit(child.returncode) from None
        raise


def monty(ctx: typer.Context):
    """tbp.monty with the paper's proposal: `rankorder monty benchmark --help`, `rankorder monty meshes`."""
    if not ctx.args:
        raise RankorderError("monty: give a command: benchmark (train and evaluate arms) or meshes (build objects)")
    code = run_in_monty(list(ctx.args))
    if code:
        sys.exit(code)


def register(app: typer.Typer, experiment_app: typer.Typer) -> None:
    app.command("monty", context_settings=PASS_THROUGH)(monty)
