"""Gyro log files (CSV) for ``rhex gyro integrate``: a header naming each column with its unit, then one row per sample.

Format::

    # comment lines start with '#' and may appear anywhere
    time_s,rate_x_dps,rate_y_dps,rate_z_dps,temperature_c
    0.000,0.12,-0.03,0.00,23.0
    0.001,0.15,-0.02,0.01,23.0

* Comma separated, no quoting; the first line that is not a comment or blank is the header.
* ``time_s``: seconds, strictly increasing.
* One rate column per body axis, named ``rate_<axis>_<unit>`` with axis x, y
  or z and unit ``dps`` (°/s) or ``radps`` (rad/s). The unit is required: a
  bare ``rate_x`` is refused rather than guessed.
* Other columns are ignored. Every value read must be a finite number.

Any problem raises :class:`rhex.errors.InputError` naming the file and line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rhex.errors import InputError

TIME_COLUMN = "time_s"
RATE_UNITS = {"dps": math.pi / 180.0, "radps": 1.0}  # column suffix -> rad/s per unit
AXES = ("x", "y", "z")


@dataclass(frozen=True, eq=False)
class GyroLog:
    """A loaded log: sample times (s) and body rates (N x 3, rad/s)."""

    time_s: NDArray[np.float64] = field(repr=False)
    body_rate_rad_s: NDArray[np.float64] = field(repr=False)


def load_gyro_log(path: Path) -> GyroLog:
    """Read and check a gyro log (module docstring); rates come back in rad/s."""
    try:
        lines = Path(path).read_text().splitlines()
    except FileNotFoundError:
        raise InputError(f"gyro log {path} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"gyro log {path} cannot be read: {exc}") from None
    numbered = [(number, line) for number, line in enumerate(lines, start=1) if line.strip() and not line.lstrip().startswith("#")]
    if not numbered:
        raise InputError(f"gyro log {path} has no header line (e.g. {TIME_COLUMN},rate_x_dps,rate_y_dps,rate_z_dps)")
    header_line, header = numbered[0]
    columns, scales = _columns_to_read(header, f"{path} line {header_line}")
    width = len(header.split(","))
    times = np.empty(len(numbered) - 1)
    rates = np.empty((len(numbered) - 1, 3))
    for row, (number, line) in enumerate(numbered[1:]):
        fields = line.split(",")
        if len(fields) != width:
            raise InputError(f"{path} line {number}: {len(fields)} fields, the header has {width}")
        values = []
        for name, index in columns:
            text = fields[index].strip()
            try:
                value = float(text)
            except ValueError:
                raise InputError(f"{path} line {number}: column {name} is {text!r}, not a number") from None
            if not math.isfinite(value):
                raise InputError(f"{path} line {number}: column {name} is {text!r}; values must be finite")
            values.append(value)
        times[row] = values[0]
        rates[row] = values[1:]
        if row and times[row] <= times[row - 1]:
            raise InputError(
                f"{path} line {number}: {TIME_COLUMN} = {float(times[row])!r} does not increase "
                f"(previous {float(times[row - 1])!r}); time must go forward"
            )
    if times.size < 2:
        raise InputError(f"gyro log {path} has {times.size} sample(s); at least 2 are needed")
    return GyroLog(time_s=times, body_rate_rad_s=rates * scales)


def _columns_to_read(header: str, where: str) -> tuple[list[tuple[str, int]], NDArray[np.float64]]:
    """(name, index) of the time and x, y, z rate columns, and each rate column's scale to rad/s."""
    names = [name.strip() for name in header.split(",")]
    duplicates = sorted({name for name in names if names.count(name) > 1})
    if duplicates:
        raise InputError(f"{where}: column(s) {', '.join(duplicates)} appear more than once")
    if TIME_COLUMN not in names:
        raise InputError(f"{where}: no {TIME_COLUMN} column (time in seconds); found {', '.join(names)}")
    chosen = [(TIME_COLUMN, names.index(TIME_COLUMN))]
    scales = []
    for axis in AXES:
        present = [f"rate_{axis}_{unit}" for unit in RATE_UNITS if f"rate_{axis}_{unit}" in names]
        if len(present) > 1:
            raise InputError(f"{where}: both {' and '.join(present)} given; keep one rate column per axis")
        if not present:
            bare = [name for name in names if name == f"rate_{axis}" or name.startswith(f"rate_{axis}_")]
            hint = f"column {bare[0]!r} has no known unit; " if bare else ""
            raise InputError(f"{where}: {hint}need rate_{axis}_dps (°/s) or rate_{axis}_radps (rad/s); found {', '.join(names)}")
        chosen.append((present[0], names.index(present[0])))
        scales.append(RATE_UNITS[present[0].rsplit("_", 1)[1]])
    return chosen, np.array(scales)
