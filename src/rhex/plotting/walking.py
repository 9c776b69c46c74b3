"""The tripod-walk sweep's speed map (PNG)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from rhex.plotting import pyplot, save_figure

if TYPE_CHECKING:
    from rhex.experiments.walking import WalkSweep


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
