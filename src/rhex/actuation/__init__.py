"""Hip actuation as the robot has it: PWM duty -> motor current (Eq. 9) -> hip torque, one shared battery."""

from rhex.actuation.plant import ENERGY_TERMS, N_MOTORS, Actuators, torque_speed_line

__all__ = ["ENERGY_TERMS", "N_MOTORS", "Actuators", "torque_speed_line"]
