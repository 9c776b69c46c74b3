"""§3.7's attitude error growth, per gyro and estimator (PNG, degrees)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from rhex.plotting import pyplot, save_figure
from rhex.sensing.gyro import DEG


def plot_error_growth(curves: dict, path: Path, *, variants: Sequence[str], axis_names: Sequence[str],
                      spec_deg: float, envelope_s: float, length: str = "long", title: str = "") -> None:
    """Each ``envelope_s`` block's largest |pitch| and |yaw| error in the first trial of ``length``, one line per
    estimator of ``variants``, one column per gyro, and a dashed line at ``spec_deg`` (PNG, degrees);
    ``axis_names`` names the curves' columns."""
    plt = pyplot()
    slugs = [s for s in curves if length in curves[s]]
    fig, axes = plt.subplots(2, max(1, len(slugs)), figsize=(4.0 * max(1, len(slugs)), 6.0), sharex=True, squeeze=False)
    for column, slug in enumerate(slugs):
        data = curves[slug][length]
        for row, axis in ((0, 1), (1, 2)):
            ax = axes[row, column]
            for variant in variants:
                ax.semilogy(data["time_s"], np.maximum(data[variant][:, axis] / DEG, 1e-4), lw=0.8, label=variant)
            ax.axhline(spec_deg, color="k", lw=0.6, ls="--")
            ax.set_ylim(1e-3, 360.0)
            ax.set_title(f"{slug}: largest |{axis_names[axis]} error| each {envelope_s:g} s", fontsize="medium")
            ax.set_xlabel("time (s)")
            ax.set_ylabel("error (deg)")
    axes[0, 0].legend(fontsize="small")
    fig.suptitle(title or f"Attitude error growth, first {length} trial (dashed: §3.7's 3°)")
    save_figure(fig, path, dpi=100)
