"""Kicks: an instantaneous change of one robot's state at a control period, for maps of the gait
(:mod:`rhex.experiments.stability`).

A kick adds to the body's coordinates (:func:`coordinates` of the model kind) and to the controller's carried
state (its ``CARRIED`` names, :class:`rhex.control.interface.Controller`) at the start of the control period
that holds its time, before the robot computer reads its sensors; everything else (the legs, the plant, the
sensors, the controller's phase) is left as it is. The body's coordinates:

* ``height``: the body centre above the ground beneath it, m;
* ``forward_speed``, ``lateral_speed``: the body centre's horizontal velocity in the heading frame, m/s
  (the sagittal model's is its x speed);
* ``roll``, ``pitch``: the log's Z-Y-X angles (pitch + nose down), rad; the sagittal model's pitch hinge;
* ``roll_rate``, ``pitch_rate``, ``yaw_rate``: the body's angular velocity in body axes, rad/s.

The sagittal model has four (height, forward speed, pitch, pitch rate); the 3D model adds roll, lateral speed,
roll rate and yaw rate. Position along the course and heading are left out: the gait does not depend on them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from rhex.control.interface import Controller
from rhex.errors import InputError
from rhex.model import RobotModel

SAGITTAL = ("height", "forward_speed", "pitch", "pitch_rate")
THREE_D = ("height", "forward_speed", "lateral_speed", "roll", "pitch", "roll_rate", "pitch_rate", "yaw_rate")


def coordinates(robot: RobotModel) -> tuple[str, ...]:
    """The body coordinates of ``robot``'s model kind (module docstring)."""
    return SAGITTAL if robot.kind.planar else THREE_D


@dataclass(frozen=True)
class Kick:
    """Add ``body`` (name, change in SI; module docstring) and ``controller`` (a carried state's name, change) to
    one robot's state at the period holding ``time`` (s)."""

    time: float
    body: tuple[tuple[str, float], ...] = ()
    controller: tuple[tuple[str, float], ...] = ()


def body_coordinates(robot: RobotModel, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
    """(n, d) the body coordinates (:func:`coordinates`' order) of the rows of ``qpos`` (n, nq) and ``qvel``."""
    kind = robot.kind
    x = qpos[:, kind.x_qpos]
    if kind.planar:
        height = qpos[:, kind.z_qpos] - robot.terrain.height(x)
        return np.column_stack([height, qvel[:, kind.forward_dof], qpos[:, 2], qvel[:, 2]])
    q = kind.quat_qpos
    yaw, pitch, roll = Rotation.from_quat(qpos[:, q:q + 4], scalar_first=True).as_euler("ZYX").T
    height = qpos[:, kind.z_qpos] - robot.terrain.height(x, qpos[:, 1])
    vx, vy = qvel[:, 0], qvel[:, 1]
    forward, lateral = vx * np.cos(yaw) + vy * np.sin(yaw), -vx * np.sin(yaw) + vy * np.cos(yaw)
    return np.column_stack([height, forward, lateral, roll, pitch, qvel[:, 3], qvel[:, 4], qvel[:, 5]])


def check_kick(robot: RobotModel, controller: Controller, kick: Kick) -> None:
    """InputError unless ``kick`` names the model's body coordinates and the controller's carried state, at a time
    of 0 s or later."""
    allowed = coordinates(robot)
    for name, _ in kick.body:
        if name not in allowed:
            raise InputError(f"a kick of {name!r}: not a body coordinate of the {robot.kind.name} model; allowed: "
                             f"{', '.join(allowed)}")
    for name, _ in kick.controller:
        if name not in controller.CARRIED:
            raise InputError(f"a kick of {name!r}: the {controller.name} controller carries no such state; allowed: "
                             f"{', '.join(controller.CARRIED) or 'none'}")
    if not (math.isfinite(kick.time) and kick.time >= 0):
        raise InputError(f"a kick at {kick.time} s: allowed: 0 s or later")


def kick_body(robot: RobotModel, qpos: np.ndarray, qvel: np.ndarray, changes: tuple[tuple[str, float], ...]) -> None:
    """Add ``changes`` (checked: :func:`check_kick`) to the body coordinates of one robot's ``qpos`` and ``qvel``
    (its rows, in place)."""
    delta = dict.fromkeys(coordinates(robot), 0.0)
    for name, value in changes:
        delta[name] += float(value)
    kind = robot.kind
    qpos[kind.z_qpos] += delta["height"]
    if kind.planar:
        qvel[kind.forward_dof] += delta["forward_speed"]
        qpos[2] += delta["pitch"]
        qvel[2] += delta["pitch_rate"]
        return
    q = kind.quat_qpos
    yaw, pitch, roll = Rotation.from_quat(qpos[q:q + 4], scalar_first=True).as_euler("ZYX")
    if delta["pitch"] or delta["roll"]:       # else the attitude stays as it is, to the bit
        turned = Rotation.from_euler("ZYX", [yaw, pitch + delta["pitch"], roll + delta["roll"]])
        qpos[q:q + 4] = turned.as_quat(scalar_first=True)
    forward, lateral = delta["forward_speed"], delta["lateral_speed"]
    qvel[0] += forward * math.cos(yaw) - lateral * math.sin(yaw)
    qvel[1] += forward * math.sin(yaw) + lateral * math.cos(yaw)
    qvel[3] += delta["roll_rate"]
    qvel[4] += delta["pitch_rate"]
    qvel[5] += delta["yaw_rate"]
