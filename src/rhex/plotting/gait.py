"""Figures of a run from its log (PNG; SI units inside, degrees on the plots' angle axes)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rhex.plotting import legend_below, pyplot, save_figure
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
    legend_below(ax, ncol=6)
    save_figure(fig, path)


def _window(log: RunLog, start: float | None, span: float | None) -> slice:
    """The rows from ``start`` (s; default the log's start) for ``span`` s (default: to the end)."""
    a = 0 if start is None else min(int(round(start / log.period)), max(log.n - 2, 0))
    b = log.n if span is None else min(log.n, a + int(round(span / log.period)) + 1)
    return slice(a, b)


def electrical(log: RunLog, path: Path, *, start: float | None = None, span: float | None = None,
               thesis_power: float | None = None, reproduces: str | None = None) -> None:
    """Fig. 41: bus voltage, battery current and electrical power over ``span`` s from ``start``, with the battery
    line V = V0 - I R of Fig. 41 (V0 = 25.9 V, R = 0.267 Ohm) and, given, the thesis's mean power (Table 6);
    ``reproduces``: the thesis figure it redraws, for its title."""
    plt = pyplot()
    w = _window(log, start, span)
    t, v, i, p = log.time[w], log.bus_voltage[w], log.battery_current[w], log.power[w]
    b = log.robot.params.battery
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 6.6))
    axes[0].plot(t, log.measured_bus_voltage[w], lw=0.6, label="measured (ours)")
    axes[0].plot(t, b.open_circuit_voltage - i * b.internal_resistance, "--",
                 label=f"Fig. 41: V0 - I R ({b.open_circuit_voltage:g} V, {b.internal_resistance:g} Ohm)")
    axes[0].plot(t, v, lw=0.8, label="true (ours)")
    axes[0].set_ylabel("bus voltage (V)")
    axes[1].plot(t, i)
    axes[1].set_ylabel("battery current (A)")
    axes[2].plot(t, p, label="ours")
    axes[2].axhline(float(p.mean()), color="C0", ls=":", label=f"our mean {p.mean():.0f} W")
    if thesis_power is not None:
        axes[2].axhline(thesis_power, color="k", ls="--", label=f"Table 6 mean {thesis_power:g} W")
    axes[2].set_ylabel("power (W)")
    axes[2].set_xlabel("time (s)")
    axes[0].legend(loc="upper center", bbox_to_anchor=(0.5, 1.32), ncol=3, fontsize="small", frameon=False)
    legend_below(axes[2], ncol=3, below=0.42)
    fig.suptitle(f"{reproduces} (thesis): power; ours beside it" if reproduces else "Power", y=1.0)
    save_figure(fig, path)


def leg_trajectory(log: RunLog, path: Path, *, leg: int = 1, state_names: tuple[str, ...] = (),
                   start: float | None = None, span: float | None = None,
                   thesis_angles: dict[str, float] | None = None, reproduces: str | None = None) -> None:
    """Fig. 40: one leg's angle over ``span`` s from ``start``, the controller's state shaded behind it, and, given,
    the thesis's angles (``thesis_angles``: label -> rad, e.g. Table 7's -theta_td) as dashed lines;
    ``reproduces``: the thesis figure it redraws, for its title."""
    plt = pyplot()
    i = leg - 1
    w = _window(log, start, span)
    t, angle, state = log.time[w], np.degrees(log.hip_angle[w, i]), log.leg_state[: log.n, i][w]
    fig, ax = plt.subplots(figsize=(9, 4.6))
    colours = plt.get_cmap("Pastel1")
    for a, b in _runs(state):
        ax.axvspan(t[a], t[min(b, len(t) - 1)], color=colours(int(state[a]) % 9), lw=0)
    ax.plot(t, angle, "k", lw=1)
    handles = [plt.Rectangle((0, 0), 1, 1, color=colours(k % 9)) for k in range(len(state_names))]
    labels = list(state_names)
    for k, (label, value) in enumerate((thesis_angles or {}).items()):
        handles.append(ax.axhline(np.degrees(value), color=f"C{k}", ls="--", lw=1))
        labels.append(label)
    if handles:
        legend_below(ax, handles, labels, ncol=min(len(labels), 5))
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"leg {leg} hip angle (deg, 0 = down)")
    what = f"leg {leg} trajectory with the controller's state"
    ax.set_title(f"{reproduces} (thesis): {what}; ours" if reproduces else what[0].upper() + what[1:])
    save_figure(fig, path)


def vertical_orbit(log: RunLog, path: Path, *, start: float = 1.0, thesis_plateau: float | None = None) -> None:
    """Fig. 42/45: body height against vertical velocity, stance and flight coloured, from ``start`` (s); given,
    Fig. 45's stance plateau of constant velocity (m/s) as a dashed line."""
    plt = pyplot()
    k0 = int(round(start / log.period))
    pose = log.body_pose()
    z, vz = pose["z_m"][k0:], pose["vz_mps"][k0:]
    on = log.contact()[k0:].any(axis=1)
    fig, ax = plt.subplots(figsize=(6, 5.6))
    ax.plot(vz[~on], z[~on] * 100, ".", ms=1.5, label="flight (ours)")
    ax.plot(vz[on], z[on] * 100, ".", ms=1.5, label="stance (ours)")
    if thesis_plateau is not None:
        ax.axvline(thesis_plateau, color="k", ls="--", lw=1, label=f"Fig. 45: plateau near {thesis_plateau:g} m/s")
    ax.set_xlabel("vertical velocity (m/s)")
    ax.set_ylabel("body height (cm)")
    ax.set_title("Fig. 42 and 45 (thesis): vertical orbit; ours")
    legend_below(ax, ncol=3)
    for handle in ax.get_legend().legend_handles[:2]:
        handle.set_markersize(8)
    save_figure(fig, path)


def horizontal_motion(log: RunLog, path: Path, *, thesis_speed: float | None = None) -> None:
    """Horizontal position and speed against time; given the thesis's mean pronking speed (Table 6), as the
    redraw of Fig. 46 (a pronk's)."""
    plt = pyplot()
    pose = log.body_pose()
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 5.4))
    ax1.plot(log.time, pose["x_m"])
    ax1.set_ylabel("x (m)")
    ax2.plot(log.time, pose["vx_mps"], lw=0.8, label="ours")
    if thesis_speed is not None:
        ax2.axhline(thesis_speed, color="k", ls="--", lw=1, label=f"Table 6 mean {thesis_speed:g} m/s")
        legend_below(ax2, ncol=2, below=0.3)
    ax2.set_ylabel("forward speed (m/s)")
    ax2.set_xlabel("time (s)")
    fig.suptitle("Fig. 46 (redrawn): horizontal position and speed" if thesis_speed is not None else
                 f"Horizontal position and speed ({log.robot.kind} model)")
    save_figure(fig, path)


def _runs(values: np.ndarray) -> list[tuple[int, int]]:
    change = np.flatnonzero(np.diff(values)) + 1
    bounds = np.r_[0, change, values.size]
    return list(zip(bounds[:-1].tolist(), bounds[1:].tolist()))
