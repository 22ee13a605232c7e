"""``rankorder export --target TARGET (NETWORK_FILE | RUN_DIR) --out DIR``.

Each target is a module of :mod:`rankorder.deploy` exposing
``export(network, out_dir, **options) -> Path`` (the manifest or summary it wrote).
"""

from __future__ import annotations

import importlib
from pathlib import Path

import typer

from rankorder.cli import app
from rankorder.errors import RankorderError

TARGETS = {
    # target: module (each exposes export(network, out, source=path))
    "loihi2": "rankorder.deploy.loihi2",
    "nir": "rankorder.deploy.nir",
    "spinnaker": "rankorder.deploy.spinnaker",
}


@app.command("export")
def export(source: Path = typer.Argument(..., help="A network file or a run directory."),
           target: str = typer.Option(..., "--target", help="Deployment target."),
           out: Path = typer.Option(..., "--out", help="Output directory.")):
    """Write deployment artifacts for a network (a trained one when given a run directory)."""
    from rankorder.runs import network_from

    if target not in TARGETS:
        raise RankorderError(f"--target must be one of {sorted(TARGETS) or 'none yet'}, got {target!r}")
    net = network_from(source)
    module = importlib.import_module(TARGETS[target])
    written = module.export(net, out, source=source)
    typer.echo(f"wrote {written}")
