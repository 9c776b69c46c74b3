"""When a controller moves: start on command, stop on request (RHexLib's WalkMachine start/stop), and
resting first (the attitude trials' rest before motion, §3.3, §3.7).

A :class:`Schedule` reads the controller's own clock (s since its run began).
:class:`RestThenMove` holds every hip straight down for a rest, then runs a
controller whose clock starts at zero after it, so that controller's schedule
counts from the end of the rest.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from rhex.control.interface import Controller, Sensors
from rhex.control.stand import HoldPosture


START_TIME = 0.2     # s: a controller's default start, after standing that long on its first posture (chosen)


@dataclass(frozen=True)
class Schedule:
    """Start at ``start_time`` (s); from ``stop_time`` (s, None: never) a stop is requested."""

    start_time: float = START_TIME
    stop_time: float | None = None

    def started(self, time: float) -> bool:
        return time >= self.start_time

    def stopping(self, time: float) -> bool:
        """A stop was requested and its time has come."""
        return self.stop_time is not None and time >= self.stop_time

    def moving(self, time: float) -> bool:
        """Started and no stop due: a standing controller should start now."""
        return self.started(time) and not self.stopping(time)


class RestThenMove(Controller):
    """Hold every hip straight down (:class:`HoldPosture`) for ``rest_s``, then run ``inner`` with its clock
    starting at zero (its ``reset`` is called then); the log shows ``inner``'s name and states."""

    def __init__(self, inner: Controller, rest_s: float):
        super().__init__()
        self.inner = inner
        self.rest_s = rest_s
        self.hold = HoldPosture()
        self.name = inner.name
        self.state_names = inner.state_names
        self.moving = False

    def reads(self) -> dict[str, str]:
        return self.inner.reads()

    def step(self, sensors: Sensors) -> np.ndarray:
        if sensors.time < self.rest_s - 1e-9:          # the tolerance: control times are k * period
            return self.hold.step(sensors)
        shifted = dataclasses.replace(sensors, time=sensors.time - self.rest_s)
        if not self.moving:
            self.inner.reset(shifted)
            self.moving = True
        duty = self.inner.step(shifted)
        self.leg_state[:] = self.inner.leg_state
        return duty
