"""Where a stance's energy goes (§4.1-4.3): hip work in, leg damping out, the vertical oscillator's gain.

The thesis's template needs the stance to "stimulate the vertical spring-mass
oscillator" (§4.3) with hip torque alone. Per stance of the whole robot
(from :class:`rhex.experiments.gait.Hops`) this sums, from the log:

* the hips' mechanical work, the integral of joint torque times hip speed;
* the legs' damping loss, the integral of c * (compression rate)^2;
* the vertical oscillator's energy at touchdown and liftoff, 1/2 m vz^2 of the
  body's centre (the flight's ballistic energy above the stance's end height);
* the change of the robot's total mechanical energy (MuJoCo's kinetic plus
  gravity and spring potential energy), which the hip work minus the damping
  can only exceed by what contacts and stops dissipate.

All SI (J, m/s).
"""

from __future__ import annotations

import mujoco
import numpy as np

from rhex.experiments.gait import Hops
from rhex.experiments.statistics import mean_std
from rhex.simulation import RunLog


def mechanical_energy(log: RunLog, rows: np.ndarray) -> np.ndarray:
    """Total mechanical energy (J: kinetic + gravity + springs) of the logged state at ``rows``."""
    model = log.robot.model
    data = mujoco.MjData(model)
    out = np.empty(rows.size)
    for i, k in enumerate(rows):
        log.load_row(k, data)
        mujoco.mj_forward(model, data)
        out[i] = data.energy[0] + data.energy[1]
    return out


def stance_energy(log: RunLog, *, start: float = 1.0) -> dict:
    """Per-stance energy balance from ``start`` (s): means and spreads over the stances."""
    rob, p = log.robot, log.robot.params
    n = log.n
    joint_torque = np.zeros((n, rob.n_legs))
    for motor, joint in enumerate(rob.motor_to_joint):
        joint_torque[:, joint] += log.hip_torque[:, motor]
    hip_power = (joint_torque * log.leg_hip_speed).sum(axis=1)
    damping = rob.legs_damping()
    damper_power = (damping * log.spring_speed ** 2).sum(axis=1)
    vz = log.body_pose()["vz_mps"]
    mass = p.total_mass
    stances = Hops.of(log, start).stance
    if not stances:
        return {"stances": 0}
    starts = np.array([a for a, _ in stances])
    ends = np.array([b for _, b in stances])
    energy_start, energy_end = mechanical_energy(log, starts), mechanical_energy(log, ends)
    hip = np.array([hip_power[a:b].sum() * log.period for a, b in stances])
    damp = np.array([damper_power[a:b].sum() * log.period for a, b in stances])
    change = energy_end - energy_start
    return {
        "stances": len(stances),
        "hip_work_j": mean_std(hip),
        "damping_loss_j": mean_std(damp),
        "mechanical_energy_change_j": mean_std(change),
        "other_losses_j": mean_std(hip - damp - change),          # contacts, stops, friction: >= 0
        "touchdown_vertical_speed_mps": mean_std(vz[starts]),
        "liftoff_vertical_speed_mps": mean_std(vz[ends]),
        "vertical_energy_gain_j": mean_std(0.5 * mass * (vz[ends] ** 2 - vz[starts] ** 2)),
    }
