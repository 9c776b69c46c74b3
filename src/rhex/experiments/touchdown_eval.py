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

from rhex.control.pronk import FRONT, STATES
from rhex.experiments.gait import MIN_FLIGHT, Hops, merge_gaps
from rhex.simulation import RunLog

FLIGHT, STANCE_1, LAND = STATES.index("flight"), STATES.index("stance_1"), STATES.index("land")
MISS_WINDOW = 0.1     # s: a touchdown not detected within this is missed (chosen: longer than a stance)
LANDING_LOAD = 0.5     # of the standing spring compression: a contact loading a leg less is a brush (chosen)
GROUPS = {"front": np.flatnonzero(FRONT), "back": np.flatnonzero(~FRONT)}   # motors of legs 1, 2, 4, 5 and 3, 6 (§4.6)


def touchdown_performance(log: RunLog, *, start: float = 1.0) -> dict:
    """Latency (median, 95th percentile), missed and false touchdowns per 100 hops, from ``start`` (s)."""
    k_start = int(round(start / log.period))
    contact = log.contact()
    flicker = int(round(MIN_FLIGHT / log.period))
    loaded = log.qpos[: log.n][:, log.robot.spring_qpos] >= LANDING_LOAD * log.robot.static_compression()
    latencies, false, missed = [], 0, 0
    for motors in GROUPS.values():
        legs = sorted({int(log.robot.motor_to_joint[m]) for m in motors})
        down = np.zeros(log.n, dtype=bool)
        for a, b in merge_gaps(contact[:, legs].any(axis=1), flicker):   # a landing's bounces are one contact
            down[a:b] = loaded[a:b][:, legs].any()
        state = log.leg_state[: log.n, motors[0]]
        entries = np.flatnonzero((state[1:] == FLIGHT) & (state[:-1] != FLIGHT)) + 1
        for k in entries:
            if k < k_start:
                continue
            after = np.flatnonzero(state[k:] != FLIGHT)
            end = k + int(after[0]) if after.size else log.n
            airborne = np.flatnonzero(~down[k:end])
            first_air = k + int(airborne[0]) if airborne.size else end
            touched = np.flatnonzero(down[first_air:end])
            t_contact = first_air + int(touched[0]) if touched.size else None
            detected = end < log.n and state[end] in (STANCE_1, LAND)
            if detected and t_contact is None:
                false += 1
            elif t_contact is not None and (not detected or (end - t_contact) * log.period > MISS_WINDOW):
                missed += 1
            elif detected:
                latencies.append((end - t_contact) * log.period * 1e3)
    n_hops = len(Hops.of(log, start).stance)
    hops = max(n_hops, 1)
    lat = np.array(latencies)
    return {
        "detections": len(latencies),
        "latency_ms": {"median": float(np.median(lat)) if lat.size else float("nan"),
                       "p95": float(np.percentile(lat, 95)) if lat.size else float("nan")},
        "missed_per_100_hops": 100.0 * missed / hops,
        "false_per_100_hops": 100.0 * false / hops,
        "hops": n_hops,
    }
