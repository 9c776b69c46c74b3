"""The contact (gait) diagram of a run: when each toe is on the ground, and the flights between.

A flight is the robot with no toe on the ground (§4.2: no leg-ground forces act); a pronk's are every leg
off the ground together. Airborne gaps shorter than ``min_gap`` (the gait analysis's 15 ms,
:data:`rhex.experiments.gait.MIN_FLIGHT`) are contact flicker, a toe bouncing or dragging: they are drawn as
stance, for a leg and for the whole robot alike.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rhex.model.kinds import ModelKind
from rhex.plotting import pyplot, save_figure
from rhex.series import merge_gaps

FLIGHT_COLOUR = "#9ecae1"
STANCE_COLOUR = "#2b8c3e"      # the video's toe-on-the-ground green (rhex.viewing.video)


def contact_diagram(time: np.ndarray, contact: np.ndarray, kind: ModelKind, path: Path, *, min_gap: float,
                    start: float | None = None, span: float = 1.0) -> None:
    """Each model leg's stance intervals against time, flights shaded: above, the whole run; below, ``span`` s
    from ``start`` (default: the run's last ``span`` s), where single hops can be told apart.

    ``time`` (n,) s and ``contact`` (n, model legs) bool: the log's rows and its true toe contacts (a run log's
    ``time`` and ``contact()``, or a log file's ``time_s`` and ``<leg>_contact`` columns); ``kind`` names the
    legs (a sagittal model leg stands for a left/right pair)."""
    plt = pyplot()
    time, contact = np.asarray(time, dtype=float), np.asarray(contact, dtype=bool)
    step = float(np.median(np.diff(time))) if len(time) > 1 else 0.001
    end = float(time[-1]) + step
    first = max(float(time[0]), end - span) if start is None else max(float(time[0]), min(start, end - span))
    window = (first, min(end, first + span))
    labels = [_label(kind, j) for j in range(kind.n_legs)]
    stances = [_runs(time, contact[:, j], step, min_gap) for j in range(kind.n_legs)]
    down = _runs(time, contact.any(axis=1), step, min_gap)
    flights = [(b, a2) for (_, b), (a2, _) in zip(down, down[1:])]

    fig, (whole, zoom) = plt.subplots(2, 1, figsize=(9, 2.2 + 0.55 * kind.n_legs),
                                      gridspec_kw={"height_ratios": (1, 2)})
    for ax, (lo, hi) in ((whole, (float(time[0]), end)), (zoom, window)):
        for a, b in flights:
            if b > lo and a < hi:
                ax.axvspan(a, b, color=FLIGHT_COLOUR, lw=0)
        for row, runs in enumerate(stances):
            ax.broken_barh([(a, b - a) for a, b in runs if b > lo and a < hi], (row - 0.35, 0.7),
                           color=STANCE_COLOUR, lw=0)
        ax.set_xlim(lo, hi)
        ax.set_ylim(kind.n_legs - 0.5, -0.5)
        ax.set_yticks(range(kind.n_legs), labels, fontsize="small")
    whole.axvspan(*window, fill=False, ec="k", lw=1)
    in_window = [(a, b) for a, b in flights if a >= window[0] and b <= window[1]]
    together = (f": {len(in_window)} flights, {1000 * np.mean([b - a for a, b in in_window]):.0f} ms on average"
                if in_window else "")
    whole.set_title(f"Contact (gait) diagram, {kind.name} model: the whole run (the window below boxed)",
                    fontsize="medium", loc="left")
    zoom.set_title(f"{window[1] - window[0]:.2g} s from t = {window[0]:.2f} s{together}", fontsize="medium", loc="left")
    zoom.set_xlabel("time (s)")
    handles = [plt.Rectangle((0, 0), 1, 1, color=STANCE_COLOUR), plt.Rectangle((0, 0), 1, 1, color=FLIGHT_COLOUR)]
    zoom.legend(handles, ["stance (toe down)", "flight (no toe down)"], loc="lower right", bbox_to_anchor=(1, 1),
                ncol=2, fontsize="small", frameon=False, borderaxespad=0.2)
    save_figure(fig, path)


def _label(kind: ModelKind, leg: int) -> str:
    """A model leg's name and the thesis's numbers of the legs it stands for (§4.6: 1-3 left, 4-6 right)."""
    legs = [str(i + 1) for i, j in enumerate(kind.motor_to_joint) if j == leg]
    return f"{kind.leg_names[leg].replace('_', ' ')} ({'legs' if len(legs) > 1 else 'leg'} {', '.join(legs)})"


def _runs(time: np.ndarray, down: np.ndarray, step: float, min_gap: float) -> list[tuple[float, float]]:
    """(start, end) times of the runs of True in ``down`` (each row lasting ``step``), gaps under ``min_gap`` s
    closed."""
    return [(float(time[a]), float(time[b - 1]) + step) for a, b in merge_gaps(down, int(round(min_gap / step)))]
