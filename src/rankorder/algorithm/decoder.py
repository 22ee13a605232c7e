"""Component 2 (paper Section 5.3): displacement from inter-packet latency."""

from __future__ import annotations

import numpy as np

from rankorder import validation as check


class LatencyDecoder:
    """``displacement = v * delta_t * [cos theta, sin theta, 0]``.

    Assumes a uniform motor velocity ``v`` (world units per second); the paper
    names this its primary limitation (Section 7.3).
    """

    def __init__(self, assumed_velocity: float = 1.0):
        self.v = check.positive(assumed_velocity, "assumed_velocity")

    def decode_displacement(self, delta_t: object, motor_direction_radians: object) -> np.ndarray:
        """Vectorised: broadcasts ``delta_t`` and the direction; last axis is (x, y, z)."""
        dt = np.asarray(delta_t, dtype=float)
        theta = np.asarray(motor_direction_radians, dtype=float)
        if not np.all(np.isfinite(dt)):
            raise check.RankorderError(f"delta_t must be finite, got {delta_t!r}")
        if np.any(dt < 0):
            raise check.RankorderError(f"delta_t must be >= 0 (packets arrive in order), got {delta_t!r}")
        if not np.all(np.isfinite(theta)):
            raise check.RankorderError(f"motor_direction_radians must be finite, got {motor_direction_radians!r}")
        dt, theta = np.broadcast_arrays(dt, theta)
        return self.v * dt[..., None] * np.stack([np.cos(theta), np.sin(theta), np.zeros_like(theta)], axis=-1)
