"""§3.7's attitude error growth, per gyro and estimator, beside Table 5 (PNG, degrees)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from rhex.plotting import pyplot, save_figure
from rhex.sensing.gyro import DEG

TABLE5_MARKERS = {"short": "o", "long": "s"}   # Table 5's one-minute and ten-minute trials


def plot_error_growth(curves: dict, path: Path, *, variants: Sequence[str], axis_names: Sequence[str],
                      spec_deg: float, envelope_s: float, table5: dict, length: str = "long", title: str = "") -> None:
    """Each ``envelope_s`` block's largest |pitch| and |yaw| error in the first trial of ``length``, one line per
    estimator of ``variants``, one column per gyro, a dashed line at ``spec_deg`` (§3.7's target) and Table 5's
    RMS final errors at their trials' ends (``table5``: per trial length, ``duration_s`` and ``<axis>_rms_deg``)
    (PNG, degrees); ``axis_names`` names the curves' columns."""
    plt = pyplot()
    slugs = [s for s in curves if length in curves[s]]
    columns = max(1, len(slugs))
    fig = plt.figure(figsize=(4.0 * columns, 7.0))
    grid = fig.add_gridspec(3, columns, height_ratios=(1.0, 1.0, 0.22))
    first = fig.add_subplot(grid[0, 0])
    axes = np.array([[first if (row, column) == (0, 0) else fig.add_subplot(grid[row, column], sharex=first)
                      for column in range(columns)] for row in range(2)])
    for column, slug in enumerate(slugs):
        data = curves[slug][length]
        end = float(data["time_s"][-1]) if len(data["time_s"]) else 0.0
        for row, axis in ((0, 1), (1, 2)):
            ax = axes[row, column]
            for variant in variants:
                ax.semilogy(data["time_s"], np.maximum(data[variant][:, axis] / DEG, 1e-4), lw=0.8,
                            label=f"{variant} (ours)")
            ax.axhline(spec_deg, color="k", lw=0.6, ls="--", label=f"§3.7 target: {spec_deg:g}° in one minute")
            for trial, thesis in table5.items():
                if thesis["duration_s"] <= end:
                    ax.plot(thesis["duration_s"], thesis[f"{axis_names[axis]}_rms_deg"], TABLE5_MARKERS.get(trial, "D"),
                            color="k", mfc="none", ms=8, ls="none",
                            label=f"Table 5 (VG941-3D): RMS final error, {thesis['duration_s'] / 60:g} min trials")
            ax.set_ylim(1e-3, 360.0)
            ax.set_title(f"{slug}: largest |{axis_names[axis]} error| each {envelope_s:g} s", fontsize="medium")
            ax.set_xlabel("time (s)")
            ax.set_ylabel("error (deg)")
    key = fig.add_subplot(grid[2, :])     # the legend's own row, under the data
    key.axis("off")
    handles, labels = axes[1, 0].get_legend_handles_labels()
    key.legend(handles, labels, loc="center", ncol=min(columns, 3), fontsize="small", frameon=False)
    fig.suptitle(title or f"cf. Table 5: attitude error growth, first {length} trial")
    save_figure(fig, path, dpi=100)
