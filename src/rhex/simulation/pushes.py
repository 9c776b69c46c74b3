"""Pushes: impulses on the robot's body during a run (disturbances for the pronk's future work, §4.8, ch. 6).

A push is given as text ``IMPULSE_NS@T_S[:DIR]`` (``--push``, repeatable): an impulse of IMPULSE_NS N*s
at T_S s, along DIR in world axes (``x``, the default: the way the robot starts heading; ``-x``; ``z`` up,
``-z``; in the 3D model also ``y``, left, and ``-y``). ``@random`` draws the time from the run's seed and the
push's place in the list, uniformly over ``CYCLE`` from the middle of the run: a random phase of the gait.
The runner applies it as a constant force on the body's centre of mass over the one control period that
holds the time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from rhex.errors import InputError
from rhex.settings import setting

CYCLE = 0.25        # s: a hop (Table 7's 0.13 s sweep and a flight about as long; pronking hops are 0.21-0.23 s)
MAX_IMPULSE = 20.0  # N*s: 2.5 m/s to the 8.06 kg robot (Table 9), beyond any push it could ride out
DIRECTIONS = {"x": (1.0, 0.0, 0.0), "-x": (-1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "-y": (0.0, -1.0, 0.0),
              "z": (0.0, 0.0, 1.0), "-z": (0.0, 0.0, -1.0)}
FORM = "IMPULSE_NS@T_S[:DIR] or IMPULSE_NS@random[:DIR], DIR one of x, -x, y, -y, z, -z"


@dataclass(frozen=True)
class Push:
    """An impulse (N*s) along ``direction`` (a unit vector, world axes) at ``time`` (s; None: at random)."""

    impulse: float
    time: float | None
    direction: tuple[float, float, float]

    def at(self, duration: float, seed: int, index: int = 0) -> float:
        """The time of a run's push number ``index``, the run ``duration`` s long and seeded ``seed``
        (``@random``: module docstring)."""
        if self.time is not None:
            return self.time
        return duration / 2 + CYCLE * float(np.random.default_rng([seed, 1, index]).uniform())


def parse_push(text: str, name: str = "--push") -> Push:
    """The push ``text`` names; InputError naming ``name`` and the form allowed."""
    impulse, at, rest = str(text).partition("@")
    when, _, direction = rest.partition(":")
    direction = direction if rest.count(":") else "x"        # "5@1:" names an empty direction, refused below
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


def pushes_of(texts: tuple[str, ...], name: str = "--push", *, duration: float | None = None,
              planar: bool = False) -> tuple[Push, ...]:
    """The pushes ``texts`` name, each checked, and against a run of ``duration`` s (within it) on a ``planar``
    model (no sideways push)."""
    pushes = tuple(parse_push(text, name) for text in texts)
    for text, push in zip(texts, pushes):
        if duration is not None and push.time is not None and push.time >= duration:
            raise InputError(f"{name} {text!r}: the time is out of range; allowed: before the run's end, "
                             f"{duration:g} s")
        if duration is not None and push.time is None and duration / 2 + CYCLE >= duration:
            raise InputError(f"{name} {text!r}: a random time lies up to {CYCLE:g} s after the run's middle, past "
                             f"the end of a {duration:g} s run; allowed: a run longer than {2 * CYCLE:g} s, or a time")
        if planar and push.direction[1] != 0.0:
            raise InputError(f"{name} {text!r}: a push along y needs the 3D model; the sagittal model moves in x-z")
    return pushes


def push_schedule(pushes: tuple[Push, ...], model: str, planar: bool, duration: float, seed: int,
                  period: float) -> dict[int, list[tuple[np.ndarray, float]]]:
    """A run's pushes by the control period that holds each (the run ``duration`` s long and seeded ``seed``):
    its constant force over that period (N, world axes) and its impulse (N*s); InputError for a push along y on
    the ``planar`` ``model``."""
    schedule: dict[int, list[tuple[np.ndarray, float]]] = {}
    for index, push in enumerate(pushes):
        direction = np.asarray(push.direction)
        if planar and direction[1] != 0.0:
            raise InputError(f"a push along y needs the 3D model; the {model} model moves in x-z")
        k = math.floor(push.at(duration, seed, index) / period + 1e-9)
        schedule.setdefault(k, []).append((direction * push.impulse / period, push.impulse))
    return schedule


def push_work(impulse: float, speed: float, body_mass: float) -> float:
    """The most work an impulse (N*s) can do on a body of ``body_mass`` (kg) moving at ``speed`` (m/s): on the body
    alone, J*|v| + J^2 / (2 m) (J)."""
    return impulse * speed + impulse ** 2 / (2 * body_mass)
