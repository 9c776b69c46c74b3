"""How well the current-based touchdown detection (§4.5, Fig. 36) works, against the simulator's true contact.

The pronking controller's leg groups leave ``flight`` for ``stance_1`` when a
detector fires; the log records each leg's controller state. For every
flight of a group, the true touchdown is the start of the first contact of
any of its legs, after the flight began, that loads a leg: its spring
compresses by at least half the standing compression. A lighter contact is a
toe brushing the floor as its leg retracts (the back legs drag or nearly
drag, §4.6; measured 0.6-2 mm against ~24 mm in a landing), which the
detector is blanked for. Then:

* a detection with a true touchdown before it has a *latency* (ms);
* a detection with no toe on the floor yet is a *false touchdown*;
* a true touchdown not detected within ``MISS_WINDOW`` is a *missed touchdown*.

Counts are per 100 hops of the whole robot.
"""

from __future__ import annotations

import numpy as np

from rhex.control.legs import FRONT_FOUR
from rhex.control.pronk import STATES
from rhex.experiments.gait import MIN_FLIGHT, Hops
from rhex.series import merge_gaps
from rhex.simulation import RunLog

FLIGHT, STANCE_1, LAND = STATES.index("flight"), STATES.index("stance_1"), STATES.index("land")
MISS_WINDOW = 0.1     # s: a touchdown not detected within this is missed (chosen: longer than a stance)
LANDING_LOAD = 0.5     # of the standing spring compression: a contact loading a leg less is a brush (chosen)
GROUPS = {"front": np.flatnonzero(FRONT_FOUR), "back": np.flatnonzero(~FRONT_FOUR)}   # motors of legs 1, 2, 4, 5 and 3, 6 (§4.6)


def _outcomes(log: RunLog) -> list[tuple[int, str, int | None, float | None]]:
    """Every leg group's flight, in each group's time order: (row the flight began, outcome, row of the true
    touchdown or None, latency in ms or None), the outcome ``"detected"``, ``"false"``, ``"missed"`` or ``""`` (a
    flight without touchdown or detection, e.g. at the log's end)."""
    contact = log.contact()
    flicker = int(round(MIN_FLIGHT / log.period))
    loaded = log.spring_compression >= LANDING_LOAD * log.robot.static_compression()
    out: list[tuple[int, str, int | None, float | None]] = []
    for motors in GROUPS.values():
        legs = sorted({int(log.robot.motor_to_joint[m]) for m in motors})
        down = np.zeros(log.n, dtype=bool)
        for a, b in merge_gaps(contact[:, legs].any(axis=1), flicker):   # a landing's bounces are one contact
            down[a:b] = loaded[a:b][:, legs].any()
        state = log.leg_state[: log.n, motors[0]]
        entries = np.flatnonzero((state[1:] == FLIGHT) & (state[:-1] != FLIGHT)) + 1
        for k in entries:
            after = np.flatnonzero(state[k:] != FLIGHT)
            end = k + int(after[0]) if after.size else log.n
            airborne = np.flatnonzero(~down[k:end])
            first_air = k + int(airborne[0]) if airborne.size else end
            touched = np.flatnonzero(down[first_air:end])
            t_contact = first_air + int(touched[0]) if touched.size else None
            detected = end < log.n and state[end] in (STANCE_1, LAND)
            if detected and t_contact is None:
                out.append((int(k), "false", None, None))
            elif t_contact is not None and (not detected or (end - t_contact) * log.period > MISS_WINDOW):
                out.append((int(k), "missed", t_contact, None))
            elif detected:
                out.append((int(k), "detected", t_contact, (end - t_contact) * log.period * 1e3))
            else:
                out.append((int(k), "", None, None))
    return out


def missed_touchdowns(log: RunLog, *, start: float = 0.0, end: float | None = None) -> list[int]:
    """Log rows of the true touchdowns missed in the flights that began from ``start`` to before ``end`` (s), in
    time order."""
    k0, k1 = int(round(start / log.period)), log.n if end is None else int(round(end / log.period))
    return sorted(t for k, what, t, _ in _outcomes(log) if what == "missed" and k0 <= k < k1)


def touchdown_performance(log: RunLog, *, start: float = 1.0, end: float | None = None) -> dict:
    """Latency (median, 95th percentile), missed and false touchdowns per 100 hops, in the flights that began from
    ``start`` to before ``end`` (s; default: the end). None (JSON null) where there is nothing to count: latencies
    without detections, rates without hops."""
    k0, k1 = int(round(start / log.period)), log.n if end is None else int(round(end / log.period))
    found = [(what, latency) for k, what, _, latency in _outcomes(log) if k0 <= k < k1]
    lat = np.array([latency for what, latency in found if what == "detected"])
    n_hops = len([h for h in Hops.of(log, start).stance if h[0] < k1])

    def per_100_hops(what: str) -> float | None:
        return 100.0 * sum(w == what for w, _ in found) / n_hops if n_hops else None

    return {
        "detections": int(lat.size),
        "latency_ms": {"median": float(np.median(lat)) if lat.size else None,
                       "p95": float(np.percentile(lat, 95)) if lat.size else None},
        "missed_per_100_hops": per_100_hops("missed"),
        "false_per_100_hops": per_100_hops("false"),
        "hops": n_hops,
    }
