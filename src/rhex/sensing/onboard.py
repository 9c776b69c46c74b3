"""The robot computer's own measurements: hip encoders and the battery voltage ADC (§2.2)."""

from __future__ import annotations

import numpy as np
from numba import njit

from rhex.params import RobotParams


class Encoders:
    """Quadrature encoders on the motor shafts: hip angle in whole counts, speed by differencing; one robot,
    or ``robots`` of them (arrays (R, 6)).

    Resolution at the hip is ``2*pi / (counts * gear)``, 95 urad with the
    defaults; the 1 kHz difference quantises speed to 0.095 rad/s.
    """

    def __init__(self, params: RobotParams, control_period: float, *, robots: int | None = None):
        self.counts_per_rad = params.sensors.encoder_counts * params.motor.gear_ratio / (2 * np.pi)
        self.rate = 1.0 / control_period
        self.robots = robots
        self.angle = np.zeros((1 if robots is None else robots, 6))
        self.speed = np.zeros_like(self.angle)
        self.started = False

    def read(self, positions: np.ndarray, index: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Measured hip (angle rad, speed rad/s) of ``positions[..., index]`` (one robot's (nq,), or (R, nq));
        the first reading has zero speed.

        The two arrays returned are updated in place by the next call."""
        rows = positions.reshape(1, -1) if positions.ndim == 1 else positions
        quantise_encoders(rows, index, self.counts_per_rad, self.rate if self.started else 0.0, self.angle, self.speed)
        self.started = True
        return (self.angle[0], self.speed[0]) if self.robots is None else (self.angle, self.speed)


class BusVoltmeter:
    """Battery terminal voltage through an ADC: seeded Gaussian noise, then quantisation (:func:`adc_reading`);
    one reading per robot and period.

    Each robot's generator draws the noise of all its readings up front (``samples``, per robot), so a
    reading is one lookup: reading k of robot r is ``adc_reading(voltage, noise[r, k], step_v)``."""

    def __init__(self, params: RobotParams, rngs: list[np.random.Generator], samples: list[int]):
        self.step_v = params.sensors.voltage_resolution
        self.noise = np.zeros((len(rngs), max(samples)))
        if params.sensors.voltage_noise > 0:
            for row, rng, n in zip(self.noise, rngs, samples):
                row[:n] = rng.normal(0.0, params.sensors.voltage_noise, n)


@njit(cache=True, nogil=True)
def quantise_encoders(positions, index, counts_per_rad, rate, angle, speed):  # pragma: no cover - compiled
    """Each robot's encoder readings of ``positions[r, index]`` (rad): whole counts, and the count difference
    times ``rate`` (1/s; 0 for the first reading)."""
    for r in range(positions.shape[0]):
        for i in range(index.size):
            new = np.floor(positions[r, index[i]] * counts_per_rad) / counts_per_rad
            speed[r, i] = (new - angle[r, i]) * rate
            angle[r, i] = new


@njit(cache=True, nogil=True)
def adc_reading(voltage, noise, step_v):  # pragma: no cover - compiled
    """The ADC's reading of ``voltage`` + ``noise`` (V): the nearest whole step (ties to even)."""
    return np.round((voltage + noise) / step_v) * step_v
