"""Controllers: they see only the robot computer's readings and command PWM duties (never MuJoCo)."""

from rhex.control.interface import N_LEGS, Controller, Sensors
from rhex.control.pd import PDServo
from rhex.control.schedule import RestThenMove, Schedule
from rhex.control.stand import HoldPosture

__all__ = ["N_LEGS", "Controller", "Sensors", "PDServo", "HoldPosture", "RestThenMove", "Schedule"]
