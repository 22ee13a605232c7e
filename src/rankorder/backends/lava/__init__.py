"""Lava 0.10 backend: the network as a Loihi 2 process graph (``precision`` floating or fixed)."""

from rankorder.backends.lava.simulator import BACKEND, CompiledLava, LavaBackend

__all__ = ["BACKEND", "CompiledLava", "LavaBackend"]
