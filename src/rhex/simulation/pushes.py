"""Pushes: impulses on the robot's body during a run (disturbances for the pronk's future work, §4.8, ch. 6).

A push is given as text ``IMPULSE_NS@T_S[:DIR]`` (``--push``, repeatable): an impulse of IMPULSE_NS N*s
at T_S s, along DIR (``x`` forwards, the default; ``-x``; ``z`` up, ``-z``; in the 3D model also ``y``,
left, and ``-y``). ``@random`` draws the time from the run's own seeded stream, uniformly over one hop
cycle (``CYCLE``) from the middle of the run: a random phase of the gait. The runner applies it as a
constant force on the body's centre of mass over the one control period that holds the time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from rhex.errors import InputError
from rhex.settings import setting

CYCLE = 0.25        # s: a hop cycle, Table 7's 0.13 s sweep and a flight about as long (§4.6: ~0.1 s)
MAX_IMPULSE = 20.0  # N*s: 2 m/s to the 9.9 kg robot (Table 9), beyond any push it could ride out
DIRECTIONS = {"x": (1.0, 0.0, 0.0), "-x": (-1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "-y": (0.0, -1.0, 0.0),
              "z": (0.0, 0.0, 1.0), "-z": (0.0, 0.0, -1.0)}
FORM = "IMPULSE_NS@T_S[:DIR] or IMPULSE_NS@random[:DIR], DIR one of x, -x, y, -y, z, -z"


@dataclass(frozen=True)
class Push:
    """An impulse (N*s) along ``direction`` (a unit vector, world axes) at ``time`` (s; None: at random)."""

    impulse: float
    time: float | None
    direction: tuple[float, float, float]

    def at(self, duration: float, seed: int) -> float:
        """The push's time in a run of ``duration`` s seeded ``seed`` (``@random``: module docstring)."""
        if self.time is not None:
            return self.time
        return duration / 2 + CYCLE * float(np.random.default_rng([seed, 1]).uniform())


def parse_push(text: str, name: str = "--push") -> Push:
    """The push ``text`` names; InputError naming ``name`` and the form allowed."""
    impulse, at, rest = str(text).partition("@")
    when, _, direction = rest.partition(":")
    direction = direction or "x"
    try:
        value = float(impulse)
        time = None if when == "random" else float(when)
    except ValueError:
        raise InputError(f"{name} {text!r} is not a push; allowed: {FORM}") from None
    if not at or direction not in DIRECTIONS:
        raise InputError(f"{name} {text!r} is not a push; allowed: {FORM}")
    if not (math.isfinite(value) and 0 < value <= MAX_IMPULSE):
        raise InputError(f"{name} {text!r}: the impulse is out of range; allowed: more than 0, at most "
                         f"{MAX_IMPULSE:g} N*s")
    if time is not None and not (math.isfinite(time) and time >= 0):
        raise InputError(f"{name} {text!r}: the time is out of range; allowed: 0 s or later, or random")
    return Push(value, time, DIRECTIONS[direction])


def push_setting() -> Any:
    """The ``push`` field of an experiment's settings: its pushes as texts (repeatable ``--push``)."""
    return setting((), "", f"an impulse on the body, {FORM}, in N*s and s (repeatable)", repeat=True,
                   metavar="J@T[:DIR]")


def pushes_of(texts: tuple[str, ...], name: str = "--push") -> tuple[Push, ...]:
    """The pushes ``texts`` name (each checked)."""
    return tuple(parse_push(text, name) for text in texts)
