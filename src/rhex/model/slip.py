"""The spring-loaded inverted pendulum (SLIP) model of pronking (§4.1-4.2, Eq. 20-23) as plain functions.

SI units throughout: kg, N/m, N*s/m, m, s, rad.
"""

from __future__ import annotations

import math

import numpy as np


def stance_time(mass: float, total_stiffness: float) -> float:
    """Eq. 20: half the period of the spring-mass oscillator, ``pi * sqrt(m / k)``."""
    return math.pi * math.sqrt(mass / total_stiffness)


def flight_time(apex_height: float, gravity: float) -> float:
    """Eq. 23: ballistic flight from touchdown height up ``h`` and back, ``sqrt(8 h / g)``."""
    return math.sqrt(8.0 * apex_height / gravity)


def touchdown_angle(speed: float, stance: float, leg_length: float) -> float:
    """Eq. 21: the touchdown angle of a symmetric stance, ``asin(v * T_s / (2 r))``."""
    ratio = speed * stance / (2.0 * leg_length)
    if not 0.0 <= ratio <= 1.0:
        raise ValueError(f"no symmetric stance: v*T_s/(2r) = {ratio:.3f} is outside [0, 1]")
    return math.asin(ratio)


def top_speed(max_touchdown_angle: float, stance: float, leg_length: float) -> float:
    """Eq. 22: the speed at which the stance sweep reaches twice the largest usable touchdown angle,
    ``2 * theta_max * r / T_s`` (the thesis's small-angle form of Eq. 21)."""
    return 2.0 * max_touchdown_angle * leg_length / stance


def drop_stance_time(mass: float, total_stiffness: float, total_damping: float, gravity: float,
                     drop_height: float) -> float:
    """Stance time of a body dropped from ``drop_height`` onto damped springs, with gravity (s);
    see :func:`rebound`."""
    return drop_rebound(mass, total_stiffness, total_damping, gravity, drop_height)[0]


def drop_rebound(mass: float, total_stiffness: float, total_damping: float, gravity: float,
                 drop_height: float) -> tuple[float, float]:
    """:func:`rebound` of a body dropped from rest ``drop_height`` m above the floor."""
    return rebound(mass, total_stiffness, total_damping, gravity, math.sqrt(2.0 * gravity * drop_height))


def rebound(mass: float, total_stiffness: float, total_damping: float, gravity: float,
            touchdown_speed: float) -> tuple[float, float]:
    """Stance time (s) and liftoff speed (m/s, upwards) of a body landing at ``touchdown_speed`` (m/s,
    downwards) on damped springs, with gravity.

    Eq. 20 leaves out gravity and damping. With them, the compression obeys
    ``m x'' = m g - k x - c x'`` from ``x = 0``, ``x' = touchdown_speed``, and
    the toes leave the ground when the leg force ``k x + c x'`` returns to zero.
    Gravity lengthens the stance (the spring first has to carry the weight),
    damping shortens it; from a low drop gravity wins. The liftoff speed over
    the touchdown speed is the legs' passive vertical restitution. Legs that
    never give the body back, overdamped or landed on too slowly to lift the
    weight off them again, give (inf, 0).
    """
    m, k, c, g, v0 = mass, total_stiffness, total_damping, gravity, touchdown_speed
    omega0 = math.sqrt(k / m)
    sigma = c / (2.0 * m)
    if sigma >= omega0:
        return math.inf, 0.0
    omega_d = math.sqrt(omega0 ** 2 - sigma ** 2)
    x_eq = m * g / k
    a, b = -x_eq, (v0 - sigma * x_eq) / omega_d

    def state(t: float) -> tuple[float, float]:
        e = math.exp(-sigma * t)
        cs, sn = math.cos(omega_d * t), math.sin(omega_d * t)
        x = x_eq + e * (a * cs + b * sn)
        v = e * ((-sigma * a + omega_d * b) * cs + (-sigma * b - omega_d * a) * sn)
        return x, v

    def force(t: float) -> float:
        x, v = state(t)
        return k * x + c * v

    # The force is positive from touchdown (c*v0 > 0) until liftoff, within one damped period.
    grid = np.linspace(1e-9, 2 * math.pi / omega_d, 2001)
    values = np.array([force(t) for t in grid])
    unloaded = np.flatnonzero(values < 0.0)
    if not unloaded.size:          # too slow a landing to lift the weight off the springs: the body stays on them
        return math.inf, 0.0
    from scipy.optimize import brentq          # here: scipy.optimize takes ~0.4 s to import, and only this needs it

    first = int(unloaded[0])
    liftoff = brentq(force, grid[first - 1], grid[first], xtol=1e-12)
    return liftoff, -state(liftoff)[1]
