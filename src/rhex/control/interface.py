"""The hardware abstraction between controllers and a robot (simulated or real).

As in RHexLib, a controller sees only what the robot's computer sees: encoder
angle and speed of each hip, the measured bus voltage, its own last duty
commands and, when fitted, the gyro and the accelerometer. It never sees the
plant's true current or the true contact state. Nothing here imports MuJoCo,
so the same controller could drive a real robot through another backend.

Legs and motors are numbered as in the thesis (§4.6): index 0-2 are legs 1-3
(left front, middle, rear), 3-5 are legs 4-6 (right front, middle, rear). Hip
angle is measured from straight down, positive in the direction the legs turn
when walking forwards (toe moving backwards under the hip).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

N_LEGS = 6


@dataclass
class Sensors:
    """One control period's readings. The runner reuses this object: copy what you keep.

    For one robot the per-leg arrays are (6,) and the bus voltage a float; for a batch of R robots
    (a controller with ``robots = R``) they are (R, 6), the bus voltage (R,), the gyro and the accelerometer (R, 3)."""

    time: float = 0.0                                                           # s
    leg_angle: np.ndarray = field(default_factory=lambda: np.zeros(N_LEGS))     # rad, encoder
    leg_speed: np.ndarray = field(default_factory=lambda: np.zeros(N_LEGS))     # rad/s, encoder difference
    bus_voltage: float | np.ndarray = 0.0                                       # V, measured
    duty: np.ndarray = field(default_factory=lambda: np.zeros(N_LEGS))          # last duty commands
    gyro: np.ndarray | None = None                                              # rad/s body rates, if a gyro is fitted
    accelerometer: np.ndarray | None = None                                     # m/s^2 specific force, if one is fitted

    def row(self, i: int) -> "Sensors":
        """Robot ``i``'s readings of a batch's, as one robot's (views of its rows)."""
        return Sensors(self.time, self.leg_angle[i], self.leg_speed[i], float(self.bus_voltage[i]), self.duty[i],
                       None if self.gyro is None else self.gyro[i],
                       None if self.accelerometer is None else self.accelerometer[i])


class Controller:
    """Base class: time and sensor readings in, six duty commands in [-1, 1] out.

    ``leg_state`` holds an integer state per leg for logging (e.g. the
    pronking state machine's state, for the shading of Fig. 40); its names are
    in ``state_names``. ``robots`` is None for a controller of one robot, or R for one that drives R
    robots at once (its readings and duties then have a leading robot axis, :class:`Sensors`).
    """

    name = "controller"
    state_names: tuple[str, ...] = ("run",)
    CARRIED: tuple[str, ...] = ()     # the state it carries from stride to stride (its stride map's, a kick's)

    def __init__(self, robots: int | None = None) -> None:
        self.robots = robots
        self.leg_state = np.zeros((N_LEGS,) if robots is None else (robots, N_LEGS), dtype=np.int64)

    def reads(self) -> dict[str, str]:
        """The optional sensors it reads ("gyro", "accelerometer": the readings of :class:`Sensors` a robot may
        lack), which its runs must fit, each with the preset it is made for (e.g. the gyro its calibration is of);
        every controller reads the encoders, the bus voltage and its own duties."""
        return {}

    @classmethod
    def stack(cls, controllers: "Sequence[Controller]") -> "Controller":
        """One controller driving the robots of ``controllers`` (one robot each), in their order. This one
        runs them side by side (:class:`PerRobot`); a vectorised controller returns one controller over all the
        robots (:class:`rhex.control.rows.RowController`)."""
        return PerRobot(controllers)

    def reset(self, sensors: Sensors) -> None:
        """Called once before the first step with the first readings."""

    def finish(self, robots: np.ndarray) -> None:
        """The runs of the robots numbered ``robots`` (of this controller's) ended: they are not driven again."""

    def carried(self) -> np.ndarray:
        """(len(CARRIED),) this one robot's carried state now, in ``CARRIED``'s order (SI)."""
        return np.zeros(0)

    def kick(self, robot: int, changes: Sequence[tuple[str, float]]) -> None:
        """Add ``changes`` (a ``CARRIED`` name, an amount in SI) to robot ``robot``'s carried state; ValueError,
        changing nothing, for a name it does not carry."""
        unknown = [name for name, _ in changes if name not in self.CARRIED]
        if unknown:
            raise ValueError(f"a kick of {unknown[0]!r}: the {self.name} controller carries no such state; allowed: "
                             f"{', '.join(self.CARRIED) or 'none'}")

    def step(self, sensors: Sensors) -> np.ndarray:
        """Return the duty commands (6,) for the coming control period."""
        raise NotImplementedError


class PerRobot(Controller):
    """Controllers of one robot each, driving a batch side by side: each gets its robot's readings
    (:meth:`Sensors.row`) and fills its robot's duties."""

    def __init__(self, controllers: Sequence[Controller]):
        super().__init__(len(controllers))
        self.controllers = list(controllers)
        if any(c.robots is not None for c in self.controllers):
            raise ValueError("PerRobot runs controllers of one robot each")
        first = self.controllers[0]
        self.name, self.state_names = first.name, first.state_names
        self.duty = np.zeros((len(self.controllers), N_LEGS))
        self.driving = list(enumerate(self.controllers))

    def reads(self) -> dict[str, str]:
        """What any of its controllers reads; ValueError where two read different presets of one sensor."""
        reads: dict[str, str] = {}
        for c in self.controllers:
            for sensor, preset in c.reads().items():
                if reads.setdefault(sensor, preset) != preset:
                    raise ValueError(f"a batch's controllers read different {sensor}s: {reads[sensor]} and {preset}")
        return reads

    def reset(self, sensors: Sensors) -> None:
        for i, c in self.driving:
            c.reset(sensors.row(i))

    def kick(self, robot: int, changes: Sequence[tuple[str, float]]) -> None:
        self.controllers[robot].kick(0, changes)

    def finish(self, robots: np.ndarray) -> None:
        ended = set(robots.tolist())
        self.driving = [(i, c) for i, c in self.driving if i not in ended]

    def step(self, sensors: Sensors) -> np.ndarray:
        for i, c in self.driving:
            self.duty[i] = c.step(sensors.row(i))
            self.leg_state[i] = c.leg_state
        return self.duty
