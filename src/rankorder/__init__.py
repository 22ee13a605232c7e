"""rankorder: rank-order temporal coding for sensorimotor object inference.

The paper's algorithm lives in :mod:`rankorder.algorithm` (host-side NumPy),
the declarative spiking network in :mod:`rankorder.model`, its simulators in
:mod:`rankorder.backends`.
"""

__version__ = "0.1.0"
