"""The tripod walk's figures (PNG): Fig. 3 redrawn, and the sweep's speed map."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from rhex.control.legs import TRIPOD_A
from rhex.control.tripod import TripodGait
from rhex.plotting import pyplot, save_figure
from rhex.simulation import RunLog

if TYPE_CHECKING:
    from rhex.experiments.walking import WalkSweep

CLOCK_LEGS = (1, 4)   # one leg of each tripod (1-3-5 and 4-6-2), both front legs


def tripod_clock(log: RunLog, path: Path, *, gait: TripodGait, walking_state: int, settle: float,
                 cycles: float) -> None:
    """Fig. 3 redrawn: the Buehler clock's desired hip angle of each tripod (dashed) and the measured angle of a
    leg of each (solid), wrapped to +-180 deg, over ``cycles`` clock periods from ``settle`` s after the clock
    started (the first row whose leg state is ``walking_state``), the commanded stance sweep shaded."""
    plt = pyplot()
    walking = np.flatnonzero(log.leg_state[: log.n, 0] == walking_state)
    clock_start = float(log.time[walking[0]]) if walking.size else None
    a = 0 if clock_start is None else min(int(round((clock_start + settle) / log.period)), max(log.n - 2, 0))
    w = slice(a, min(log.n, a + int(round(cycles * gait.period / log.period)) + 1))
    t = log.time[w]
    fig, ax = plt.subplots(figsize=(9, 4.8))
    stance = np.degrees([gait.offset - gait.sweep / 2, gait.offset + gait.sweep / 2])
    ax.axhspan(*stance, color="0.9", lw=0,
               label=f"commanded stance sweep, {stance[0]:.0f} to {stance[1]:.0f} deg")
    for colour, leg in enumerate(CLOCK_LEGS):
        tripod = "1-3-5" if TRIPOD_A[leg - 1] else "4-6-2"
        ax.plot(t, _wrapped_deg(log.hip_angle[w, leg - 1]), color=f"C{colour}", lw=1.2,
                label=f"leg {leg} (tripod {tripod}), measured")
        if clock_start is not None:
            phase0 = 1.0 if TRIPOD_A[leg - 1] else 0.5     # rhex.control.tripod: tripod 1-3-5 starts straight up
            desired = gait.angle(phase0 + (t - clock_start) / gait.period)
            ax.plot(t, _wrapped_deg(desired), color=f"C{colour}", ls="--", lw=1,
                    label=f"tripod {tripod}, desired (Buehler clock)")
    ax.set_ylim(-180, 180)
    ax.set_yticks(range(-180, 181, 60))
    ax.set_xlabel("time (s)")
    ax.set_ylabel("hip angle (deg, 0 = down, + = toe behind)")
    ax.set_title(f"Fig. 3 (redrawn): leg angles against time, tripod walk (period {gait.period:g} s, duty "
                 f"{gait.duty:g}); ours", fontsize="medium")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3, fontsize="small", frameon=False)
    save_figure(fig, path)


def _wrapped_deg(angle: np.ndarray) -> np.ndarray:
    """``angle`` (rad) in degrees wrapped to [-180, 180), with a gap where it wraps so no line crosses the plot."""
    deg = np.degrees((np.asarray(angle, dtype=float) + np.pi) % (2 * np.pi) - np.pi)
    deg[1:][np.abs(np.diff(deg)) > 180] = np.nan
    return deg


def speed_map(result: WalkSweep, path: Path) -> None:
    """PNG of the sweep (§1.4): measured speed over the (sweep, period) grid; grey = beyond the rated hip speed,
    'S' = statically stable, red box = the fastest statically stable walk."""
    plt = pyplot()
    rows = result.walks
    periods = sorted({r["period_s"] for r in rows})
    sweeps = sorted({r["sweep_deg"] for r in rows})
    speed = np.full((len(periods), len(sweeps)), np.nan)
    fig, ax = plt.subplots(figsize=(max(7.0, 1.1 * len(sweeps) + 3), max(4.0, 0.55 * len(periods) + 2.5)))
    for r in rows:
        i, j = periods.index(r["period_s"]), sweeps.index(r["sweep_deg"])
        if r["feasible"]:
            speed[i, j] = r["speed_mps"]
            ax.text(j, i, f"{r['speed_mps']:.2f}" + ("\nS" if r["statically_stable"] else ""), ha="center",
                    va="center", color="white", fontsize="small", fontweight="bold")
    cmap = plt.get_cmap("viridis").with_extremes(bad="0.8")
    image = ax.imshow(speed, origin="lower", cmap=cmap, aspect="auto")
    best = result.fastest_statically_stable
    if best is not None:
        i, j = periods.index(best["period_s"]), sweeps.index(best["sweep_deg"])
        ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, edgecolor="red", linewidth=3))
    ax.set_xticks(range(len(sweeps)), [f"{s:g}" for s in sweeps])
    ax.set_yticks(range(len(periods)), [f"{p:g}" for p in periods])
    ax.set_xlabel("stance sweep (deg)")
    ax.set_ylabel("clock period (s)")
    settings = result.settings
    ax.set_title(f"Tripod walk speed, duty {settings.duty:g}, offset {math.degrees(settings.offset):g} deg\n"
                 "S: statically stable; red box: fastest of those; grey: beyond the rated hip speed", fontsize="medium")
    fig.colorbar(image, ax=ax, label="forward speed (m/s)")
    save_figure(fig, path)
