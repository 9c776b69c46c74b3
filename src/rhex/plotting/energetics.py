"""Fig. 44 redrawn: specific resistance against speed, walking and pronking (PNG)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

from rhex.plotting import pyplot, save_figure

if TYPE_CHECKING:
    from rhex.experiments.energetics import Energetics


def energetics_figure(result: Energetics, path: Path, *, thesis_pronk_epsilon: float) -> None:
    """Fig. 44: specific resistance against speed, walking and pronking, with the thesis's pronking ε dashed."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 5))
    for gait, marker in (("walk", "o"), ("pronk", "s")):
        pts = [r for r in result.points if r["gait"] == gait and math.isfinite(r["specific_resistance"])]
        ok = [r for r in pts if not r["failure"]]
        bad = [r for r in pts if r["failure"]]
        ax.plot([r["speed_mps"] for r in ok], [r["specific_resistance"] for r in ok], marker, label=f"{gait}")
        if bad:
            ax.plot([r["speed_mps"] for r in bad], [r["specific_resistance"] for r in bad], marker, mfc="none",
                    label=f"{gait} (run had a failure)")
    ax.axhline(thesis_pronk_epsilon, ls="--", c="grey", label="thesis pronking, Table 6")
    ax.set_xlabel("speed (m/s)")
    ax.set_ylabel("specific resistance ε = P/(m g v)")
    ax.set_yscale("log")
    ax.set_title(f"Energetics of walking and pronking, 3D model on {result.surface} (cf. Fig. 44)")
    ax.legend(fontsize="small")
    save_figure(fig, path)
