"""Options and callbacks shared by the command modules and ``rankorder.cli``."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer


def _out_dir(value: Optional[Path]) -> Optional[Path]:
    """Before any work: refuse an ``--out`` that cannot become a directory, and hold its lock for the command
    (a second concurrent writer into the same OUT is refused; docs/reliability.md)."""
    from rankorder.runs import claim

    return None if value is None else claim(value)


def _count(name: str):
    """A callback bounding a count option by ``budget.LIMITS[name]``."""
    def callback(ctx: typer.Context, param: typer.CallbackParam, value):
        from rankorder import budget

        return value if value is None else budget.bounded(value, name, param.opts[0])

    return callback


SEED = typer.Option(0, "--seed", help="Random seed.", callback=_count("seed"))
TRIALS = typer.Option(200, "--trials", help="Test traversals per object.", callback=_count("trials"))
TRAIN = typer.Option(50, "--train", help="Training traversals per object.", callback=_count("train"))
OUT = typer.Option(Path("results"), "--out", help="Output directory; results go to OUT/<experiment>/.",
                   callback=_out_dir)
JSON = typer.Option(False, "--json", help="Print the result as JSON on stdout.")
BACKEND = typer.Option("algorithm", "--backend", help="'algorithm' (host NumPy) or a simulator backend.")
TARGET = typer.Option(None, "--target", help="Brian2 code-generation target (numpy, cython, cpp_standalone).")
PRECISION = typer.Option(None, "--precision", help="Lava precision (floating, fixed).")
SIMULATOR = typer.Option(None, "--simulator", help="PyNN simulator (nest, brian2).")
NOISE_MODEL = typer.Option("feature", "--noise-model", help="feature (additive Gaussian) or multiplicative.")
TIMING = typer.Option("relative", "--timing", help="STDP/score pairing times: relative (rank times) or absolute.")
PROGRESS = typer.Option(True, "--progress/--no-progress", help="Progress bar on stderr.")
CONTACT_INTERVAL = typer.Option(None, "--contact-interval", metavar="SECONDS",
                                help="Time between contact onsets (default: the network's contact period, 0.06); "
                                     "with --onset-jitter, the median interval.")
ONSET_JITTER = typer.Option(0.0, "--onset-jitter", help="Irregular contacts: every inter-contact interval times "
                            "exp(N(0, J)).")
