"""The robustness cases' success rates (PNG)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rhex.plotting import pyplot, save_figure


def success_rates(cases: list[dict], path: Path) -> None:
    """PNG: each case's success rate (%), one bar per controller, the runs per case in the title."""
    plt = pyplot()
    names = list(dict.fromkeys(c["name"] for c in cases))
    controllers = list(dict.fromkeys(c["controller"] for c in cases))
    fig, ax = plt.subplots(figsize=(8.0, 0.35 * len(names) + 1.6))
    width = 0.8 / len(controllers)
    for i, controller in enumerate(controllers):
        rate = {c["name"]: 100.0 * c["successes"] / c["runs"] for c in cases if c["controller"] == controller}
        y = np.arange(len(names)) + (i - (len(controllers) - 1) / 2) * width
        ax.barh(y, [rate.get(n, np.nan) for n in names], height=width, label=controller)
    ax.set_yticks(np.arange(len(names)), names)
    ax.invert_yaxis()
    ax.set_xlim(0, 100)
    ax.set_xlabel("runs that succeeded (%)")
    runs = sorted({c["runs"] for c in cases})
    ax.set_title(f"Robustness: {'/'.join(map(str, runs))} runs per case")
    ax.legend(loc="lower right")
    save_figure(fig, path)
