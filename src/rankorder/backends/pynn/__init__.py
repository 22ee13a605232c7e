"""PyNN backend (``--backend pynn --simulator nest|brian2``); see simulator.py and translation.py."""

from rankorder.backends.pynn.simulator import BACKEND

__all__ = ["BACKEND"]
