"""Six hip motors, their PWM drives and one shared battery: duty in, hip torque out.

The plant makes torque the way the robot does (§2.2, Fig. 6-7):

* each drive is an ideal DC transformer with input resistance R_amp: it puts
  ``d * V_amp`` on its motor, d in [-1, 1] the PWM duty (locked anti-phase,
  LC-filtered, so the carrier is gone: §2.2);
* the motor loop obeys Eq. 1, ``L dI/dt = d*V_amp - xi - R_a*I`` with back-EMF
  ``xi = omega_motor / K_s`` (Table 1's speed constant);
* the drive draws ``I_b = d * I`` from the bus (Eq. 5), and all six drives share
  one battery, ``V_bus = V0 - R_b * sum(I_b)`` (Fig. 41);
* the drive clamps the motor current at its peak limit, and at its continuous
  limit once the I^2t (heating) estimate exceeds it;
* hip torque is ``I * N / K_s`` (torque constant = 1/K_s in SI, gear ratio N);
* the battery also feeds each drive's quiescent current (Table 2) and the
  electronics' constant power (taken at V0, as a current).

With one motor this is Eq. 9. Over a control period the duty is held (zero-order
hold) and the motor speed taken as constant; the winding current then relaxes
exponentially with ``tau = L/(R_a + d^2 (R_amp + R_b))`` (90 us, much shorter
than the 1 ms period), and the torque applied over the period is the exact mean
of that exponential. No MuJoCo here: the plant is numpy with one
numba-compiled kernel (it runs every millisecond), testable alone.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rhex.params import RobotParams

N_MOTORS = 6


class Actuators:
    """Motors + drives + battery. Call :meth:`step` once per control period.

    ``joint_of_motor`` says which hip joint each motor drives; motors sharing a
    joint add their torques (the sagittal model's left/right pairs). After a
    step, ``outputs`` rows are the period's ``duty``, mean motor ``current`` (A)
    and mean hip ``torque`` (N*m) per motor; ``joint_torque`` is the torque per
    joint; ``bus_voltage`` (V), ``battery_current`` (A) and ``power`` (W, what
    the battery delivers) are floats.
    """

    def __init__(self, params: RobotParams, control_period: float, joint_of_motor: np.ndarray | None = None):
        m, dr, b = params.motor, params.drive, params.battery
        self.dt = control_period
        self.joint_of_motor = np.arange(N_MOTORS) if joint_of_motor is None else np.asarray(joint_of_motor, dtype=np.int64)
        auxiliary = N_MOTORS * dr.quiescent_current + b.electronics_power / b.open_circuit_voltage
        # (K_s, N, R_a, R_amp, R_b, V0, L, I_peak, I_cont, I^2t decay per period, auxiliary bus current)
        self.constants = np.array([m.speed_constant, m.gear_ratio, m.resistance, dr.amplifier_resistance,
                                   b.internal_resistance, b.open_circuit_voltage, m.inductance, dr.peak_current,
                                   dr.continuous_current, np.exp(-control_period / dr.thermal_time_constant), auxiliary])
        self.reset()

    def reset(self) -> None:
        """Motors at rest; the bus carries only the drives' quiescent and the electronics' current."""
        self.outputs = np.zeros((3, N_MOTORS))
        self.duty, self.current, self.torque = self.outputs
        self.joint_torque = np.zeros(int(self.joint_of_motor.max()) + 1)
        self.identity = np.arange(self.joint_torque.size)
        self.winding_current = np.zeros(N_MOTORS)   # at the end of the period, A
        self.heating = np.zeros(N_MOTORS)           # I^2t filter state, A^2
        self.battery_current = float(self.constants[10])
        self.bus_voltage = float(self.constants[5] - self.constants[4] * self.battery_current)
        self.power = self.bus_voltage * self.battery_current

    def step(self, duty: np.ndarray, velocities: np.ndarray, speed_index: np.ndarray | None = None,
             joint_torque: np.ndarray | None = None) -> None:
        """Advance one control period with ``duty`` (6,) held.

        Motor i's hip speed (rad/s) is ``velocities[speed_index[joint_of_motor[i]]]`` (``speed_index``
        defaults to the identity, so ``velocities`` can be the joint speeds). The joint torques are
        written to ``joint_torque`` if given (e.g. MuJoCo's ``ctrl``), else to ``self.joint_torque``.
        """
        if duty.shape != (N_MOTORS,):
            raise ValueError(f"expected {N_MOTORS} duty commands, got an array of shape {duty.shape}")
        out = self.joint_torque if joint_torque is None else joint_torque
        index = self.identity if speed_index is None else speed_index
        self.bus_voltage, self.battery_current = _step(
            self.constants, self.dt, duty, velocities, index, self.joint_of_motor, self.winding_current,
            self.heating, self.outputs, out)
        if self.bus_voltage != self.bus_voltage:
            raise ValueError(f"duty commands must be finite numbers, got {duty}")
        self.power = self.bus_voltage * self.battery_current


@njit(cache=True)
def _step(c, dt, duty, velocities, speed_index, joint_of_motor, winding, heating, out, joint_torque):  # pragma: no cover - compiled
    ks, gear, r_a, r_amp, r_b, v0, inductance, i_peak, i_cont, heat_decay, i_aux = c
    n = duty.size
    d = np.empty(n)
    xi = np.empty(n)
    loop_r = np.empty(n)
    num, den = v0 - r_b * i_aux, 1.0
    for i in range(n):
        if not np.isfinite(duty[i]):
            return np.nan, np.nan
        d[i] = min(max(duty[i], -1.0), 1.0)
        xi[i] = velocities[speed_index[joint_of_motor[i]]] * gear / ks
        loop_r[i] = r_a + d[i] * d[i] * r_amp
        num += r_b * d[i] * xi[i] / loop_r[i]
        den += r_b * d[i] * d[i] / loop_r[i]
    # Quasi-static bus voltage with all drives on one battery (Eq. 5 and 8, generalised to six motors).
    v_bus = num / den
    i_bat = i_aux
    joint_torque[:] = 0.0
    for i in range(n):
        i_ss = (d[i] * v_bus - xi[i]) / loop_r[i]
        if inductance > 0.0:
            tau = inductance / (loop_r[i] + d[i] * d[i] * r_b)
            decay = np.exp(-dt / tau)
            gap = winding[i] - i_ss
            i_mean = i_ss + gap * (tau / dt) * (1.0 - decay)
            i_end = i_ss + gap * decay
        else:
            i_mean = i_end = i_ss
        limit = i_cont if heating[i] > i_cont * i_cont else i_peak
        current = min(max(i_mean, -limit), limit)
        winding[i] = min(max(i_end, -limit), limit)
        d_eff = d[i]
        if current != i_mean:
            # A limiting drive lowers its output voltage to xi + R_a*I: its effective duty.
            d_eff = min(max((xi[i] + r_a * current) / (v_bus - r_amp * d[i] * current), -1.0), 1.0)
        heating[i] = heating[i] * heat_decay + current * current * (1.0 - heat_decay)
        out[0, i] = d[i]
        out[1, i] = current
        out[2, i] = current * gear / ks
        joint_torque[joint_of_motor[i]] += out[2, i]
        i_bat += d_eff * current
    return v0 - r_b * i_bat, i_bat


def torque_speed_line(params: RobotParams, hip_speed: np.ndarray | float, duty: float = 1.0) -> np.ndarray:
    """Hip torque of one motor alone on the battery, steady state (Eq. 9 with dI/dt = 0), N*m."""
    m, dr, b = params.motor, params.drive, params.battery
    xi = np.asarray(hip_speed) * m.gear_ratio / m.speed_constant
    current = (duty * b.open_circuit_voltage - xi) / (m.resistance + duty ** 2 * (dr.amplifier_resistance + b.internal_resistance))
    return current * m.gear_ratio / m.speed_constant
