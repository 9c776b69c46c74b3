"""A policy of ``rhex/Pronk-v0``'s gait mode as a controller, for the speed trials (§4.6) and the floors (§4.7).

:class:`PolicyPronk` drives the robot as the environment's gait mode does: the pronk of Fig. 39 with the Table 7
gait at 1 kHz underneath, and once per stride, in the period after the front legs (1, 2, 4, 5) lift off, the
policy's residual on both groups' Table 7 values, from the observation the environment's step ends with (the
robot computer's readings, Eq. 10's current estimate, the touchdowns detected during the stride). The front
group takes its values at once (its flight), the back group at its own next liftoff, or at once if in flight.
It needs no MuJoCo, only :class:`rhex.control.Sensors`, so it runs in :func:`rhex.experiments.speed_trials.timed_runs`
(``make_controller``: :func:`policy_controller`, whose runs fit the gyro the observation holds, as its
:meth:`PolicyPronk.reads` says: :func:`rhex.simulation.fitted_sensors`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from rhex.control.interface import Controller, Sensors
from rhex.control.pronk import STANCE_1, STANCE_2, STATES, PronkController
from rhex.envs.core import stride_liftoffs
from rhex.envs.settings import EnvSettings, gait_values, residual_limits
from rhex.errors import InputError
from rhex.estimation.motor_current import MotorCurrentEstimator
from rhex.params import RobotParams

Policy = Callable[[np.ndarray], np.ndarray]     # observation (PronkEnv's table) -> action (the residual, SI)
ONE = np.zeros(1, dtype=np.int64)               # the robot's row, for the environment's compiled stride end
DEFAULTS = EnvSettings()


class PolicyPronk(Controller):
    """Table 7's pronk with ``policy``'s residual once per stride, as ``rhex/Pronk-v0`` with ``settings``
    (gait mode, no privileged state) applies it; its gait starts at ``start_time`` (None: the settings')."""

    name = "policy-pronk"
    state_names = STATES

    def __init__(self, params: RobotParams, policy: Policy, settings: EnvSettings = DEFAULTS, *,
                 start_time: float | None = None):
        if settings.action_mode != "gait":
            raise InputError(f"action_mode = {settings.action_mode!r}: a policy pronk needs gait mode's residual")
        if settings.controller != "table7":
            raise InputError(f"controller = {settings.controller!r}: a policy pronk runs the residual on Table 7's "
                             "open loop; allowed: 'table7'")
        if settings.privileged:
            raise InputError("privileged = True: the robot's computer has no true body state to observe")
        super().__init__()
        self.policy, self.settings = policy, settings
        self.pronk = PronkController(params, settings.gait.front, settings.gait.back, gains=settings.gains,
                                     touchdown=settings.touchdown,
                                     start_time=settings.start_time if start_time is None else start_time)
        self.estimator = MotorCurrentEstimator(params)
        self.base = np.array(gait_values(settings.gait))
        self.limit = np.array(residual_limits(settings.residual))
        rows = self.pronk.rows
        self.flags = np.zeros((1, 6), dtype=np.bool_)         # touchdowns detected during the stride
        self.ended = np.zeros(1, dtype=np.bool_)              # the front group lifted off: the stride ended
        self.staged = np.zeros((1, 5))                        # the back group's values, for its next liftoff
        self.pending = np.zeros(1, dtype=np.bool_)
        self.was = rows["state"].copy()                       # each group's state before the period's control
        self._stride = (rows["state"], self.was, self.pending, self.staged, rows["gait"], rows["fired"], self.flags,
                        self.ended)
        self.strides = 0                                      # the policy's actions so far

    def reads(self) -> dict[str, str]:
        """The gyro its observation holds (``settings.gyro``), if any."""
        return {} if self.settings.gyro is None else {"gyro": self.settings.gyro}

    def reset(self, sensors: Sensors) -> None:
        self.pronk.reset(sensors)

    def step(self, sensors: Sensors) -> np.ndarray:
        """The policy's residual if the last period ended a stride, then the pronk's period."""
        if self.ended[0]:
            self.apply(self.policy(self.observation(sensors)))
        duty = self.pronk.step(sensors)
        stride_liftoffs(ONE, *self._stride)
        self.leg_state[:] = self.pronk.leg_state
        return duty

    def observation(self, sensors: Sensors) -> np.ndarray:
        """:class:`rhex.envs.PronkEnv`'s observation from one robot's ``sensors`` and this stride's touchdowns."""
        parts = [sensors.leg_angle, sensors.leg_speed, sensors.duty,
                 self.estimator(sensors.duty, sensors.bus_voltage, sensors.leg_speed), self.flags[0].astype(float),
                 [sensors.bus_voltage]]
        if self.settings.gyro is not None:
            if sensors.gyro is None:
                raise InputError(f"the policy observes the {self.settings.gyro} gyro, which this run has not "
                                 "fitted: fit it with **fitted_sensors(controller)")
            parts.append(sensors.gyro)
        return np.concatenate(parts)

    def apply(self, action: np.ndarray) -> None:
        """The next stride's residual ``action`` (clipped to its limits) on the gait, and a new stride begun."""
        action = np.asarray(action, dtype=float).reshape(-1)
        if action.shape != (10,) or not np.all(np.isfinite(action)):
            raise ValueError(f"the action must be 10 finite numbers, got {action!r}")
        values = self.base + np.clip(action, -self.limit, self.limit)
        gait = self.pronk.rows["gait"]
        gait[0, 0] = values[:5]
        if self.pronk.rows["state"][0, 1] in (STANCE_1, STANCE_2):
            self.staged[0], self.pending[0] = values[5:], True
        else:
            gait[0, 1], self.pending[0] = values[5:], False
        self.flags[:] = False
        self.ended[:] = False
        self.strides += 1


def policy_controller(policy: Policy, settings: EnvSettings = DEFAULTS) -> Callable[[RobotParams, float], PolicyPronk]:
    """``make_controller`` for :func:`rhex.experiments.speed_trials.timed_runs`: ``policy``'s pronk, its gait
    starting at the run's start."""
    return lambda params, start: PolicyPronk(params, policy, settings, start_time=start)


__all__ = ["Policy", "PolicyPronk", "policy_controller"]
