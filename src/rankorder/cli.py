"""``rankorder``: the command line.

User mistakes (a bad option, a bad file) print one line ``rankorder: error: ...``
and exit 2; no traceback.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import threading
from pathlib import Path
from typing import Optional


def _terminated_early(signum, frame):
    """SIGTERM while the command line's modules load (seconds on a busy machine): nothing to clean up yet."""
    sys.stderr.write("rankorder: terminated\n")
    sys.stderr.flush()
    os._exit(143)


#: this process is the command line (the ``rankorder`` script or ``python -m rankorder``), not a program importing it
_COMMAND = bool(sys.argv) and (Path(sys.argv[0]).name == "rankorder" or
                               Path(sys.argv[0]).parts[-2:] == ("rankorder", "__main__.py"))
if _COMMAND and threading.current_thread() is threading.main_thread() and \
        signal.getsignal(signal.SIGTERM) == signal.SIG_DFL:
    signal.signal(signal.SIGTERM, _terminated_early)  # main() replaces it with the handler that cleans up

import typer  # after the handler above

from rankorder.commands import (backends, check, conformance, export, importing, monty, network, predictions,
                                report)
from rankorder.commands.options import (BACKEND, CONTACT_INTERVAL, JSON, NOISE_MODEL, ONSET_JITTER, OUT, PRECISION,
                                        PROGRESS, SEED,
                                        SIMULATOR, TARGET, TIMING, TRAIN, TRIALS, _count, _out_dir)
from rankorder.errors import RankorderError, Terminated

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Rank-order temporal coding for sensorimotor object inference.")
experiment_app = typer.Typer(no_args_is_help=True, help="Run one experiment and write DIR/<name>/.")
app.add_typer(experiment_app, name="experiment")


@app.callback()
def _global(max_memory: Optional[str] = typer.Option(None, "--max-memory", metavar="SIZE",
                                                     help="Memory a command may plan to use (e.g. 8G); default: "
                                                          "what the machine has available.")):
    """Rank-order temporal coding for sensorimotor object inference."""
    from rankorder import budget, cache

    budget.set_limit(max_memory)
    cache.check_variable()  # a RANKORDER_CACHE that cannot hold a cache is refused before any work


def _options(seed, trials, train, backend, noise_model, timing, progress, json_out):
    from rankorder.experiments.common import Options

    return Options(seed=seed, trials=trials, train=train, backend=backend, noise_model=noise_model,
                   timing=timing, progress=progress and not json_out and sys.stderr.isatty())


def _backend_options(target, precision, simulator, backend: str = "algorithm") -> dict:
    from rankorder.experiments.common import check_backend_settings

    given = {"target": target, "precision": precision, "simulator": simulator}
    return check_backend_settings(backend, {k: v for k, v in given.items() if v is not None})


def _finish(module, result: dict, out: Path, json_out: bool) -> Path:
    from rankorder.experiments.common import write_outputs

    d = write_outputs(out, module.NAME, result, module.table(result), lambda p: module.figure(result, p))
    if json_out:
        typer.echo(json.dumps(result, indent=2))
    else:
        typer.echo(module.table(result))
        typer.echo(f"wrote {d}/")
    return d


@experiment_app.command("traversal")
def experiment_traversal(seed: int = SEED, trials: int = TRIALS, train: int = TRAIN, out: Path = OUT,
                         json_out: bool = JSON, sigma: float = typer.Option(0.05, "--sigma"),
                         backend: str = BACKEND, target: Optional[str] = TARGET,
                         precision: Optional[str] = PRECISION, simulator: Optional[str] = SIMULATOR,
                         noise_model: str = NOISE_MODEL, timing: str = TIMING, progress: bool = PROGRESS,
                         onset_jitter: float = ONSET_JITTER, contact_interval: Optional[float] = CONTACT_INTERVAL):
    """S-C-E vs E-C-S discrimination (paper: temporal 100 %, dense 51.2 %)."""
    from dataclasses import replace

    from rankorder.experiments import traversal

    opts = replace(_options(seed, trials, train, backend, noise_model, timing, progress, json_out),
                   onset_jitter=onset_jitter, contact_interval=contact_interval)
    settings = _backend_options(target, precision, simulator, backend)
    _finish(traversal, traversal.run(opts, sigma, **settings), out, json_out)


@experiment_app.command("noise")
def experiment_noise(seed: int = SEED, trials: int = TRIALS, train: int = TRAIN, out: Path = OUT,
                     json_out: bool = JSON, repeats: int = typer.Option(5, "--repeats", callback=_count("repeats"),
                                                                       help="Runs per noise level."),
                     backend: str = BACKEND, target: Optional[str] = TARGET, precision: Optional[str] = PRECISION,
                     simulator: Optional[str] = SIMULATOR, noise_model: str = NOISE_MODEL, timing: str = TIMING,
                     progress: bool = PROGRESS, onset_jitter: float = ONSET_JITTER,
                     contact_interval: Optional[float] = CONTACT_INTERVAL):
    """Accuracy across sensor noise sigma = 0 ... 0.5 (paper Table 3)."""
    from dataclasses import replace

    from rankorder.experiments import noise

    opts = replace(_options(seed, trials, train, backend, noise_model, timing, progress, json_out),
                   onset_jitter=onset_jitter, contact_interval=contact_interval)
    settings = _backend_options(target, precision, simulator, backend)
    _finish(noise, noise.run(opts, repeats=repeats, **settings), out, json_out)


@experiment_app.command("lambda")
def experiment_lambda(seed: int = SEED, train: int = TRAIN, out: Path = OUT, json_out: bool = JSON,
                      steps: int = typer.Option(300, "--steps", callback=_count("steps")),
                      alpha: float = typer.Option(0.001, "--alpha"),
                      initial_lambda: float = typer.Option(0.5, "--initial-lambda"),
                      sigma: float = typer.Option(0.05, "--sigma"), noise_model: str = NOISE_MODEL,
                      timing: str = TIMING, progress: bool = PROGRESS):
    """Convergence of the learnable lambda (paper Table 4: 0.30 / 0.60 / 0.87)."""
    from rankorder.experiments import lambda_

    opts = _options(seed, 1, train, "algorithm", noise_model, timing, progress, json_out)
    _finish(lambda_, lambda_.run(opts, steps=steps, sigma=sigma, alpha=alpha, initial_lambda=initial_lambda),
            out, json_out)


@app.command("reproduce")
def reproduce(out: Path = typer.Option(Path("results"), "--out", callback=_out_dir), seed: int = SEED,
              progress: bool = PROGRESS):
    """Run the paper's three experiments and write OUT/REPORT.md with figures."""
    from rankorder.experiments import reproduce as rep

    path = rep.run(out, seed=seed, progress=progress and sys.stderr.isatty())
    typer.echo(f"wrote {path}")


#: the command modules, after the commands above; each adds its own with ``register(app, experiment_app)``
COMMANDS = (backends, check, conformance, export, importing, monty, network, predictions, report)
for _module in COMMANDS:
    _module.register(app, experiment_app)


def _usage_message(e: Exception) -> str:
    msg = e.format_message() if hasattr(e, "format_message") else str(e)
    param = getattr(e, "param", None)
    opts = getattr(param, "opts", None)
    if opts and opts[0] not in msg:
        msg = f"invalid value for {opts[0]}: {msg}"
    ctx = getattr(e, "ctx", None)
    where = f"{ctx.command_path}: " if ctx is not None else ""
    return (where + msg).replace("\n", " ")


def _error(message: str) -> int:
    print(f"rankorder: error: {' '.join(str(message).split())}", file=sys.stderr)
    return 2


def _empty_option(argv: list[str]) -> str | None:
    """The first option given an empty value (``--out ''``): typer would read '' as the path '.'."""
    for k, a in enumerate(argv):
        if a.startswith("--") and "=" in a and a.split("=", 1)[1].strip() == "":
            return a.split("=", 1)[0]
        if a.startswith("--") and "=" not in a and k + 1 < len(argv) and argv[k + 1].strip() == "":
            return a
    return None


#: a SIGTERM arrived during this command (typer turns any KeyboardInterrupt into Exit(130), so its type is lost)
_terminated = False


def _on_sigterm(signum, frame):
    global _terminated
    _terminated = True
    raise Terminated


def _interrupted(code: int) -> int:
    """130 (Ctrl-C) or 143 (SIGTERM), with its one line on stderr."""
    if _terminated:
        print("rankorder: terminated", file=sys.stderr)
        return 143
    print("rankorder: interrupted", file=sys.stderr)
    return code


def _run(argv: list[str] | None) -> int:
    """The exit code of one command (docs/reliability.md: 0 done, 2 a user's mistake, 130 interrupted, 143
    terminated)."""
    global _terminated
    _terminated = False
    argv = list(sys.argv[1:] if argv is None else argv)
    empty = _empty_option(argv)
    if empty is not None:
        return _error(f"{empty} must not be empty, got ''")
    try:
        command = typer.main.get_command(app)
        rv = command.main(args=argv, prog_name="rankorder", standalone_mode=False)
        # standalone_mode=False returns typer.Exit's code (typer turns Ctrl-C into Exit(130)) as the value
        code = rv if isinstance(rv, int) and not isinstance(rv, bool) else 0
    except typer.Exit as e:
        code = e.exit_code
    except (typer.Abort, KeyboardInterrupt):
        code = 130
    except typer.TyperException as e:  # click's usage errors, vendored by typer
        return _error(_usage_message(e))
    except RankorderError as e:
        return _error(str(e))
    except MemoryError:
        from rankorder import budget

        return _error(f"out of memory (available: {budget.human(budget.available())}); use smaller sizes")
    except BrokenPipeError:
        return 141  # the reader of stdout went away (128 + SIGPIPE)
    except OSError as e:  # the environment refused (disk full, permission): not a bug of rankorder's
        where = f" {str(e.filename)!r}" if e.filename else ""
        return _error(f"{e.strerror or e}{where}")
    finally:
        from rankorder import budget
        from rankorder.runs import release

        release()
        budget.set_limit(None)  # --max-memory holds for one command
    return _interrupted(code) if code == 130 else code


def main(argv: list[str] | None = None) -> None:
    """Entry point: one-line errors and exit code 2 for user mistakes, 130 for Ctrl-C, 143 for SIGTERM."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        code = _run(argv)
    except KeyboardInterrupt:  # a second signal while the first one unwinds
        code = _interrupted(130)
    sys.exit(code)
