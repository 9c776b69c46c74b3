"""Touchdown detection from estimated motor current (§4.5, Fig. 36), one machine per leg.

The premise (§4.5): a leg servoed in the air needs far less torque than one
the ground pushes on. After liftoff the detector is *blanked* (the
retraction itself draws large currents); it then waits until the current has
*settled* below a low threshold for a while, and only then is it *armed*: a
current above the high threshold for a few consecutive samples is a
touchdown. The hysteresis and the settling requirement keep it from
triggering on the retraction transient.

    BLANKED --(blanking time over)--> SETTLING --(|I| < low for settle time)--> ARMED
    ARMED --(|I| > high for n samples)--> TOUCHDOWN;   any --(liftoff)--> BLANKED

Each period, per leg: the timer advances; a blanked leg whose blanking time
is over starts settling (timer reset); a settling leg's timer is reset while
|I| >= low, and it is armed once the timer reaches the settle time; an armed
leg counts consecutive samples with |I| > high (any other sample, or any
other state, resets the count) and fires when the count reaches n.

The detectors start armed: a robot released in the air with its legs at the
touchdown angle (a drop, Table 8) has no retraction transient to wait for.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from rhex.errors import InputError

BLANKED, SETTLING, ARMED, TOUCHDOWN = range(4)


@dataclass(frozen=True)
class TouchdownSettings:
    high_current: float = 2.0     # A, touchdown threshold (chosen: ~4x the settled flight current)
    low_current: float = 1.0      # A, settled below this (chosen)
    blanking_time: float = 0.03   # s after liftoff during which the current is ignored (chosen)
    settle_time: float = 0.005    # s below the low threshold before arming (chosen)
    samples: int = 2              # consecutive samples above the high threshold (chosen)

    def __post_init__(self) -> None:
        ok = (math.isfinite(self.high_current) and math.isfinite(self.low_current)
              and 0.0 < self.low_current < self.high_current
              and math.isfinite(self.blanking_time) and self.blanking_time >= 0.0
              and math.isfinite(self.settle_time) and self.settle_time >= 0.0
              and isinstance(self.samples, int) and self.samples >= 1)
        if not ok:
            raise InputError(f"touchdown settings {self} are out of range; allowed: 0 < low_current < high_current (A), "
                             "blanking_time and settle_time >= 0 s, samples a whole number >= 1")


class TouchdownDetector:
    """Six detectors in one compiled loop over the legs. Feed it estimated currents every control period."""

    def __init__(self, settings: TouchdownSettings, period: float, n_legs: int = 6):
        self.s = settings
        self.period = period
        self.state = np.full(n_legs, ARMED)
        self.timer = np.zeros(n_legs)
        self.count = np.zeros(n_legs, dtype=np.int64)
        self.fired = np.zeros(n_legs, dtype=bool)

    def liftoff(self, legs: np.ndarray) -> None:
        """The controller lifted these legs (bool mask): blank their detectors."""
        self.state[legs] = BLANKED
        self.timer[legs] = 0.0
        self.count[legs] = 0

    def update(self, current: np.ndarray) -> np.ndarray:
        """Advance one period with the estimated currents (A); returns the bool mask of new touchdowns.

        The mask returned is updated in place by the next call."""
        if current.shape != self.state.shape:
            raise ValueError(f"expected {self.state.size} currents, got an array of shape {current.shape}")
        s = self.s
        _update(current, self.period, s.blanking_time, s.low_current, s.settle_time, s.high_current, s.samples,
                self.state, self.timer, self.count, self.fired)
        return self.fired


@njit(cache=True)
def _update(current, period, blanking_time, low_current, settle_time, high_current, samples,
            state, timer, count, fired):  # pragma: no cover - compiled
    for i in range(state.size):
        magnitude = abs(current[i])
        timer[i] += period
        if state[i] == BLANKED and timer[i] >= blanking_time:
            state[i] = SETTLING
            timer[i] = 0.0
        if state[i] == SETTLING:
            if magnitude >= low_current:
                timer[i] = 0.0
            if timer[i] >= settle_time:
                state[i] = ARMED
        if state[i] == ARMED and magnitude > high_current:
            count[i] += 1
        else:
            count[i] = 0
        fired[i] = state[i] == ARMED and count[i] >= samples
        if fired[i]:
            state[i] = TOUCHDOWN
