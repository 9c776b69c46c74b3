"""Fig. 44 redrawn: specific resistance against speed, walking and pronking (PNG)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

from rhex.plotting import pyplot, save_figure

if TYPE_CHECKING:
    from rhex.experiments.energetics import Energetics


def energetics_figure(result: Energetics, path: Path, *, thesis_pronk: tuple[float, float],
                      thesis_pronk_ranges: tuple[tuple[float, float], tuple[float, float]],
                      thesis_epsilon_bound: float, thesis_walk_speed: float) -> None:
    """Fig. 44: specific resistance against speed, walking and pronking, beside the thesis's pronk
    (``thesis_pronk``: Table 6's mean speed m/s and ε; ``thesis_pronk_ranges``: the span of its trials' speeds
    and ε), the ε below which §4.8 puts the pronk and §1.4's walking-speed limit (m/s)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 6))
    for colour, (gait, marker) in enumerate((("walk", "o"), ("pronk", "s"))):
        pts = [r for r in result.points if r["gait"] == gait and math.isfinite(r["specific_resistance"])]
        for failed, fill, what in ((False, None, ""), (True, "none", ", run had a failure")):
            mine = [r for r in pts if bool(r["failure"]) == failed]
            if mine:
                ax.plot([r["speed_mps"] for r in mine], [r["specific_resistance"] for r in mine], marker,
                        color=f"C{colour}", mfc=fill, label=f"{gait} (ours{what})")
    (v_low, v_high), (e_low, e_high) = thesis_pronk_ranges
    speed, epsilon = thesis_pronk
    ax.errorbar([speed], [epsilon], xerr=[[speed - v_low], [v_high - speed]],
                yerr=[[epsilon - e_low], [e_high - epsilon]], fmt="*", color="k", ms=11, capsize=3,
                label=f"Table 6 pronk: mean {speed:g} m/s, ε {epsilon:g} (bars: its trials' span)")
    ax.axhline(thesis_epsilon_bound, ls="--", c="grey", lw=1,
               label=f"§4.8: the pronk is below ε = {thesis_epsilon_bound:g}")
    ax.axvline(thesis_walk_speed, ls=":", c="grey", lw=1,
               label=f"§1.4: statically stable walk up to ~{thesis_walk_speed:g} m/s")
    ax.set_xlabel("speed (m/s)")
    ax.set_ylabel("specific resistance ε = P/(m g v)")
    ax.set_yscale("log")
    ax.yaxis.set_major_formatter("{x:g}")
    ax.yaxis.set_minor_formatter("{x:g}")
    ax.set_title(f"Fig. 44 (redrawn): energetics of walking and pronking; ours: 3D model on {result.surface}",
                 fontsize="medium")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, fontsize="small", frameon=False)
    save_figure(fig, path)
