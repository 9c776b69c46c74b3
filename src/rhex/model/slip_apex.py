"""The spring-loaded inverted pendulum's apex return map (§4.1-4.3), where the answer is known.

A point mass m on a massless spring leg (rest length L0, stiffness k) runs in the sagittal plane under
gravity g. In flight the leg is held at a fixed angle of attack alpha (from the horizontal, the foot ahead);
the stance starts when the foot reaches the ground (height L0 sin alpha) and ends when the leg is back at its
rest length. The map takes one apex of flight, (height y, forward speed v), to the next. With no damping the
map conserves E = m g y + m v^2 / 2, so one of its two multipliers is 1; the other is the slope, at the fixed
point, of the one-dimensional map of apex height at that energy. With a steep enough alpha, running above a
minimum speed is self-stable (Seyfarth, Geyer, Guenther and Blickhan, J. Biomech. 35, 2002).

Integrated with SciPy (:func:`scipy.integrate.solve_ivp`, events for touchdown, liftoff and apex).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

RTOL, ATOL = 1e-11, 1e-12      # the integration's tolerances (chosen: multipliers to 1e-6 by differences of 1e-5)


@dataclass(frozen=True)
class Slip:
    """The SLIP's parameters, SI: mass, leg stiffness, rest length, gravity, angle of attack (from horizontal)."""

    mass: float
    stiffness: float
    length: float
    gravity: float
    attack: float

    def energy(self, height: float, speed: float) -> float:
        """The total energy at an apex, J."""
        return self.mass * (self.gravity * height + 0.5 * speed ** 2)


def apex_map(slip: Slip, height: float, speed: float) -> tuple[float, float] | None:
    """The next apex (height m, forward speed m/s) after one stance from an apex at ``height``, ``speed``; None if
    the runner falls (the foot cannot reach the ground first, the body stops or turns back, or it does not leave
    the ground moving up)."""
    m, k, l0, g, a = slip.mass, slip.stiffness, slip.length, slip.gravity, slip.attack
    y_td = l0 * math.sin(a)
    if height <= y_td or speed <= 0.0:
        return None
    fall = math.sqrt(2.0 * (height - y_td) / g)               # flight down to touchdown
    vy_td = -g * fall
    foot = l0 * math.cos(a)                                   # the foot ahead of the hip at touchdown

    def stance(_, s):
        x, y, vx, vy = s
        r = math.hypot(x - foot, y)
        f = k * (l0 - r) / (m * r)
        return [vx, vy, f * (x - foot), f * y - g]

    def liftoff(_, s):
        return math.hypot(s[0] - foot, s[1]) - l0
    liftoff.terminal, liftoff.direction = True, 1.0

    def down(_, s):
        return s[1]
    down.terminal, down.direction = True, -1.0

    period = 2.0 * math.pi * math.sqrt(m / k)                  # ample: a stance lasts about half of it
    sol = solve_ivp(stance, (0.0, 2.0 * period), [0.0, y_td, speed, vy_td], events=(liftoff, down), rtol=RTOL,
                    atol=ATOL, dense_output=False)
    if sol.status != 1 or not len(sol.t_events[0]) or len(sol.t_events[1]):
        return None
    x, y, vx, vy = sol.y_events[0][0]
    if vy <= 0.0 or vx <= 0.0:
        return None
    return y + vy ** 2 / (2.0 * g), vx


def height_map(slip: Slip, energy: float, height: float) -> float | None:
    """The next apex height from an apex at ``height`` with total energy ``energy`` (the one-dimensional map)."""
    kinetic = energy / slip.mass - slip.gravity * height
    if kinetic <= 0.0:
        return None
    nxt = apex_map(slip, height, math.sqrt(2.0 * kinetic))
    return None if nxt is None else nxt[0]


def fixed_height(slip: Slip, energy: float, low: float, high: float) -> float:
    """The apex height in [``low``, ``high``] that the one-dimensional map returns to itself (a root of
    P(h) - h, by Brent's method; the bracket must hold a sign change)."""
    return brentq(lambda h: height_map(slip, energy, h) - h, low, high, xtol=1e-13, rtol=1e-13)


def multipliers(slip: Slip, height: float, speed: float, step: float = 1e-5) -> tuple[np.ndarray, np.ndarray]:
    """The apex map's Jacobian at (``height``, ``speed``) by central differences of ``step`` (relative), and its
    eigenvalues."""
    point = np.array([height, speed])
    jac = np.empty((2, 2))
    for j in range(2):
        d = np.zeros(2)
        d[j] = step * point[j]
        plus, minus = apex_map(slip, *(point + d)), apex_map(slip, *(point - d))
        if plus is None or minus is None:
            raise ValueError("the apex map fails next to the point; no multipliers")
        jac[:, j] = (np.array(plus) - np.array(minus)) / (2.0 * d[j])
    return jac, np.linalg.eigvals(jac)
