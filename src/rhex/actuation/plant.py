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

With one motor this is Eq. 9. The duty is held over the control period, as a PWM
drive holds it, and the electrical model advances with every physics substep
from the state MuJoCo has, in two halves around the substep:

* :meth:`Actuators.drive` (before it): the bus voltage from the speeds MuJoCo
  has now (quasi-static, all drives on one battery), then each motor's winding
  current over the substep as the exact solution of Eq. 1 with the bus held,
  which is affine in the hip speed: ``torque = a - b * omega``. The runner hands
  ``a`` and ``b`` to MuJoCo as an affine actuator, which its implicit
  integrator evaluates at the speed the substep ends with;
* :meth:`Actuators.settle` (after it): the currents at that speed, so the
  mechanical power ``xi * I`` is the torque MuJoCo applied times the angle it
  turned, and the battery's energy closes exactly into mechanical output,
  copper losses (R_a and R_amp), the winding's field energy and the constant
  load (:attr:`Actuators.energy`).

No MuJoCo here: the plant is numpy with numba-compiled kernels (they run at every
physics substep, each over all the robots of a batch), testable alone through
:meth:`Actuators.step`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rhex.params import RobotParams

N_MOTORS = 6
ENERGY_TERMS = ("battery", "mechanical", "copper", "winding", "constant")


class Actuators:
    """Motors + drives + battery, advanced one physics substep at a time; one robot, or ``robots`` of them
    with the same parameters, each its own battery (every array then gains a leading robot axis).

    ``joint_of_motor`` says which hip joint each motor drives; motors sharing a
    joint add their torques (the sagittal model's left/right pairs). A control
    period is :meth:`command` (the duties to hold), then per substep
    :meth:`drive`, the physics, :meth:`settle`. After the period, ``outputs``
    rows are the period's ``duty``, mean motor ``current`` (A) and mean hip
    ``torque`` (N*m) per motor; ``bus_voltage`` (V, the last substep's, what the
    voltmeter reads next), and the period's means ``battery_current`` (A) and
    ``power`` (W, what the battery delivers); ``energy`` holds the run's
    cumulative energies (J) in the order of ``ENERGY_TERMS``: what the battery
    delivered = mechanical output + copper losses + winding field energy +
    constant load. With ``robots`` these are per robot: ``outputs`` (R, 3, 6), the bus values (R,),
    ``energy`` (R, 5); one robot's are (3, 6), floats and (5,).
    """

    def __init__(self, params: RobotParams, control_period: float, joint_of_motor: np.ndarray | None = None,
                 substeps: int = 1, *, robots: int | None = None):
        m, dr, b = params.motor, params.drive, params.battery
        self.substeps = substeps
        self.robots = robots
        h = control_period / substeps
        self.joint_of_motor = np.arange(N_MOTORS) if joint_of_motor is None else np.asarray(joint_of_motor, dtype=np.int64)
        auxiliary = N_MOTORS * dr.quiescent_current + b.electronics_power / b.open_circuit_voltage
        # (K_s, N, R_a, R_amp, R_b, V0, L, I_peak, I_cont, I^2t decay per substep, auxiliary bus current, substep s)
        self.constants = np.array([m.speed_constant, m.gear_ratio, m.resistance, dr.amplifier_resistance,
                                   b.internal_resistance, b.open_circuit_voltage, m.inductance, dr.peak_current,
                                   dr.continuous_current, np.exp(-h / dr.thermal_time_constant), auxiliary, h])
        self.reset()

    def reset(self) -> None:
        """Motors at rest; the bus carries only the drives' quiescent and the electronics' current."""
        r = 1 if self.robots is None else self.robots
        self.all = np.arange(r)
        self.batch_outputs = np.zeros((r, 3, N_MOTORS))
        self.batch_duty = self.batch_outputs[:, 0]
        n_joints = int(self.joint_of_motor.max()) + 1
        # Each joint's torque over the substep is joint_force + joint_bias[:, 2] * omega (N*m): MuJoCo's
        # ctrl and biasprm of an affine actuator (the bias's velocity term is minus the back-EMF damping).
        self.joint_force = np.zeros((r, n_joints))
        self.joint_bias = np.zeros((r, n_joints, 10))
        self.identity = np.arange(n_joints)
        # Per motor: winding current now, I^2t filter state, the limited current over the substep (0: the drive
        # does not limit), the period's sum of substep mean currents; and, fixed by the duty for the period, the
        # loop resistance and the exponential weights of Eq. 1 over a substep (_exponential).
        self.motor_state = np.zeros((r, 8, N_MOTORS))
        # Per robot: the substep's bus voltage; the period's means of bus voltage, battery current and power; the
        # substeps done this period.
        self.bus = np.zeros((r, 5))
        self.batch_energy = np.zeros((r, len(ENERGY_TERMS)))
        self.reset_rows(self.all)
        if self.robots is None:                      # one robot: its rows
            self.outputs, self.energy = self.batch_outputs[0], self.batch_energy[0]
        else:
            self.outputs, self.energy = self.batch_outputs, self.batch_energy
        self.duty, self.current, self.torque = (self.outputs[..., i, :] for i in range(3))

    def reset_rows(self, rows: int | np.ndarray) -> None:
        """These robots' motors at rest, their energies zero; their buses carry only the drives' quiescent and the
        electronics' current."""
        for state in (self.batch_outputs, self.joint_force, self.joint_bias, self.motor_state, self.batch_energy):
            state[rows] = 0.0
        battery_current = float(self.constants[10])
        voltage = float(self.constants[5] - self.constants[4] * battery_current)
        self.bus[rows] = (voltage, voltage, battery_current, voltage * battery_current, 0.0)

    def _value(self, column: int) -> np.ndarray | float:
        values = self.bus[:, column]
        return float(values[0]) if self.robots is None else values

    bus_voltage = property(lambda self: self._value(0), doc="V, the last substep's bus voltage")
    battery_current = property(lambda self: self._value(2), doc="A, the period's mean battery current")
    power = property(lambda self: self._value(3), doc="W, the period's mean battery power")

    def command(self, duty: np.ndarray) -> None:
        """Hold ``duty`` (6,) or (R, 6), clipped to [-1, 1], over the coming control period."""
        if duty.ndim == 1:
            duty = duty.reshape(1, -1)
        if duty.shape != self.batch_duty.shape:
            robots = "" if self.robots is None else f" for each of {self.robots} robots"
            raise ValueError(f"expected {N_MOTORS} duty commands{robots}, got an array of shape {duty.shape}")
        bad = _command(self.constants, self.all, duty, self.batch_duty, self.motor_state, self.bus)
        if bad >= 0:
            raise ValueError(f"duty commands must be finite numbers, got {duty[bad]}")

    def drive(self, velocities: np.ndarray) -> None:
        """Before a substep: the bus voltage and each joint's torque ``joint_force + joint_bias[:, 2] * omega``
        over it, from the hip speeds ``velocities`` (rad/s; (6,) or (R, 6)) now."""
        _drive(self.constants, self.all, self.batch_duty, _rows(velocities), self.identity, self.joint_of_motor,
               self.motor_state, self.bus, self.joint_force, self.joint_bias)

    def settle(self, velocities: np.ndarray) -> None:
        """After a substep: the currents at the hip speeds it ended with, and the energy it moved."""
        settle_robots(self.constants, self.all, self.batch_duty, _rows(velocities), self.identity,
                      self.joint_of_motor, self.motor_state, self.bus, self.batch_energy, self.batch_outputs)

    def wired(self, velocities: np.ndarray, speed_index: np.ndarray, joint_force: np.ndarray,
              joint_bias: np.ndarray) -> "WiredPlant":
        """This plant wired to a batch's MuJoCo arrays (all (R, ...)): the runner's per-substep calls, without
        the checks of each call above."""
        return WiredPlant(self, velocities, speed_index, joint_force, joint_bias)

    def step(self, duty: np.ndarray, velocities: np.ndarray) -> None:
        """A whole control period at constant hip speeds ``velocities`` (6,) or (R, 6), rad/s: the plant alone."""
        self.command(duty)
        for _ in range(self.substeps):
            self.drive(velocities)
            self.settle(velocities)

    @property
    def winding_current(self) -> np.ndarray:
        """(6,) or (R, 6) winding current at the end of the last substep, A."""
        return self.motor_state[0, 0] if self.robots is None else self.motor_state[:, 0]


class WiredPlant:
    """A plant's control period on fixed arrays (:meth:`Actuators.wired`): :meth:`begin` (hold the duties
    and drive the first substep), :meth:`between` substeps, and after the last :func:`settle_robots` on
    ``constants`` and ``settle_args`` (compiled callers call it in their own kernel); each for the robots
    numbered ``robots``."""

    def __init__(self, plant: Actuators, velocities: np.ndarray, speed_index: np.ndarray, joint_force: np.ndarray,
                 joint_bias: np.ndarray):
        self.plant = plant
        self._state = (plant.batch_duty, velocities, speed_index, plant.joint_of_motor, plant.motor_state, plant.bus)
        self._drive = (joint_force, joint_bias)
        self._settle = (plant.batch_energy, plant.batch_outputs)
        self.constants, self.settle_args = plant.constants, (*self._state, *self._settle)

    def begin(self, duty: np.ndarray, robots: np.ndarray, last: np.ndarray) -> None:
        """Hold ``duty`` (R, 6), and copy it to ``last`` (what the robot computer commanded, for its next
        readings), then drive the first substep."""
        bad = _command_and_drive(self.plant.constants, robots, duty, last, *self._state, *self._drive)
        if bad >= 0:
            raise ValueError(f"duty commands must be finite numbers, got {duty[bad]}")

    def between(self, robots: np.ndarray) -> None:
        _settle_and_drive(self.plant.constants, robots, *self._state, *self._settle, *self._drive)



def _rows(values: np.ndarray) -> np.ndarray:
    """Per-robot rows of a one-robot (n,) or a batch's (R, n) array."""
    return values[None] if values.ndim == 1 else values


@njit(cache=True, nogil=True)
def _exponential(inductance, r, h):  # pragma: no cover - compiled
    """For Eq. 1 with constant drive over h: the weights of the start current in the substep's mean (f), in its
    mean square (f2), and at its end (e)."""
    if inductance <= 0.0:
        return 0.0, 0.0, 0.0
    tau = inductance / r
    e = np.exp(-h / tau)
    return (tau / h) * (1.0 - e), (tau / (2.0 * h)) * (1.0 - e * e), e


@njit(cache=True, nogil=True)
def _command(c, robots, duty, held, state, bus):  # pragma: no cover - compiled
    """Hold each robot's duties, clipped to [-1, 1], with what they fix for the period (each loop's resistance
    and Eq. 1's exponential weights), and clear the period's sums; the first robot with a duty not finite, or -1."""
    r_a, r_amp, inductance, h = c[2], c[3], c[6], c[11]
    for r in robots:
        for i in range(duty.shape[1]):
            if not np.isfinite(duty[r, i]):
                return r
            d = min(max(duty[r, i], -1.0), 1.0)
            held[r, i] = d
            state[r, 3, i] = 0.0
            state[r, 4, i] = r_a + d * d * r_amp
            state[r, 5, i], state[r, 6, i], state[r, 7, i] = _exponential(inductance, state[r, 4, i], h)
        bus[r, 1:5] = 0.0
    return -1


@njit(cache=True, nogil=True)
def _command_and_drive(c, robots, duty, last, held, velocities, speed_index, joint_of_motor, state, bus, joint_force,
                       joint_bias):  # pragma: no cover - compiled
    """:func:`_command` then :func:`_drive`, in one call; the duties as commanded copied to ``last``."""
    last[:] = duty
    bad = _command(c, robots, duty, held, state, bus)
    if bad < 0:
        _drive(c, robots, held, velocities, speed_index, joint_of_motor, state, bus, joint_force, joint_bias)
    return bad


@njit(cache=True, nogil=True)
def _drive(c, robots, duty, velocities, speed_index, joint_of_motor, state, bus, joint_force,
           joint_bias):  # pragma: no cover - compiled
    for r in robots:
        _drive_one(c, duty[r], velocities[r], speed_index, joint_of_motor, state[r], bus[r], joint_force[r],
                   joint_bias[r])


@njit(cache=True, nogil=True)
def settle_robots(c, robots, duty, velocities, speed_index, joint_of_motor, state, bus, energy,
                  out):  # pragma: no cover - compiled
    """After a substep, for the robots numbered ``robots``: the currents at the speeds it ended with, and the
    energy it moved (:meth:`Actuators.settle`)."""
    for r in robots:
        _settle_one(c, duty[r], velocities[r], speed_index, joint_of_motor, state[r], bus[r], energy[r], out[r])


@njit(cache=True, nogil=True)
def _settle_and_drive(c, robots, duty, velocities, speed_index, joint_of_motor, state, bus, energy, out,
                      joint_force, joint_bias):  # pragma: no cover - compiled
    for r in robots:
        _settle_one(c, duty[r], velocities[r], speed_index, joint_of_motor, state[r], bus[r], energy[r], out[r])
        _drive_one(c, duty[r], velocities[r], speed_index, joint_of_motor, state[r], bus[r], joint_force[r],
                   joint_bias[r])


@njit(cache=True, nogil=True)
def _drive_one(c, duty, velocities, speed_index, joint_of_motor, state, bus, joint_force,
               joint_bias):  # pragma: no cover - compiled
    ks, gear, r_a, r_amp, r_b, v0, inductance, i_peak, i_cont, heat_decay, i_aux, h = c
    ke = gear / ks
    n = duty.size
    # Quasi-static bus with all drives on one battery (Eq. 5 and 8, generalised to six motors): a free drive's
    # mean current is alpha*V + beta; a limiting drive draws its power P from the bus, so
    # A*V^2 - B*V + C = 0 with A = 1 + r_b*sum(d*alpha), B = V0 - r_b*(i_aux + sum(d*beta)), C = r_b*sum(P).
    # Which drives limit depends on V: start from the last substep's choice and repeat until it holds.
    v_bus = bus[0]
    for _ in range(8):
        a_sum, b_sum, c_sum = 1.0, v0 - r_b * i_aux, 0.0
        for i in range(n):
            d, r, f = duty[i], state[4, i], state[5, i]
            xi = velocities[speed_index[joint_of_motor[i]]] * ke
            if state[2, i] != 0.0:
                current = state[2, i]
                c_sum += r_b * ((xi + r_a * current) * current + r_amp * d * d * current * current)
            else:
                a_sum += r_b * d * (1.0 - f) * d / r
                b_sum -= r_b * d * (f * state[0, i] - (1.0 - f) * xi / r)
        disc = b_sum * b_sum - 4.0 * a_sum * c_sum
        v_bus = (b_sum + np.sqrt(disc if disc > 0.0 else 0.0)) / (2.0 * a_sum)
        changed = False
        for i in range(n):
            d, r, f = duty[i], state[4, i], state[5, i]
            xi = velocities[speed_index[joint_of_motor[i]]] * ke
            mean = (1.0 - f) * (d * v_bus - xi) / r + f * state[0, i]     # what it would carry unlimited
            limit = i_cont if state[1, i] > i_cont * i_cont else i_peak
            current = 0.0
            if mean > limit:
                current = limit
            elif mean < -limit:
                current = -limit
            if current != state[2, i]:
                state[2, i] = current
                changed = True
        if not changed:
            break
    bus[0] = v_bus
    joint_force[:] = 0.0
    joint_bias[:, 2] = 0.0
    for i in range(n):
        j = joint_of_motor[i]
        if state[2, i] != 0.0:
            joint_force[j] += ke * state[2, i]
        else:
            r, f = state[4, i], state[5, i]
            joint_force[j] += ke * ((1.0 - f) * duty[i] * v_bus / r + f * state[0, i])
            joint_bias[j, 2] -= ke * ke * (1.0 - f) / r


@njit(cache=True, nogil=True)
def _settle_one(c, duty, velocities, speed_index, joint_of_motor, state, bus, energy,
                out):  # pragma: no cover - compiled
    ks, gear, r_a, r_amp, r_b, v0, inductance, i_peak, i_cont, heat_decay, i_aux, h = c
    ke = gear / ks
    v_bus = bus[0]
    i_bat = i_aux
    for i in range(duty.size):
        d = duty[i]
        xi = velocities[speed_index[joint_of_motor[i]]] * ke
        i0 = state[0, i]
        if state[2, i] != 0.0:
            mean = state[2, i]     # the limit, with the sign it had when the substep began
            square, end = mean * mean, mean
            field = 0.5 * inductance * (end * end - i0 * i0)
            # The limiting drive lowers its output voltage to U, what the motor takes: r_amp*I*d^2 - V*d + U = 0.
            u = xi + r_a * mean + field / (mean * h)
            disc = v_bus * v_bus - 4.0 * r_amp * mean * u
            d_eff = 2.0 * u / (v_bus + np.sqrt(disc if disc > 0.0 else 0.0))
        else:
            r, f, f2, e = state[4, i], state[5, i], state[6, i], state[7, i]
            i_ss = (d * v_bus - xi) / r
            gap = i0 - i_ss
            mean = i_ss + gap * f
            square = i_ss * i_ss + 2.0 * i_ss * gap * f + gap * gap * f2
            end = i_ss + gap * e
            field = 0.5 * inductance * (end * end - i0 * i0)
            d_eff = d
        state[0, i] = end
        state[1, i] = state[1, i] * heat_decay + square * (1.0 - heat_decay)
        state[3, i] += mean
        energy[1] += xi * mean * h
        energy[2] += (r_a * square + r_amp * d_eff * d_eff * square) * h
        energy[3] += field
        i_bat += d_eff * mean
    energy[0] += v_bus * i_bat * h
    energy[4] += v_bus * i_aux * h
    bus[4] += 1.0
    k = bus[4]
    bus[1] = (bus[1] * (k - 1.0) + v_bus) / k
    bus[2] = (bus[2] * (k - 1.0) + i_bat) / k
    bus[3] = (bus[3] * (k - 1.0) + v_bus * i_bat) / k
    for i in range(duty.size):
        out[0, i] = duty[i]
        out[1, i] = state[3, i] / k
        out[2, i] = out[1, i] * ke


def torque_speed_line(params: RobotParams, hip_speed: np.ndarray | float, duty: float = 1.0) -> np.ndarray:
    """Hip torque of one motor alone on the battery, steady state (Eq. 9 with dI/dt = 0), N*m."""
    m, dr, b = params.motor, params.drive, params.battery
    xi = np.asarray(hip_speed) * m.gear_ratio / m.speed_constant
    current = (duty * b.open_circuit_voltage - xi) / (m.resistance + duty ** 2 * (dr.amplifier_resistance + b.internal_resistance))
    return current * m.gear_ratio / m.speed_constant
