"""Figures of a run from its log (PNG; SI units inside, degrees on the plots' angle axes)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rhex.plotting import pyplot, save_figure
from rhex.simulation import RunLog


def body_motion(log: RunLog, path: Path) -> None:
    """Body height and pitch against time."""
    plt = pyplot()
    cols = log.body_pose()
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 5))
    ax1.plot(log.time, cols["z_m"] * 100)
    ax1.set_ylabel("body height (cm)")
    ax2.plot(log.time, np.degrees(cols["pitch_rad"]))
    ax2.set_ylabel("pitch (deg, + nose down)")
    ax2.set_xlabel("time (s)")
    fig.suptitle(f"Body motion ({log.robot.kind} model)")
    save_figure(fig, path)


def leg_angles(log: RunLog, path: Path) -> None:
    """Hip angle of legs 1-6 against time."""
    plt = pyplot()
    cols = log.columns()
    fig, ax = plt.subplots(figsize=(8, 4))
    for i in range(6):
        ax.plot(log.time, np.degrees(cols[f"leg{i + 1}_angle_rad"]), label=f"leg {i + 1}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("hip angle (deg, 0 = down)")
    ax.legend(ncol=6, fontsize="small")
    save_figure(fig, path)


def electrical(log: RunLog, path: Path) -> None:
    """Fig. 41: bus voltage, battery current and electrical power, with the battery model V = V0 - I*R."""
    plt = pyplot()
    v, i, p = log.bus_voltage, log.battery_current, log.power
    b = log.robot.params.battery
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 6))
    axes[0].plot(log.time, log.measured_bus_voltage, lw=0.6, label="measured")
    axes[0].plot(log.time, b.open_circuit_voltage - i * b.internal_resistance, "--", label="V0 - I R (Fig. 41)")
    axes[0].plot(log.time, v, lw=0.8, label="true")
    axes[0].set_ylabel("bus voltage (V)")
    axes[0].legend(fontsize="small")
    axes[1].plot(log.time, i)
    axes[1].set_ylabel("battery current (A)")
    axes[2].plot(log.time, p)
    axes[2].set_ylabel("power (W)")
    axes[2].set_xlabel("time (s)")
    save_figure(fig, path)


def leg_trajectory(log: RunLog, path: Path, *, leg: int = 1, state_names: tuple[str, ...] = ()) -> None:
    """Fig. 40: one leg's angle against time, the controller's state shaded behind it."""
    plt = pyplot()
    i = leg - 1
    angle = np.degrees(log.hip_angle[:, i])
    state = log.leg_state[: log.n, i]
    fig, ax = plt.subplots(figsize=(9, 4))
    colours = plt.get_cmap("Pastel1")
    for a, b in _runs(state):
        ax.axvspan(log.time[a], log.time[min(b, log.n - 1)], color=colours(int(state[a]) % 9), lw=0)
    ax.plot(log.time, angle, "k", lw=1)
    handles = [plt.Rectangle((0, 0), 1, 1, color=colours(k % 9)) for k in range(len(state_names))]
    if state_names:
        ax.legend(handles, state_names, ncol=len(state_names), fontsize="small", loc="upper right")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"leg {leg} hip angle (deg, 0 = down)")
    ax.set_title(f"Leg {leg} trajectory with controller state (cf. Fig. 40)")
    save_figure(fig, path)


def vertical_orbit(log: RunLog, path: Path, *, start: float = 1.0) -> None:
    """Fig. 42/45: body height against vertical velocity, stance and flight coloured."""
    plt = pyplot()
    k0 = int(round(start / log.period))
    pose = log.body_pose()
    z, vz = pose["z_m"][k0:], pose["vz_mps"][k0:]
    on = log.contact()[k0:].any(axis=1)
    fig, ax = plt.subplots(figsize=(6, 5))
    ax.plot(vz[~on], z[~on] * 100, ".", ms=1.5, label="flight")
    ax.plot(vz[on], z[on] * 100, ".", ms=1.5, label="stance")
    ax.set_xlabel("vertical velocity (m/s)")
    ax.set_ylabel("body height (cm)")
    ax.set_title("Vertical orbit (cf. Fig. 42, 45)")
    ax.legend(markerscale=6)
    save_figure(fig, path)


def horizontal_motion(log: RunLog, path: Path) -> None:
    """Fig. 46: horizontal position and speed against time."""
    plt = pyplot()
    pose = log.body_pose()
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 5))
    ax1.plot(log.time, pose["x_m"])
    ax1.set_ylabel("x (m)")
    ax2.plot(log.time, pose["vx_mps"], lw=0.8)
    ax2.set_ylabel("forward speed (m/s)")
    ax2.set_xlabel("time (s)")
    fig.suptitle("Horizontal position and speed (cf. Fig. 46)")
    save_figure(fig, path)


def _runs(values: np.ndarray) -> list[tuple[int, int]]:
    change = np.flatnonzero(np.diff(values)) + 1
    bounds = np.r_[0, change, values.size]
    return list(zip(bounds[:-1].tolist(), bounds[1:].tolist()))
