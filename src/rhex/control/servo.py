"""Leg-group servos: each group owns its legs' set-point (target angle and speed, PD gains per phase);
a bank gathers the groups into the one PD servo of :mod:`rhex.control.pd` (§4.5: gains per phase).

Arrays are per leg, (6,) for one robot or (R, 6) for R robots; a group's values
count only on its legs (``legs``, a mask from :mod:`rhex.control.legs`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from rhex.control.interface import Sensors
from rhex.control.legs import per_leg
from rhex.control.pd import PDServo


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


class ServoBank:
    """The groups' set-points on their legs, and the PD servo (with back-EMF feed-forward ``back_emf``,
    volts per hip rad/s) towards them. Groups should not share legs: the later one's values win."""

    def __init__(self, groups: Sequence[ServoGroup], *, back_emf: float = 0.0, robots: int | None = None):
        self.groups = tuple(groups)
        self.target = per_leg(robots)
        self.speed = per_leg(robots)
        self.kp = per_leg(robots)
        self.kd = per_leg(robots)
        self.pd = PDServo(self.kp, self.kd, back_emf=back_emf)      # shares the gain arrays

    def duty(self, sensors: Sensors) -> np.ndarray:
        """Gather the groups' set-points, then the PD duty towards them, saturated at +-1."""
        for g in self.groups:
            for mine, theirs in ((self.target, g.target), (self.speed, g.speed), (self.kp, g.kp), (self.kd, g.kd)):
                np.copyto(mine, theirs, where=g.legs)
        return self.pd(sensors.leg_angle, sensors.leg_speed, self.target, self.speed, sensors.bus_voltage)
