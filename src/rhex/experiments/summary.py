"""Figures of merit of a run, from its log (SI inside; the keys carry their units)."""

from __future__ import annotations

import numpy as np

from rhex.series import intervals
from rhex.simulation import RunLog


def run_summary(log: RunLog) -> dict:
    """Body height, pitch, electrical power and energy, currents and toe creep of a run."""
    pose = log.body_pose()
    n = log.n
    if n == 0:
        return {"simulated_time_s": 0.0}
    rob, p = log.robot, log.robot.params
    power = log.power
    contact = log.contact()
    toes = log.toe_positions()
    creep = 0.0
    for j in range(rob.n_legs):
        # Horizontal toe travel within each contact: static friction should hold it still.
        for start, stop in intervals(contact[:, j]):
            xy = toes[start:stop, j, :2]
            creep = max(creep, float(np.max(np.linalg.norm(xy - xy[0], axis=1))))
    half = slice(n // 2, n)
    compression = log.spring_compression[half]
    return {
        "simulated_time_s": log.duration,
        "complete": log.complete,
        "mean_body_height_m": float(pose["z_m"].mean()),
        "max_abs_pitch_deg": float(np.degrees(np.abs(pose["pitch_rad"]).max())),
        "distance_m": log.travelled(0, n),
        "mean_spring_compression_second_half_m": float(compression.mean()),
        "static_compression_mg_over_nk_m": rob.static_compression(),
        "mean_power_w": float(power.mean()),
        "energy_j": float(power.sum() * log.period),
        "mean_bus_voltage_v": float(log.bus_voltage.mean()),
        "min_bus_voltage_v": float(log.bus_voltage.min()),
        "peak_motor_current_a": float(np.abs(log.motor_current).max()),
        "toe_creep_in_contact_m": creep,
        "contact_fraction": float(contact.any(axis=1).mean()),
        "battery_model": f"V = {p.battery.open_circuit_voltage} V - I * {p.battery.internal_resistance} ohm (Fig. 41)",
    }
