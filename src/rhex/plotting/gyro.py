"""Fig. 34 redrawn: gyro rate error against gyro rate, before and after polynomial compensation (°/s on the plot)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from rhex import files
from rhex.estimation.calibration import AxisResiduals
from rhex.estimation.calibration_file import AXIS_NAMES
from rhex.plotting import pyplot
from rhex.sensing.gyro import DEG

_POINTS_PER_PANEL = 4000  # every k-th sample, so the file stays small


def plot_calibration_residuals(residuals: Sequence[AxisResiduals], path: Path, *, title: str) -> None:
    """PNG at ``path``: one column per axis, the error before (top) and after (bottom) compensation."""
    plt = pyplot()
    figure, panels = plt.subplots(2, len(residuals), figsize=(4.0 * len(residuals), 6.0), sharex="col", squeeze=False)
    for column, axis_residuals in enumerate(residuals):
        step = max(1, axis_residuals.gyro_rate_rad_s.size // _POINTS_PER_PANEL)
        rate = axis_residuals.gyro_rate_rad_s[::step] / DEG
        for row, (error, label) in enumerate(
            ((axis_residuals.error_before_rad_s, "before"), (axis_residuals.error_after_rad_s, "after compensation"))
        ):
            panel = panels[row, column]
            panel.plot(rate, error[::step] / DEG, ".", markersize=1.5, color="tab:red" if row == 0 else "tab:blue")
            error_rms = np.sqrt(np.mean(np.square(error))) / DEG
            panel.set_title(f"{AXIS_NAMES[axis_residuals.axis]} axis, {label}: rms {error_rms:.3g} °/s", fontsize=9)
            panel.grid(True, alpha=0.3)
            if column == 0:
                panel.set_ylabel("rate error (°/s)")
        panels[1, column].set_xlabel("gyro rate (°/s)")
    try:
        figure.suptitle(title)
        figure.tight_layout()
        path.parent.mkdir(parents=True, exist_ok=True)
        with files.atomic_open(path, "wb") as f:    # atomically: a failed write leaves no file under path
            figure.savefig(f, dpi=110, format="png")
    finally:
        plt.close(figure)
