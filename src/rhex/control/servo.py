"""Leg-group servos: each group owns its legs' set-point (target angle and speed, PD gains per phase, §4.5),
for the PD servo of :mod:`rhex.control.pd`; the pronk's pitch hook adjusts a group's.

Arrays are per leg, (6,), one robot's; a group's values count only on its legs
(``legs``, a mask from :mod:`rhex.control.legs`).
"""

from __future__ import annotations

import numpy as np

from rhex.control.legs import per_leg


class ServoGroup:
    """One leg group's set-point: per leg, the target angle (rad) and speed (rad/s) and the PD gains kp (duty/rad)
    and kd (duty*s/rad)."""

    def __init__(self, legs: np.ndarray):
        self.legs = legs
        self.target = per_leg()
        self.speed = per_leg()
        self.kp = per_leg()
        self.kd = per_leg()
