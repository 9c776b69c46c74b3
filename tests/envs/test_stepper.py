"""The runner's stepping API: a robot stepped one period at a time goes through a run's periods to the bit.

:class:`rhex.simulation.Stepper` is what the environments step; driven by a run's controller from the run's
seed, start and pushes, it must give the log :class:`rhex.simulation.Simulation` gives, period by period: the
state, the readings, the plant's outputs and energies, the controller's states.
"""

import numpy as np
import pytest

from rhex.control.pronk import PronkController
from rhex.model import build_model
from rhex.params import load_params
from rhex.sensing.accelerometer import accelerometer_preset
from rhex.sensing.gyro import gyro_preset
from rhex.simulation import InitialState, Simulation, Stepper
from rhex.simulation.pushes import parse_push

P = load_params(legs="four-bar")


class Recorder(PronkController):
    """Table 7's pronk, keeping the gyro and accelerometer readings it was given."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.gyro, self.accelerometer = [], []

    def step(self, sensors):
        if sensors.gyro is not None:
            self.gyro.append(np.array(sensors.gyro, copy=True))
        if sensors.accelerometer is not None:
            self.accelerometer.append(np.array(sensors.accelerometer, copy=True))
        return super().step(sensors)


@pytest.mark.parametrize("kind, gyro, accelerometer, horizon", [
    ("sagittal", None, None, 900), ("3d", "vg941-3d", None, 900), ("3d", "vg941-3d", "mems-10g", 250),
    ("sagittal", None, "mems-2g", 900)])
def test_a_stepped_robot_goes_through_a_runs_periods_to_the_bit(kind, gyro, accelerometer, horizon):
    """Also with its noise drawn in blocks shorter than the run (horizon 250 of 900 periods): the bus voltmeter's,
    the gyro's and the accelerometer's streams are apart, so none depends on when the others draw."""
    n, seed, start = 900, 5, InitialState(pitch=0.01, hip_angles=0.02)
    spec = None if gyro is None else gyro_preset(gyro)
    accel = None if accelerometer is None else accelerometer_preset(accelerometer)
    pushes = (parse_push("2@0.7"), parse_push("1@0.75:z"))
    recorder = Recorder(P, start_time=0.2)
    log = Simulation(P, kind, seed=seed, gyro=spec, accelerometer=accel).run(recorder, n * 0.001, initial=start,
                                                                              pushes=pushes)
    stepper = Stepper(build_model(P, kind), 1, gyro=spec, accelerometer=accel, horizon=horizon)
    stepper.reset(0, start, seed=seed, pushes=pushes)
    pronk = PronkController.stack([PronkController(P, start_time=0.2)])
    ids = np.arange(1)
    for k in range(n):
        sensors = stepper.sense(ids)
        sensors.time = stepper.time(0)
        assert np.array_equal(stepper.qpos[0], log.qpos[k]) and np.array_equal(stepper.qvel[0], log.qvel[k]), k
        assert sensors.bus_voltage[0] == log.measured_bus_voltage[k]
        if gyro is not None:
            assert np.array_equal(sensors.gyro[0], recorder.gyro[k]), k
        if accelerometer is not None:
            assert np.array_equal(sensors.accelerometer[0], recorder.accelerometer[k]), k
        stepper.act(ids, pronk.step(sensors))
        assert np.array_equal(stepper.plant.batch_outputs[0], log.motor[k]), k
        assert np.array_equal(stepper.plant.batch_energy[0], log.energy[k]), k
        assert stepper.power[0] == log.power[k]
        assert np.array_equal(pronk.rows["leg_state"][0], log.leg_state[k]), k
    assert stepper.failure == [None] and stepper.steps[0] == n


def test_robots_of_a_batch_keep_their_own_clocks():
    """Robot 1 reset later and stepped alone for a while runs the periods robot 0 ran from its own reset."""
    stepper = Stepper(build_model(P, "sagittal"), 2, horizon=50)       # noise blocks of 50: drawn as they run out
    pronks = [PronkController(P, start_time=0.05), PronkController(P, start_time=0.05)]
    stack = PronkController.stack(pronks)
    first, second = np.array([0]), np.array([1])
    trace = {0: [], 1: []}

    def period(ids):
        i = int(ids[0])
        sensors = stepper.sense(ids)
        sensors.time = stepper.time(i)
        stack.driving = ids
        stepper.act(ids, stack.step(sensors))
        trace[i].append((stepper.qpos[i].copy(), sensors.bus_voltage[i]))

    stepper.reset(0, seed=3)
    for _ in range(120):
        period(first)
    stepper.reset(1, seed=3)
    for _ in range(120):
        period(second)
    assert all(np.array_equal(a[0], b[0]) and a[1] == b[1] for a, b in zip(trace[0], trace[1]))
