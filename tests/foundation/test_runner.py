"""The 1 kHz runner: deterministic logs, divergence caught and reported, controllers kept off MuJoCo."""

import dataclasses
import subprocess
import sys

import numpy as np

from rhex.control import HoldPosture, Sensors
from rhex.params import RobotParams
from rhex.sensing.gyro import gyro_preset
from rhex.simulation import Simulation

P = RobotParams()


def test_same_parameters_and_seed_give_an_identical_log(random_duty):
    a = Simulation(P, "3d", seed=7).run(random_duty(seed=3), 0.5).columns()
    b = Simulation(P, "3d", seed=7).run(random_duty(seed=3), 0.5).columns()
    assert a.keys() == b.keys()
    assert all(np.array_equal(a[k], b[k]) for k in a)
    c = Simulation(P, "3d", seed=8).run(random_duty(seed=3), 0.5).columns()
    assert not np.array_equal(a["measured_bus_voltage_v"], c["measured_bus_voltage_v"])   # the seed drives the noise


def test_a_shorter_run_is_the_start_of_a_longer_one():
    """The bus voltmeter and the gyro draw from streams of the seed apart, so a run's readings and log over its
    first second do not depend on how long it runs (the voltmeter draws a run's noise up front)."""
    seen, logs = {}, {}

    class Spy(HoldPosture):
        def step(self, sensors):
            self.seen.append((sensors.bus_voltage, sensors.gyro.copy()))
            return super().step(sensors)

    for duration in (1.0, 1.5):
        spy = Spy()
        spy.seen = seen[duration] = []
        logs[duration] = Simulation(P, "3d", seed=7, gyro=gyro_preset("vg941-3d")).run(spy, duration).columns()
    short, long = logs[1.0], logs[1.5]
    assert all(np.array_equal(short[k], long[k][: len(short[k])]) for k in short)
    assert len(seen[1.0]) == 1000 and all(a[0] == b[0] and np.array_equal(a[1], b[1])
                                          for a, b in zip(seen[1.0], seen[1.5]))


def test_divergence_stops_the_run_and_keeps_the_partial_log():
    stiff = dataclasses.replace(P, leg=dataclasses.replace(P.leg, stiffness=1e9))  # past the check: far beyond the
    # step's stability limit
    log = Simulation(stiff, "sagittal").run(HoldPosture(), 2.0)
    assert not log.complete
    assert 0 < log.failure.time < 2.0 and log.n == round(log.failure.time * 1000)
    assert log.failure.cause.startswith("energy blow-up")   # the motors could not have supplied that energy
    assert "diverged at t =" in str(log.failure)


def test_controller_sees_only_the_robot_computers_readings():
    fields = set(Sensors.__dataclass_fields__)
    assert fields == {"time", "leg_angle", "leg_speed", "bus_voltage", "duty", "gyro", "accelerometer"}
    seen = []

    class Spy(HoldPosture):
        def step(self, sensors):
            seen.append((sensors.leg_angle.copy(), sensors.bus_voltage))
            return super().step(sensors)

    Simulation(P, "sagittal").run(Spy(), 0.05)
    counts_per_rad = P.sensors.encoder_counts * P.motor.gear_ratio / (2 * np.pi)
    angles = np.array([a for a, _ in seen]) * counts_per_rad
    np.testing.assert_allclose(angles, np.round(angles), atol=1e-6)      # whole encoder counts
    volts = np.array([v for _, v in seen]) / P.sensors.voltage_resolution
    np.testing.assert_allclose(volts, np.round(volts), atol=1e-6)        # ADC steps


def test_control_package_does_not_import_mujoco():
    code = "import sys, rhex.control; print('mujoco' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
