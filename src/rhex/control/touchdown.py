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

:class:`TouchdownSensing` is what a controller uses: Eq. 10's current estimate
(:class:`rhex.estimation.motor_current.MotorCurrentEstimator`, from duty, bus
voltage and encoder speed) fed to the detectors, with each leg's first touchdown.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from rhex.control.interface import Sensors
from rhex.control.legs import per_leg
from rhex.errors import InputError
from rhex.estimation.motor_current import MotorCurrentEstimator
from rhex.params import RobotParams
from rhex.settings import Namer, Settings, setting

BLANKED, SETTLING, ARMED, TOUCHDOWN = range(4)


@dataclass(frozen=True)
class TouchdownSettings(Settings):
    """The current-based touchdown detector's thresholds (§4.5, Fig. 36)."""

    high_current: float = setting(2.0, "A", "touchdown threshold (chosen: ~4x the settled flight current)")
    low_current: float = setting(1.0, "A", "settled below this (chosen)")
    blanking_time: float = setting(0.03, "s", "after liftoff, the current is ignored this long (chosen)",
                                   low=0.0, low_open=False)
    settle_time: float = setting(0.005, "s", "below the low threshold this long before arming (chosen)",
                                 low=0.0, low_open=False)
    samples: int = setting(2, "", "consecutive samples above the high threshold (chosen)", low=1, low_open=False)

    def check(self, name: Namer) -> None:
        if self.low_current >= self.high_current:
            raise InputError(f"{name.of('low_current')} = {name.show('low_current', self.low_current)} must be "
                             f"below {name.of('high_current')} = {name.show('high_current', self.high_current)}")


class TouchdownDetector:
    """A detector per leg in one compiled loop: (n_legs,), or (robots, n_legs). Feed it estimated currents
    every control period."""

    def __init__(self, settings: TouchdownSettings, period: float, n_legs: int = 6, *, robots: int | None = None):
        settings.validate(prefix="touchdown.")
        self.s = settings
        self.period = period
        shape = (n_legs,) if robots is None else (robots, n_legs)
        self.state = np.full(shape, ARMED)
        self.timer = np.zeros(shape)
        self.count = np.zeros(shape, dtype=np.int64)
        self.fired = np.zeros(shape, dtype=bool)
        self._flat = tuple(a.reshape(-1) for a in (self.state, self.timer, self.count, self.fired))   # views

    def liftoff(self, legs: np.ndarray) -> None:
        """The controller lifted these legs (bool mask, broadcast over robots): blank their detectors."""
        np.copyto(self.state, BLANKED, where=legs)
        np.copyto(self.timer, 0.0, where=legs)
        np.copyto(self.count, 0, where=legs)

    def update(self, current: np.ndarray) -> np.ndarray:
        """Advance one period with the estimated currents (A); returns the bool mask of new touchdowns.

        The mask returned is updated in place by the next call."""
        if current.shape != self.state.shape:
            raise ValueError(f"expected currents of shape {self.state.shape}, got an array of shape {current.shape}")
        s = self.s
        advance_detectors(current.reshape(-1), self.period, s.blanking_time, s.low_current,
                s.settle_time, s.high_current, s.samples, *self._flat)
        return self.fired


class TouchdownSensing:
    """Touchdown from the estimated motor current (§4.5): Eq. 10 on the readings, then the detectors.
    ``first`` holds each leg's first detected touchdown (s; NaN until then)."""

    def __init__(self, params: RobotParams, settings: TouchdownSettings, *, robots: int | None = None):
        self.estimator = MotorCurrentEstimator(params)
        self.detector = TouchdownDetector(settings, 1.0 / params.sim.control_rate, robots=robots)
        self.first = per_leg(robots, np.nan)

    def update(self, sensors: Sensors) -> np.ndarray:
        """This period's new touchdowns (bool mask, updated in place by the next call)."""
        current = self.estimator(sensors.duty, sensors.bus_voltage, sensors.leg_speed)
        fired = self.detector.update(current)
        self.first[fired & np.isnan(self.first)] = sensors.time
        return fired

    def liftoff(self, legs: np.ndarray) -> None:
        """Blank the detectors of legs just lifted (their retraction draws large currents)."""
        self.detector.liftoff(legs)


@njit(cache=True, nogil=True)
def advance_detectors(current, period, blanking_time, low_current, settle_time, high_current, samples,
                      state, timer, count, fired):  # pragma: no cover - compiled
    """One period of the detectors (flat arrays, one entry per leg): the module docstring's rules."""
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
