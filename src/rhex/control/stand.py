"""Hold a fixed leg posture: standing (all legs straight down) or the drop test's fixed angle (Table 8)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rhex.control.interface import Controller, Sensors
from rhex.control.pd import PDServo

HOLD_KP, HOLD_KD = 3.0, 0.05        # duty/rad, duty*s/rad: a held posture's PD gains (chosen; the thesis gives none)


class HoldPosture(Controller):
    """PD-servo every hip to a fixed angle (rad, one value or six)."""

    name = "stand"
    state_names = ("hold",)

    def __init__(self, angle: float | np.ndarray = 0.0, *, kp: float = HOLD_KP, kd: float = HOLD_KD):
        super().__init__()
        self.target = np.broadcast_to(np.asarray(angle, dtype=float), (6,)).copy()
        self.gains = (kp, kd)
        self.servo = PDServo(kp, kd)

    @classmethod
    def stack(cls, controllers: Sequence[Controller]) -> Controller:
        """One posture controller over the robots of ``controllers`` (of the same gains), targets per robot."""
        if cls is not HoldPosture or any(type(c) is not HoldPosture for c in controllers) or \
                len({c.gains for c in controllers}) > 1:
            return super().stack(controllers)
        gains = controllers[0].gains
        stacked = HoldPosture(kp=gains[0], kd=gains[1])
        Controller.__init__(stacked, len(controllers))
        stacked.target = np.array([c.target for c in controllers])
        return stacked

    def step(self, sensors: Sensors) -> np.ndarray:
        return self.servo(sensors.leg_angle, sensors.leg_speed, self.target)
