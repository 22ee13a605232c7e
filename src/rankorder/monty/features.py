"""The rank-order packet of one Monty surface patch (NumPy and rankorder.algorithm only).

Monty's ``CameraSM`` extracts, per patch, the two principal curvatures (1/m,
and their signed logs), HSV colour and the surface normal. The packet's
:data:`NEURONS` are functions of the surface alone, each mapped to [0, 1], so
that they do not change when the object is turned (Monty's light is fixed in
the world, so the patch's brightness does change; it is left out):

- ``k1+``, ``k1-``, ``k2+``, ``k2-``: the positive and negative parts of the
  signed log curvatures ``principal_curvatures_log`` divided by
  :data:`LOG_CURVATURE_SCALE` and clipped (convex and concave directions are
  separate neurons, so their order says which dominates);
- ``shape``: Koenderink's shape index ``(2/pi) atan((k1 + k2) / (k1 - k2))``
  of ``principal_curvatures``, mapped from [-1, 1] to [0, 1];
- ``curvedness``: ``tanh(sqrt((k1^2 + k2^2) / 2) * CURVEDNESS_RADIUS)``;
- ``red``, ``green``, ``blue``: the surface's colour as saturation-weighted
  hue, ``s * max(0, cos(2 pi (h - k/3)))`` for k = 0, 1, 2. Hue and saturation
  are ratios of the rendered RGB, unchanged when shading scales all three
  channels; a grey surface (s near 0) leaves all three silent.

The principal curvatures are intrinsic to the surface point, and hue and
saturation to its texture, so the packet of a point is the same under every
object rotation up to Monty's sensor noise and specular highlights. The encoder is the paper's
:class:`~rankorder.algorithm.SpikeEncoder` (tau_base 10 ms, threshold 0.1). A
silent neuron's time is stored as ``tau_base`` (after every active neuron,
whose times are ``tau_base * r / n < tau_base``), so the packet is a finite
vector Monty can keep in its graphs; :func:`silent_as_nan` inverts that.
"""

from __future__ import annotations

import numpy as np

from rankorder.algorithm import SpikeEncoder

NEURONS = ("k1+", "k1-", "k2+", "k2-", "shape", "curvedness", "red", "green", "blue")
LOG_CURVATURE_SCALE = 6.0     # |log curvature| of ~6 (k ~ 400 1/m, a 2.5 mm edge) saturates
CURVEDNESS_RADIUS = 0.02      # m: curvedness 1/0.02 m maps to tanh(1)
TAU_BASE = 0.010
THRESHOLD = 0.1
ENCODER = SpikeEncoder(tau_base=TAU_BASE, sparsity_threshold=THRESHOLD)


def patch_vector(pc: np.ndarray, pc_log: np.ndarray, hsv: np.ndarray) -> np.ndarray:
    """The [0, 1] activation of every neuron in :data:`NEURONS` for one patch."""
    pc = np.asarray(pc, dtype=float).reshape(2)
    pc_log = np.asarray(pc_log, dtype=float).reshape(2)
    hsv = np.asarray(hsv, dtype=float).reshape(3)
    logs = pc_log / LOG_CURVATURE_SCALE
    k1, k2 = (pc[0], pc[1]) if pc[0] >= pc[1] else (pc[1], pc[0])
    shape = 0.0 if k1 == k2 == 0 else (2 / np.pi) * np.arctan2(k1 + k2, k1 - k2)
    curvedness = np.tanh(np.sqrt((k1 * k1 + k2 * k2) / 2) * CURVEDNESS_RADIUS)
    colour = hsv[1] * np.maximum(0.0, np.cos(2 * np.pi * (hsv[0] - np.arange(3) / 3)))
    x = np.array([logs[0], -logs[0], logs[1], -logs[1], (shape + 1) / 2, curvedness, *colour])
    return np.clip(np.nan_to_num(x, nan=0.0), 0.0, 1.0)


def packet(x: np.ndarray) -> np.ndarray:
    """Rank-order spike times (seconds) of activation ``x``, silent neurons at ``TAU_BASE``."""
    return np.nan_to_num(ENCODER.encode_times(np.asarray(x, dtype=float)), nan=TAU_BASE)


def silent_as_nan(times: np.ndarray) -> np.ndarray:
    """Stored packet times back to the encoder's form (``NaN`` = silent)."""
    t = np.array(times, dtype=float)
    t[~(t < TAU_BASE)] = np.nan
    return t
