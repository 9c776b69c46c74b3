"""Leg-group servos: each group owns its legs' set-point (target angle and speed, PD gains per phase, §4.5),
for the PD servo of :mod:`rhex.control.pd`; the pronk's pitch hook adjusts a group's.

Arrays are per leg, (6,) for one robot or (R, 6) for R robots; a group's values
count only on its legs (``legs``, a mask from :mod:`rhex.control.legs`).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from rhex.control.legs import per_leg


class ServoGroup:
    """One leg group's set-point. ``phases`` maps a phase name to its (kp, kd): duty/rad, duty*s/rad."""

    def __init__(self, legs: np.ndarray, phases: Mapping[str, tuple[float, float]], *, robots: int | None = None):
        self.legs = legs
        self.phases = dict(phases)
        self.target = per_leg(robots)        # rad
        self.speed = per_leg(robots)         # rad/s
        self.kp = per_leg(robots)
        self.kd = per_leg(robots)

    def set(self, phase: str, angle: np.ndarray | float, speed: np.ndarray | float = 0.0) -> None:
        """Servo to ``angle`` (rad) at ``speed`` (rad/s) with the gains of ``phase``."""
        self.target[...] = angle
        self.speed[...] = speed
        self.kp[...], self.kd[...] = self.phases[phase]
