"""Simulator backends of the declarative network.

Each backend lives in its own subpackage and registers here by name; it is
imported only when asked for, so a missing optional package fails with a
clear message at that point (see :func:`get`).
"""

from __future__ import annotations

import importlib
import importlib.util

from rankorder.errors import BackendUnavailable, RankorderError

#: name -> (module path, package needed, pip requirement to install)
REGISTRY: dict[str, tuple[str, str | None, str | None]] = {
    "numpy": ("rankorder.backends.numpy", None, None),
    "lava": ("rankorder.backends.lava", "lava", "lava-nc==0.10.0"),
    "pynn": ("rankorder.backends.pynn", "pyNN", "PyNN neo nest-simulator brian2"),
    "brian2": ("rankorder.backends.brian2", "brian2", "brian2>=2.7"),
}


def names() -> tuple[str, ...]:
    return tuple(REGISTRY)


def get(name: str):
    """The backend module registered as ``name`` (it exposes ``BACKEND``)."""
    if name not in REGISTRY:
        raise RankorderError(f"unknown backend {name!r}; known: {', '.join(names()) or 'none'}")
    module, package, requirement = REGISTRY[name]
    if package is not None and importlib.util.find_spec(package) is None:
        raise BackendUnavailable(f"backend {name!r} needs the package {package!r}: pip install {requirement}")
    return importlib.import_module(module).BACKEND
