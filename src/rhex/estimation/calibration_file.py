"""The gyro calibration file: what §3.6's pipeline finds and §3.5's gyro interface loads (JSON, SI units).

Layout (all rates in rad/s, temperatures in °C)::

    {
      "format": "rhex-gyro-calibration", "version": 1,
      "gyro": "vg941-3d", "unit_seed": 0,
      "decoupling_matrix": [[...], [...], [...]],
      "axes": [
        {"axis": "x", "error_polynomial": [c0, c1, c2, c3, c4, c5], "time_shift_s": 0.011,
         "samples_fitted": 41234,
         "residual_before_rms_rad_s": ..., "residual_before_max_rad_s": ...,
         "residual_after_rms_rad_s": ..., "residual_after_max_rad_s": ...},
        {"axis": "y", ...}, {"axis": "z", ...}
      ],
      "temperature_c": {"mean": ..., "min": ..., "max": ...}
    }

``error_polynomial`` holds power-series coefficients: the error (reported
minus true rate) of that axis is Σ c_j ω^j, ω its decoupled reported rate;
the interface subtracts it (§3.5).

The robot's own gyro comes with its file, as the robot's computer keeps it:
``calibrations/vg941-3d-unit0.json`` is the VG941-3D unit the simulated robot
carries (:data:`rhex.sensing.gyro_stream.ROBOT_UNIT_SEED`) calibrated on the
rotary stage by ``rhex gyro calibrate --gyro vg941-3d --out FILE`` (seed 0);
:func:`robot_calibration` loads it.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rhex import files
from rhex.errors import InputError

CALIBRATION_FORMAT = "rhex-gyro-calibration"
CALIBRATION_VERSION = 1
AXIS_NAMES = ("x", "y", "z")
ROBOT_CALIBRATION = Path(__file__).parent / "calibrations" / "vg941-3d-unit0.json"   # the robot's own unit's file


@dataclass(frozen=True)
class AxisFit:
    """One axis's result of §3.6's pipeline; residuals are over the samples fitted."""

    axis: int
    error_polynomial: tuple[float, ...]      # power series, rad/s in the decoupled reported rate (rad/s)
    time_shift_s: float                      # the reported rate lags the encoder's by this much
    samples_fitted: int
    residual_before_rms_rad_s: float
    residual_before_max_rad_s: float
    residual_after_rms_rad_s: float
    residual_after_max_rad_s: float


@dataclass(frozen=True, eq=False)
class GyroCalibration:
    """A unit's decoupling matrix (§3.5) and per-axis error polynomials (§3.6), with the run's conditions."""

    gyro: str
    unit_seed: int
    decoupling_matrix: NDArray[np.float64] = field(repr=False)
    axes: tuple[AxisFit, AxisFit, AxisFit]
    temperature_c: tuple[float, float, float]  # mean, min, max during the sweeps

    @property
    def error_polynomials(self) -> NDArray[np.float64]:
        """(3, degree + 1) power-series coefficients, one row per axis."""
        return np.array([fit.error_polynomial for fit in self.axes])


def save_calibration(calibration: GyroCalibration, path: Path) -> None:
    """Write ``calibration`` as JSON to ``path`` (parent folders are made)."""
    mean, low, high = calibration.temperature_c
    payload = {
        "format": CALIBRATION_FORMAT,
        "version": CALIBRATION_VERSION,
        "gyro": calibration.gyro,
        "unit_seed": calibration.unit_seed,
        "decoupling_matrix": np.asarray(calibration.decoupling_matrix).tolist(),
        "axes": [
            {
                "axis": AXIS_NAMES[fit.axis],
                "error_polynomial": list(fit.error_polynomial),
                "time_shift_s": fit.time_shift_s,
                "samples_fitted": fit.samples_fitted,
                "residual_before_rms_rad_s": fit.residual_before_rms_rad_s,
                "residual_before_max_rad_s": fit.residual_before_max_rad_s,
                "residual_after_rms_rad_s": fit.residual_after_rms_rad_s,
                "residual_after_max_rad_s": fit.residual_after_max_rad_s,
            }
            for fit in calibration.axes
        ],
        "temperature_c": {"mean": mean, "min": low, "max": high},
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    files.write_text(path, json.dumps(payload, indent=2) + "\n")    # atomically


def load_calibration(path: Path) -> GyroCalibration:
    """Read a calibration file; anything missing or malformed raises :class:`InputError` naming the file and key."""
    try:
        payload = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise InputError(f"calibration file {path} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"calibration file {path} cannot be read: {exc}") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"calibration file {path} is not JSON (line {exc.lineno}: {exc.msg})") from None
    where = f"calibration file {path}"
    if not isinstance(payload, dict) or payload.get("format") != CALIBRATION_FORMAT:
        raise InputError(f"{where} is not a {CALIBRATION_FORMAT} file (no \"format\": \"{CALIBRATION_FORMAT}\")")
    if payload.get("version") != CALIBRATION_VERSION:
        raise InputError(f"{where} has version {payload.get('version')!r}; this program reads version {CALIBRATION_VERSION}")
    decoupling = _finite_array(payload, "decoupling_matrix", (3, 3), where)
    axes_payload = payload.get("axes")
    if not isinstance(axes_payload, list) or [a.get("axis") if isinstance(a, dict) else None for a in axes_payload] != list(AXIS_NAMES):
        raise InputError(f"{where}: \"axes\" must list the axes x, y, z in that order")
    axes = []
    for index, entry in enumerate(axes_payload):
        at = f"{where}, axis {AXIS_NAMES[index]}"
        coefficients = _finite_array(entry, "error_polynomial", None, at)
        if coefficients.ndim != 1 or coefficients.size == 0:
            raise InputError(f"{at}: \"error_polynomial\" must be a non-empty list of numbers")
        axes.append(
            AxisFit(
                axis=index,
                error_polynomial=tuple(coefficients.tolist()),
                time_shift_s=_finite_number(entry, "time_shift_s", at),
                samples_fitted=int(_finite_number(entry, "samples_fitted", at)),
                residual_before_rms_rad_s=_finite_number(entry, "residual_before_rms_rad_s", at),
                residual_before_max_rad_s=_finite_number(entry, "residual_before_max_rad_s", at),
                residual_after_rms_rad_s=_finite_number(entry, "residual_after_rms_rad_s", at),
                residual_after_max_rad_s=_finite_number(entry, "residual_after_max_rad_s", at),
            )
        )
    temperature = payload.get("temperature_c")
    if not isinstance(temperature, dict):
        raise InputError(f"{where}: \"temperature_c\" must be an object with mean, min and max")
    return GyroCalibration(
        gyro=str(payload.get("gyro", "")),
        unit_seed=int(_finite_number(payload, "unit_seed", where)),
        decoupling_matrix=decoupling,
        axes=(axes[0], axes[1], axes[2]),
        temperature_c=tuple(_finite_number(temperature, key, f"{where}, temperature_c") for key in ("mean", "min", "max")),
    )


def _finite_number(entry: dict[str, Any], key: str, where: str) -> float:
    value = entry.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{where}: \"{key}\" must be a finite number, got {value!r}")
    return float(value)


def _finite_array(entry: dict[str, Any], key: str, shape: tuple[int, ...] | None, where: str) -> NDArray[np.float64]:
    try:
        array = np.array(entry.get(key), dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{where}: \"{key}\" must be numbers") from None
    if shape is not None and array.shape != shape:
        raise InputError(f"{where}: \"{key}\" must have shape {shape}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InputError(f"{where}: \"{key}\" holds NaN, infinite or missing values")
    return array


@cache
def robot_calibration() -> GyroCalibration:
    """The calibration of the robot's own VG941-3D (module docstring), read once."""
    return load_calibration(ROBOT_CALIBRATION)
