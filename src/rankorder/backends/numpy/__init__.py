"""The NumPy reference simulator: docs/semantics.md, float64, a batch axis for independent trials."""

from rankorder.backends.numpy.simulator import BACKEND, CompiledNumpy, NumpyBackend

__all__ = ["BACKEND", "CompiledNumpy", "NumpyBackend"]
