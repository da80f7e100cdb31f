"""Time-scaling profiles of point-to-point moves: the robot's trajectories and the synthetic person's motion."""

from __future__ import annotations

import numpy as np

__all__ = ["MIN_JERK_PEAK_SPEED", "min_jerk"]

# Peak speed of a minimum-jerk move over its mean speed: d/ds of the profile at s = 1/2 (15/8).
MIN_JERK_PEAK_SPEED = 1.875


def min_jerk(s: np.ndarray) -> np.ndarray:
    """Minimum-jerk time scaling ``10 s^3 - 15 s^4 + 6 s^5`` of a phase ``s`` in [0, 1] (clipped)."""
    s = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
    return s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
