"""PD leg servo: duty from encoder angle and speed errors, saturated at the drive's duty range."""

from __future__ import annotations

import numpy as np
from numba import njit


class PDServo:
    """``duty = clip(kp*(theta_d - theta) + kd*(omega_d - omega) + omega_d * k_e / V, -limit, limit)`` per leg.

    Gains are in duty per radian and duty per rad/s. At duty d the hip sees
    about ``d * 6.3 N*m`` at stall (Table 9), so kp = 3 /rad gives 1.9 N*m for
    0.1 rad of error. At d = 0 the drive shorts the motor and back-EMF brakes
    the leg (0.22 N*m per rad/s at the hip), so the servo is damped even with kd = 0.

    ``back_emf`` (k_e, volts per hip rad/s: gear ratio / speed constant, Table 1) feeds forward the duty
    that holds the target speed against the motor's back-EMF at bus voltage V; it is saturated with the
    rest. kp and kd may be arrays the caller changes in place (gains per phase, :mod:`rhex.control.servo`).
    Per-leg arrays are (6,) or, for R robots, (R, 6) with the bus voltage (R, 1).
    """

    def __init__(self, kp: float | np.ndarray, kd: float | np.ndarray, duty_limit: float = 1.0, *,
                 back_emf: float = 0.0):
        self.kp = np.asarray(kp, dtype=float)
        self.kd = np.asarray(kd, dtype=float)
        self.duty_limit = duty_limit
        self.back_emf = back_emf

    def __call__(self, angle: np.ndarray, speed: np.ndarray, target_angle: np.ndarray | float,
                 target_speed: np.ndarray | float = 0.0, bus_voltage: float | None = None) -> np.ndarray:
        duty = self.kp * (target_angle - angle) + self.kd * (target_speed - speed)
        if self.back_emf:
            if bus_voltage is None:
                raise ValueError("a servo with back-EMF feed-forward needs the bus voltage")
            duty = duty + target_speed * self.back_emf / np.maximum(bus_voltage, 1.0)
        return np.minimum(np.maximum(duty, -self.duty_limit), self.duty_limit)


@njit(cache=True, nogil=True)
def servo_duty(robots, angle, speed, bus, target, target_speed, kp, kd, back_emf, duty):  # pragma: no cover - compiled
    """:class:`PDServo` with back-EMF feed-forward, compiled over the robots numbered ``robots`` of (R, 6) arrays
    (``bus``: (R,) measured bus voltage, V), into ``duty``: the controllers that drive batches use it."""
    for r in robots:
        for i in range(angle.shape[1]):
            d = kp[r, i] * (target[r, i] - angle[r, i]) + kd[r, i] * (target_speed[r, i] - speed[r, i])
            if back_emf:
                d = d + target_speed[r, i] * back_emf / max(bus[r], 1.0)
            duty[r, i] = -1.0 if d < -1.0 else (1.0 if d > 1.0 else d)
