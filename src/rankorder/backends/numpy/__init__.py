"""The NumPy reference simulator: docs/semantics.md, float64, a batch axis for independent trials.

- backend.py: the backend (``BACKEND``) and its settings; compiled.py: a compiled network and its engine;
- delivery.py: a projection's run-time form and delivery; plasticity.py: STDP;
- numpy_loop.py: the step loop in NumPy; c_loop.py, kernel.py, kernel_signature.py, ``_kernel.c``: in C;
- parallel_trials.py: a batch's blocks of trials at the same time; workspace.py: the C loop's kept memory;
- fixed_point.py: Loihi 2's integer arithmetic (``precision="fixed"``).
"""

from rankorder.backends.numpy.backend import BACKEND, NumpyBackend
from rankorder.backends.numpy.compiled import CompiledNumpy

__all__ = ["BACKEND", "CompiledNumpy", "NumpyBackend"]
