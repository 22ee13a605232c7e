"""The reference backend: its settings checked (declared.py), and the compiled network each precision gives."""

from __future__ import annotations

from rankorder.backends.numpy.compiled import CompiledNumpy
from rankorder.backends.numpy.declared import DECLARATION
from rankorder.errors import RankorderError
from rankorder.model import Network


class NumpyBackend:
    name = "numpy"
    declaration = DECLARATION

    def compile(self, network: Network, **settings) -> CompiledNumpy:
        s = DECLARATION.check(settings)
        if s["threads"] is None or s["threads"] < 1:
            raise RankorderError(f"backend 'numpy': threads must be an integer >= 1, got {s['threads']!r}")
        if s["precision"] == "fixed":  # Loihi 2 fixed point: rankorder.backends.numpy.fixed_point
            from rankorder.backends.numpy.fixed_point import CompiledFixed

            if s["engine"] == "c":
                raise RankorderError("backend 'numpy': precision 'fixed' has the numpy engine only")
            return CompiledFixed(network, seed=s["seed"], quantised=s["quantised"])
        return CompiledNumpy(network, s["engine"], s["threads"])


BACKEND = NumpyBackend()
