"""Run directories: what a network run leaves behind, and how exports find the network in one.

A run directory holds at least ``network.json``: the network as run, with the
plastic weights it ended with (a trained network). Anything that takes
``NETWORK_FILE | RUN_DIR`` goes through :func:`network_from`.
"""

from __future__ import annotations

from pathlib import Path

from rankorder.errors import RankorderError
from rankorder.model import Network, load, save

NETWORK_FILE = "network.json"


def write_network(run_dir: str | Path, trained: Network) -> Path:
    return save(trained, Path(run_dir) / NETWORK_FILE)


def network_from(path: str | Path) -> Network:
    """A network file, or the trained network of a run directory."""
    path = Path(path)
    if path.is_dir():
        f = path / NETWORK_FILE
        if not f.exists():
            raise RankorderError(f"{str(path)!r} is a directory but not a run directory (no {NETWORK_FILE})")
        return load(f)
    if not path.exists():
        raise RankorderError(f"no such network file or run directory: {str(path)!r}")
    return load(path)
