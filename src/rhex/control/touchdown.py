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

The detectors start armed: a robot released in the air with its legs at the
touchdown angle (a drop, Table 8) has no retraction transient to wait for.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

BLANKED, SETTLING, ARMED, TOUCHDOWN = range(4)
STATE_NAMES = ("blanked", "settling", "armed", "touchdown")


@dataclass(frozen=True)
class TouchdownSettings:
    high_current: float = 2.0     # A, touchdown threshold (chosen: ~4x the settled flight current)
    low_current: float = 1.0      # A, settled below this (chosen)
    blanking_time: float = 0.03   # s after liftoff during which the current is ignored (chosen)
    settle_time: float = 0.005    # s below the low threshold before arming (chosen)
    samples: int = 2              # consecutive samples above the high threshold (chosen)


class TouchdownDetector:
    """Six detectors, vectorised. Feed it estimated currents every control period."""

    def __init__(self, settings: TouchdownSettings, period: float, n_legs: int = 6):
        self.s = settings
        self.period = period
        self.state = np.full(n_legs, ARMED)
        self.timer = np.zeros(n_legs)
        self.count = np.zeros(n_legs, dtype=np.int64)

    def liftoff(self, legs: np.ndarray) -> None:
        """The controller lifted these legs (bool mask): blank their detectors."""
        self.state[legs] = BLANKED
        self.timer[legs] = 0.0
        self.count[legs] = 0

    def update(self, current: np.ndarray) -> np.ndarray:
        """Advance one period with the estimated currents (A); returns the bool mask of new touchdowns."""
        s = self.s
        magnitude = np.abs(current)
        self.timer += self.period
        blanked_done = (self.state == BLANKED) & (self.timer >= s.blanking_time)
        self.state[blanked_done] = SETTLING
        self.timer[blanked_done] = 0.0
        settling = self.state == SETTLING
        self.timer[settling & (magnitude >= s.low_current)] = 0.0
        armed_now = settling & (self.timer >= s.settle_time)
        self.state[armed_now] = ARMED
        armed = self.state == ARMED
        self.count = np.where(armed & (magnitude > s.high_current), self.count + 1, 0)
        fired = armed & (self.count >= s.samples)
        self.state[fired] = TOUCHDOWN
        return fired
