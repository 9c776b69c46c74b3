"""Fig. 34 redrawn: gyro rate error against gyro rate, before and after polynomial compensation (°/s on the plot)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from rhex.estimation.calibration import AxisResiduals
from rhex.estimation.calibration_file import AXIS_NAMES
from rhex.plotting import pyplot, save_figure
from rhex.sensing.gyro import DEG

_POINTS_PER_PANEL = 4000  # every k-th sample, so the file stays small


def plot_calibration_residuals(residuals: Sequence[AxisResiduals], path: Path, *, title: str,
                               swept_rate: float | None = None,
                               error_at_rate: tuple[float, float] | None = None) -> None:
    """PNG at ``path``: one column per axis, the error before (top) and after (bottom) compensation; given, the
    thesis's stage sweep ``swept_rate`` (rad/s, +-) and its uncompensated ``error_at_rate`` (rate, error; rad/s,
    +-) on the top row."""
    plt = pyplot()
    columns = len(residuals)
    figure = plt.figure(figsize=(4.0 * columns, 6.8))
    grid = figure.add_gridspec(3, columns, height_ratios=(1.0, 1.0, 0.16))
    panels = np.empty((2, columns), dtype=object)
    for column, axis_residuals in enumerate(residuals):
        step = max(1, axis_residuals.gyro_rate_rad_s.size // _POINTS_PER_PANEL)
        rate = axis_residuals.gyro_rate_rad_s[::step] / DEG
        for row, (error, label) in enumerate(
            ((axis_residuals.error_before_rad_s, "before"), (axis_residuals.error_after_rad_s, "after compensation"))
        ):
            panel = panels[row, column] = figure.add_subplot(grid[row, column],
                                                             sharex=panels[0, column] if row else None)
            panel.plot(rate, error[::step] / DEG, ".", markersize=1.5, color="tab:red" if row == 0 else "tab:blue",
                       label=f"rate error {label} (ours)")
            error_rms = np.sqrt(np.mean(np.square(error))) / DEG
            panel.set_title(f"{AXIS_NAMES[axis_residuals.axis]} axis, {label}: rms {error_rms:.3g} °/s", fontsize=9)
            panel.grid(True, alpha=0.3)
            if column == 0:
                panel.set_ylabel("rate error (°/s)")
        top = panels[0, column]
        if swept_rate is not None:
            for sign in (1, -1):
                top.axvline(sign * swept_rate / DEG, color="0.4", ls=":", lw=1,
                            label=f"§3.6: stage swept about ±{swept_rate / DEG:g} °/s" if sign > 0 else None)
        if error_at_rate is not None:
            rate_at, error_at = error_at_rate[0] / DEG, error_at_rate[1] / DEG
            top.plot([-rate_at, -rate_at, rate_at, rate_at], [error_at, -error_at, error_at, -error_at], "kD",
                     mfc="none", ms=7, ls="none",
                     label=f"§3.6: > {error_at:g} °/s error at ±{rate_at:g} °/s uncompensated (sign not given)")
        panels[1, column].set_xlabel("gyro rate (°/s)")
    key = figure.add_subplot(grid[2, :])     # the legend's own row, under the data
    key.axis("off")
    handles, labels = panels[0, 0].get_legend_handles_labels()
    more, more_labels = panels[1, 0].get_legend_handles_labels()
    legend = key.legend(handles + more, labels + more_labels, loc="center", ncol=2, fontsize="small", frameon=False)
    for handle in legend.legend_handles[:1] + legend.legend_handles[-1:]:
        handle.set_markersize(6)
    figure.suptitle(title)
    save_figure(figure, path)
