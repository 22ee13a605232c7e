"""``rankorder check BUNDLE [--sha256 HEX]``: a deployment bundle checked with rankorder's own code and limits.

Nothing of the bundle is imported or run (docs/reliability.md, "Threat model"). The bundle's type is told
by its files: ``run_spinnaker.py`` a SpiNNaker bundle, ``manifest.json`` a Loihi 2 one.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Optional

import typer

from rankorder.errors import RankorderError


def bundle_type(bundle: Path) -> str:
    if not bundle.is_dir():
        raise RankorderError(f"bundle {str(bundle)!r}: not a directory")
    if os.path.lexists(bundle / "run_spinnaker.py"):
        return "spinnaker"
    if os.path.lexists(bundle / "manifest.json"):
        return "loihi2"
    raise RankorderError(f"bundle {str(bundle)!r}: not a rankorder bundle (no manifest.json of a Loihi 2 bundle, "
                         f"no run_spinnaker.py of a SpiNNaker one)")


def check(bundle: Path = typer.Argument(..., help="A bundle written by `rankorder export`."),
          sha256: Optional[str] = typer.Option(None, "--sha256", metavar="HEX",
                                               help="The manifest's sha256 as export printed it, kept apart from "
                                                    "the bundle.")):
    """Check a deployment bundle (Loihi 2 or SpiNNaker) without running anything in it."""
    kind = bundle_type(bundle)
    if kind == "loihi2":
        from rankorder.deploy.loihi2.checking import check_bundle
    else:
        from rankorder.deploy.spinnaker.checking import check_bundle
    result = check_bundle(bundle)
    digest = result.get("manifest_sha256") if isinstance(result, dict) else None
    if sha256 is not None:
        if digest is None:
            raise RankorderError(f"--sha256: the {kind} check reports no manifest sha256 to compare")
        if sha256.strip().lower() != digest:
            raise RankorderError(f"bundle {str(bundle)!r}: manifest sha256 {digest} is not the --sha256 given "
                                 f"({sha256})")
    typer.echo(f"{bundle}: ok ({kind} bundle" + (f", manifest sha256 {digest})" if digest else ")"))


def register(app: typer.Typer, experiment_app: typer.Typer) -> None:
    app.command("check")(check)
