"""The SLIP model's predictions for the robot's parameters (§4.1-4.2, Eq. 20-23).

The spring-loaded inverted pendulum of §4.1 with the robot's total mass on its six legs' springs in
parallel: stance time (Eq. 20), the touchdown angle of a symmetric stance at a forward speed (Eq. 21), the
top speed at the largest usable touchdown angle (Eq. 22) and the flight time from an apex height (Eq. 23).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rhex.errors import InputError
from rhex.experiments.contract import Experiment, Progress, Result, level_floor_only, register
from rhex.model import slip
from rhex.params import RobotParams
from rhex.settings import Namer, Settings, setting


@dataclass(frozen=True)
class SlipSettings(Settings):
    """The operating point the predictions are for."""

    speed: float = setting(1.0, "m/s", "forward speed for Eq. 21", low=0.0, low_open=False, high=10.0, metavar="M/S")
    max_touchdown_angle: float = setting(math.radians(25.0), "rad", "largest usable touchdown angle for Eq. 22 "
                                         "(§4.1)", edge="deg", high=math.radians(90.0), high_open=True)
    apex_height: float = setting(0.012, "m", "flight apex height above touchdown for Eq. 23", edge="cm", low=0.0,
                                 low_open=False, high=1.0)

    def check_robot(self, params: RobotParams, name: Namer) -> None:
        level_floor_only(params, "the SLIP's predictions are for a level floor")


@dataclass
class SlipResult(Result):
    """Eq. 20-23 for one robot (SI)."""

    mass: float                # kg, the robot's total
    total_stiffness: float     # N/m, the six legs' in parallel
    leg_stiffness: float       # N/m, one leg
    leg_length: float          # m
    stance_time: float         # s, Eq. 20
    speed: float               # m/s
    touchdown_angle: float     # rad, Eq. 21
    max_touchdown_angle: float  # rad
    top_speed: float           # m/s, Eq. 22
    apex_height: float         # m
    flight_time: float         # s, Eq. 23

    columns = ("quantity", "value", "unit")

    @property
    def title(self) -> str:
        return f"SLIP model (m = {self.mass:.3f} kg, k = 6 x {self.leg_stiffness:g} N/m)"

    def to_json(self) -> dict:
        touchdown = math.degrees(self.touchdown_angle)
        return {
            "mass_kg": self.mass, "total_stiffness_n_per_m": self.total_stiffness, "leg_length_m": self.leg_length,
            "stance_time_ms": self.stance_time * 1e3,
            "speed_mps": self.speed, "touchdown_angle_deg": touchdown, "stance_sweep_deg": 2 * touchdown,
            "max_touchdown_angle_deg": math.degrees(self.max_touchdown_angle), "top_speed_mps": self.top_speed,
            "apex_height_m": self.apex_height, "flight_time_ms": self.flight_time * 1e3,
        }

    def rows(self) -> list[dict]:
        return [
            {"quantity": "stance time, Eq. 20", "value": self.stance_time * 1e3, "unit": "ms"},
            {"quantity": f"touchdown angle at {self.speed:g} m/s, Eq. 21",
             "value": math.degrees(self.touchdown_angle), "unit": "deg"},
            {"quantity": f"top speed at {math.degrees(self.max_touchdown_angle):g} deg, Eq. 22",
             "value": self.top_speed, "unit": "m/s"},
            {"quantity": f"flight time from {self.apex_height * 100:g} cm apex, Eq. 23",
             "value": self.flight_time * 1e3, "unit": "ms"},
        ]


def slip_predictions(params: RobotParams, settings: SlipSettings = SlipSettings(), *, seed: int = 0,
                     progress: Progress | None = None) -> SlipResult:
    """Eq. 20-23 for ``params`` at the settings' speed, touchdown angle and apex height."""
    k_total = params.total_stiffness
    stance = slip.stance_time(params.total_mass, k_total)
    try:
        touchdown = slip.touchdown_angle(settings.speed, stance, params.leg.length)
    except ValueError as exc:
        raise InputError(f"speed = {settings.speed:g} m/s: {exc}") from None
    return SlipResult(
        mass=params.total_mass, total_stiffness=k_total, leg_stiffness=params.leg.stiffness, leg_length=params.leg.length, stance_time=stance,
        speed=settings.speed, touchdown_angle=touchdown, max_touchdown_angle=settings.max_touchdown_angle,
        top_speed=slip.top_speed(settings.max_touchdown_angle, stance, params.leg.length),
        apex_height=settings.apex_height, flight_time=slip.flight_time(settings.apex_height, params.sim.gravity))


EXPERIMENT = register(Experiment(
    name="slip",
    description="Predictions of the spring-loaded inverted pendulum model of §4.1-4.2 for the robot's parameters: "
                "stance time (Eq. 20), touchdown angle for a symmetric stance (Eq. 21), top speed for the largest "
                "usable touchdown angle (Eq. 22) and flight time (Eq. 23).",
    settings=SlipSettings, run=slip_predictions, seed=False, out=""))
