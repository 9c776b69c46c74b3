"""Leg groups as boolean masks over the six motors, defined once (read-only).

Motor indices 0-5 are legs 1-6 (§4.6): 1-3 left front, middle, rear; 4-6
right front, middle, rear. A mask has shape (6,); per-leg arrays of the
shared parts are (6,) for one robot or (R, 6) for R robots, and masks
broadcast against either.
"""

from __future__ import annotations

import numpy as np

from rhex.control.interface import N_LEGS


def legs(*numbers: int) -> np.ndarray:
    """The read-only mask of the legs numbered ``numbers`` (1-6, the thesis's numbering)."""
    mask = np.zeros(N_LEGS, dtype=bool)
    mask[[n - 1 for n in numbers]] = True
    mask.flags.writeable = False
    return mask


def per_leg(robots: int | None = None, fill: float = 0.0, dtype: type = float) -> np.ndarray:
    """A new array with one entry per leg: (6,), or (robots, 6) for a batch of robots."""
    return np.full((N_LEGS,) if robots is None else (robots, N_LEGS), fill, dtype=dtype)


ALL_LEGS = legs(1, 2, 3, 4, 5, 6)
LEFT_SIDE = legs(1, 2, 3)
RIGHT_SIDE = legs(4, 5, 6)
SIDE_SIGN = np.where(LEFT_SIDE, 1.0, -1.0)      # +1 left, -1 right: a turn's sign per leg (pronk steering)
SIDE_SIGN.flags.writeable = False

# Hips along the body (§5.3): front at x = +d, middle at 0, rear at -d (Eq. 32 acts on the front and rear pairs).
FRONT_PAIR = legs(1, 4)
MIDDLE_PAIR = legs(2, 5)
REAR_PAIR = legs(3, 6)

# The pronk's two groups (§4.6, Table 7): "the front four legs (legs 1,2,4,5)" and "the back two".
FRONT_FOUR = legs(1, 2, 4, 5)
BACK_TWO = REAR_PAIR

# The alternating tripods (§1.3): fore and aft leg of one side, middle leg of the other.
TRIPOD_A = legs(1, 3, 5)
TRIPOD_B = legs(4, 6, 2)
