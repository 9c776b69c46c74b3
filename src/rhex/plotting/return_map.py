"""The return map's restitution against leg damping (PNG)."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from rhex.plotting import pyplot, save_figure

if TYPE_CHECKING:
    from rhex.experiments.return_map import ReturnMap

# the marker of each outcome of rhex.experiments.return_map.OUTCOMES but liftoff (keyed by its name), in that order
NO_LIFTOFF_MARKERS = {"falls back": "v", "skids to a stop": ">", "leaves moving down": "x", "body hits the floor": "X"}


def restitution_figure(result: ReturnMap, path: Path, *, liftoff: str = "liftoff",
                       outcomes: Iterable[str] = tuple(NO_LIFTOFF_MARKERS)) -> None:
    """Vertical restitution against leg damping, per forward speed and spring tilt, with the passive radial
    spring-mass rebound; a sustained pronk needs 1. A stance that does not lift off has no restitution: it is
    marked in a strip below the plot ("no liftoff"), at its damping, in its series' colour and on its series'
    own row, with its outcome's marker (legend, in the order of ``outcomes``; ``liftoff`` names the outcome that
    lifts off)."""
    plt = pyplot()
    rows = result.stances
    if any(r["outcome"] != liftoff for r in rows):
        fig, (ax, strip) = plt.subplots(2, 1, figsize=(6, 5), sharex=True, gridspec_kw={"height_ratios": [4, 1]})
    else:
        fig, ax = plt.subplots(figsize=(6, 4))
        strip = None
    missed = set()
    series = 0
    for v in result.forward_speeds:
        for tilt in result.compliance_angles_deg:
            mine = sorted((r for r in rows if r["forward_speed_mps"] == v and r["compliance_angle_deg"] == tilt),
                          key=lambda r: r["damping_nspm"])
            line, = ax.plot([r["damping_nspm"] for r in mine],
                            [np.nan if r["restitution"] is None else r["restitution"] for r in mine],
                            "o-", label=f"pronking controller, {v:g} m/s, spring tilt {tilt:.0f} deg")
            for r in mine:
                if r["outcome"] != liftoff:
                    strip.plot(r["damping_nspm"], series, NO_LIFTOFF_MARKERS.get(r["outcome"], "s"),
                               color=line.get_color(), ms=7, ls="none")
                    missed.add(r["outcome"])
            series += 1
    for outcome in (o for o in outcomes if o in missed):
        ax.plot([], [], NO_LIFTOFF_MARKERS.get(outcome, "s"), color="k", ls="none",
                label=f"{outcome}: no liftoff, no restitution")
    first = result.forward_speeds[0], result.compliance_angles_deg[0]
    passive = sorted((r for r in rows if (r["forward_speed_mps"], r["compliance_angle_deg"]) == first),
                     key=lambda r: r["damping_nspm"])
    ax.plot([r["damping_nspm"] for r in passive], [r["passive_restitution"] for r in passive], "k--",
            label="passive radial spring-mass legs")
    ax.axhline(1.0, color="grey", lw=0.8)
    if strip is not None:
        strip.set_ylim(-0.7, series - 0.3)
        strip.set_yticks([])
        strip.set_ylabel("no liftoff", fontsize=8)
    (ax if strip is None else strip).set_xlabel("leg damping per leg (N s/m)")
    ax.set_ylabel("vertical restitution (1)")
    ax.legend(fontsize=8)
    save_figure(fig, path)
