"""The gyro tools of ch. 3: calibrate a simulated unit on the rotary stage (§3.6, Fig. 34), integrate a gyro log
to attitude (§3.4, Eq. 14-19, through the §3.5 interface), and list the Table 4 presets.

Commands ``rhex gyro calibrate``, ``rhex gyro integrate`` and ``rhex gyro presets`` (:data:`EXPERIMENTS`); they
have no robot and no output folder: each writes the files its settings name. Rates are rad/s inside; the
tables, the JSON printed and the attitude CSV speak degrees, each named so, as does ``--initial-rpy-deg``.
"""

from __future__ import annotations

import math
import dataclasses
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from rhex.errors import InputError
from rhex.estimation.calibration import AxisResiduals
from rhex.estimation.calibration_file import AXIS_NAMES, GyroCalibration, load_calibration, save_calibration
from rhex.estimation.gyro_interface import GyroInterface
from rhex.estimation.gyro_log import load_gyro_log
from rhex.estimation.integrators import integrate_direction_cosine, integrate_quaternion
from rhex.estimation.quaternions import (
    dcm_from_quaternion,
    euler_rpy_from_dcm,
    euler_rpy_from_quaternion,
    quaternion_from_euler_rpy,
)
from rhex.experiments.contract import Experiment, Progress, Result, register
from rhex.experiments.rotary_stage import calibrate_on_rotary_stage
from rhex.sensing.gyro import DEG, DEG_PER_HOUR, PRESETS, GyroSpec, GyroUnit, gyro_preset
from rhex.settings import Namer, Settings, setting
from rhex.tables import format_table, write_csv

CALIBRATION_COLUMNS = (
    "axis", "time shift (ms)", "samples fitted", "before rms (°/s)", "before max (°/s)", "after rms (°/s)", "after max (°/s)",
)
ATTITUDE_COLUMNS = ("time_s", "roll_deg", "pitch_deg", "yaw_deg", "q_x", "q_y", "q_z", "q_w")
PRESET_COLUMNS = (
    "gyro", "name", "range (°/s)", "ARW ((°/h)/√Hz)", "bias turn-on (°/s)", "bias wander (°/s)", "wander tau (s)",
    "scale err (%)", "nonlin (% FS)", "misalign (°)", "bandwidth (Hz)", "update (Hz)", "latency (ms)", "step (°/s)",
)
METHODS = {"quaternion": "quaternions (Eq. 17-19)", "dcm": "direction cosines (Eq. 14-16)"}
FIG34_GYRO = "vg941-3d"                # §3.5-3.6: the gyro calibrated for Fig. 34 is the Fizoptika VG941-3D
FIG34_SWEPT_RATE = 500.0 * DEG         # rad/s, §3.6: "varied from roughly -500 degree/s to 500 degrees/s"
# rad/s, §3.6: "rotated at 400 deg/s for one second, more than 40 degrees of error will be accumulated"
FIG34_ERROR_AT_RATE = (400.0 * DEG, 40.0 * DEG)


# ---- rhex gyro calibrate -------------------------------------------------------------------------------------

@dataclass(frozen=True)
class CalibrateSettings(Settings):
    """The unit to calibrate (§3.6) and the files the calibration goes to."""

    gyro: str | None = setting(None, "", f"preset: {', '.join(PRESETS)} (Table 4)", optional=True, required=True,
                               metavar="NAME")
    out: Path | None = setting(None, "", "calibration file to write (JSON, rad/s; none: not written)", optional=True,
                               required=True, output=True, metavar="FILE")
    figure: Path | None = setting(None, "", "also draw error against rate, before and after (PNG, as Fig. 34)",
                                  optional=True, output=True, metavar="FILE.png")
    unit_seed: int = setting(0, "", "which manufactured unit (misalignment, scale factors)", low=0, low_open=False)

    def check(self, name: Namer) -> None:
        if self.gyro is not None:
            _preset(name, "gyro", self.gyro)
        if self.figure is not None and self.figure.suffix.lower() != ".png":
            raise InputError(f"{name.of('figure')} {self.figure}: give a file name ending in .png")


def _preset(name: Namer, key: str, slug: str) -> GyroSpec:
    try:
        return gyro_preset(slug)
    except InputError as exc:
        raise InputError(f"{name.of(key)}: {exc}") from None


def calibrate(params: None, settings: CalibrateSettings, *, seed: int = 0, progress: Progress | None = None
              ) -> CalibrationResult:
    """Draw unit ``settings.unit_seed`` of the preset, sweep it on the rotary stage about each axis from about
    -FS to +FS and fit §3.6's calibration (time shift, rapid changes removed, 50 Hz Butterworth, degree-5
    polynomial); ``seed`` seeds the sweeps and the gyro noise."""
    if settings.gyro is None:
        raise InputError("gyro calibrate needs a gyro preset (gyro)")
    spec = gyro_preset(settings.gyro)
    unit = GyroUnit.draw(spec, unit_seed=settings.unit_seed)
    calibration, residuals = calibrate_on_rotary_stage(unit, rng=np.random.default_rng(seed))
    return CalibrationResult(spec=spec, unit_seed=settings.unit_seed, seed=seed, calibration=calibration,
                             residuals=residuals, out=settings.out, figure=settings.figure)


@dataclass
class CalibrationResult(Result):
    """A unit's calibration and its rate error before and after compensation per axis (§3.6, Fig. 34)."""

    spec: GyroSpec
    unit_seed: int
    seed: int
    calibration: GyroCalibration
    residuals: tuple[AxisResiduals, ...] = field(repr=False)
    out: Path | None           # the calibration file, written by write()
    figure: Path | None        # the Fig. 34 redrawn, drawn by figures()

    columns = CALIBRATION_COLUMNS

    def axes(self) -> list[dict[str, Any]]:
        """Per axis: the time shift (ms), samples fitted, and the rate error before and after (°/s)."""
        return [{"axis": AXIS_NAMES[fit.axis], "time_shift_ms": 1e3 * fit.time_shift_s, "samples_fitted": fit.samples_fitted,
                 "residual_before_rms_dps": fit.residual_before_rms_rad_s / DEG,
                 "residual_before_max_dps": fit.residual_before_max_rad_s / DEG,
                 "residual_after_rms_dps": fit.residual_after_rms_rad_s / DEG,
                 "residual_after_max_dps": fit.residual_after_max_rad_s / DEG}
                for fit in self.calibration.axes]

    def to_json(self) -> dict[str, Any]:
        mean, low, high = self.calibration.temperature_c
        return {"gyro": self.spec.slug, "unit_seed": self.unit_seed, "seed": self.seed,
                "calibration_file": None if self.out is None else str(self.out),
                "figure": None if self.figure is None else str(self.figure),
                "temperature_c": {"mean": mean, "min": low, "max": high}, "axes": self.axes()}

    def rows(self) -> list[dict[str, Any]]:
        return [dict(zip(CALIBRATION_COLUMNS, axis.values())) for axis in self.axes()]

    def report(self) -> str:
        title = f"{self.spec.name}, unit {self.unit_seed}: rate error before and after compensation (§3.6)"
        written = [str(p) for p in (self.out, self.figure) if p is not None]
        return format_table(self.rows(), self.columns, title=title) + ("\nwrote " + " and ".join(written) if written else "")

    def write(self, out: Path | None) -> list[Path]:
        if self.out is None:
            return []
        save_calibration(self.calibration, self.out)
        return [self.out]

    def figures(self, out: Path | None) -> list[Path]:
        if self.figure is None:
            return []
        from rhex.plotting.gyro import plot_calibration_residuals

        thesis = self.spec.slug == FIG34_GYRO
        cited = "Fig. 34 (redrawn)" if thesis else f"cf. Fig. 34 (the thesis's is the {gyro_preset(FIG34_GYRO).name})"
        plot_calibration_residuals(self.residuals, self.figure,
                                   title=f"{cited}: {self.spec.name} (unit {self.unit_seed}), rate error against rate",
                                   swept_rate=FIG34_SWEPT_RATE if thesis else None,
                                   error_at_rate=FIG34_ERROR_AT_RATE if thesis else None)
        return [self.figure]


# ---- rhex gyro integrate -------------------------------------------------------------------------------------

@dataclass(frozen=True)
class IntegrateSettings(Settings):
    """The log, the calibration it goes through (§3.5), the start attitude and the method (§3.4)."""

    log: Path | None = setting(None, "", "gyro log to integrate (CSV: time_s and rate_x/y/z columns with a unit suffix, "
                               "_dps or _radps)", optional=True, required=True, metavar="FILE.csv")
    out: Path | None = setting(None, "", "attitude CSV to write (none: not written)", optional=True, required=True,
                               output=True, metavar="FILE.csv")
    calibration: Path | None = setting(None, "", "calibration file from 'rhex gyro calibrate' (optional)",
                                       optional=True, metavar="FILE")
    initial_rpy: tuple[float, float, float] = setting(
        (0.0, 0.0, 0.0), "rad", "attitude at the first sample, roll, pitch and yaw (z-y'-x'' Euler angles)",
        low=-2 * math.pi, low_open=False, high=2 * math.pi, edge="deg", nargs=3, flag="--initial-rpy-deg", dest="initial_rpy_deg",
        metavar=("ROLL", "PITCH", "YAW"))
    method: str = setting("quaternion", "", "quaternion (Eq. 17-19, the thesis's choice) or direction cosines "
                          "(Eq. 14-16)", choices=tuple(METHODS))

    def check(self, name: Namer) -> None:
        if abs(self.initial_rpy[1]) > math.pi / 2:
            given = " ".join(name.show("initial_rpy", v) for v in self.initial_rpy)
            raise InputError(f"{name.of('initial_rpy')} {given}: pitch within ±90 degrees")
        if self.log is not None and self.out is not None and self.out.resolve() == self.log.resolve():
            raise InputError(f"{name.of('out')} {self.out} is the log itself; give another file")


def integrate(params: None, settings: IntegrateSettings, *, seed: int = 0, progress: Progress | None = None
              ) -> Integration:
    """The log's rates through the gyro interface (§3.5; none without a calibration file), integrated by
    quaternions (Eq. 17-19) or direction cosines (Eq. 14-16) from the initial attitude."""
    if settings.log is None:
        raise InputError("gyro integrate needs a gyro log (log)")
    log = load_gyro_log(settings.log)
    interface = (GyroInterface() if settings.calibration is None
                 else GyroInterface.from_calibration(load_calibration(settings.calibration)))
    rates = interface.correct(log.body_rate_rad_s)
    start = quaternion_from_euler_rpy(np.array(settings.initial_rpy, dtype=float))
    if settings.method == "quaternion":
        attitude = integrate_quaternion(rates[:-1], sample_period_s=np.diff(log.time_s), initial_quaternion_xyzw=start)
        rpy = euler_rpy_from_quaternion(attitude)
    else:
        dcm = integrate_direction_cosine(rates[:-1], sample_period_s=np.diff(log.time_s), initial_dcm=dcm_from_quaternion(start))
        rpy = euler_rpy_from_dcm(dcm)
        attitude = Rotation.from_matrix(dcm).as_quat()            # SciPy's order is scalar last, as Eq. 17
    return Integration(log=settings.log, out=settings.out, calibration=settings.calibration, method=settings.method,
                       time_s=log.time_s, rpy_rad=rpy, attitude_xyzw=attitude)


@dataclass
class Integration(Result):
    """The attitude at each log time: roll, pitch, yaw and the quaternion [x, y, z, w] (scalar last)."""

    log: Path
    out: Path | None           # the attitude CSV, written by write()
    calibration: Path | None
    method: str
    time_s: NDArray[np.float64] = field(repr=False)
    rpy_rad: NDArray[np.float64] = field(repr=False)         # (n, 3) z-y'-x'' Euler angles
    attitude_xyzw: NDArray[np.float64] = field(repr=False)   # (n, 4)

    columns = ATTITUDE_COLUMNS

    def to_json(self) -> dict[str, Any]:
        final = self.rpy_rad[-1] / DEG
        return {"log": str(self.log), "out": None if self.out is None else str(self.out),
                "calibration": None if self.calibration is None else str(self.calibration), "method": self.method,
                "samples": int(self.time_s.size), "duration_s": float(self.time_s[-1] - self.time_s[0]),
                "final_roll_deg": float(final[0]), "final_pitch_deg": float(final[1]), "final_yaw_deg": float(final[2])}

    def report(self) -> str:
        summary = self.to_json()
        return format_table([summary], list(summary),
                            title=f"Gyro log integrated by {METHODS[self.method]}; angles in degrees")

    def write(self, out: Path | None) -> list[Path]:
        if self.out is None:
            return []
        write_csv(self.out, self._attitude_rows(), ATTITUDE_COLUMNS)
        return [self.out]

    def _attitude_rows(self) -> Iterator[dict[str, float]]:
        """The attitude CSV's rows (angles in degrees), made one at a time as the writer asks for them."""
        for row in np.column_stack([self.time_s, self.rpy_rad / DEG, self.attitude_xyzw]):
            yield dict(zip(ATTITUDE_COLUMNS, row.tolist()))


# ---- rhex gyro presets ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class PresetSettings(Settings):
    """None: the presets are Table 4's."""


def presets(params: None, settings: PresetSettings = PresetSettings(), *, seed: int = 0,
            progress: Progress | None = None) -> Presets:
    """The Table 4 gyro presets."""
    return Presets(list(PRESETS.values()))


@dataclass
class Presets(Result):
    """The gyro presets and their error-model parameters: the table in degrees, the JSON (a list) in SI."""

    specs: list[GyroSpec]

    title = "Gyro presets (Table 4; update '-' = analog, sampled by the host ADC)"
    columns = PRESET_COLUMNS

    def to_json(self) -> list[dict[str, Any]]:
        return [dataclasses.asdict(spec) for spec in self.specs]

    def rows(self) -> list[dict[str, Any]]:
        return [dict(zip(PRESET_COLUMNS, (
            spec.slug, spec.name, spec.input_range_rad_s / DEG, spec.angle_random_walk_rad_s_per_sqrt_hz / DEG_PER_HOUR,
            spec.bias_turn_on_rad_s / DEG, spec.bias_instability_rad_s / DEG, spec.bias_correlation_time_s,
            100.0 * spec.scale_factor_error_std, 100.0 * spec.nonlinearity_of_full_scale, spec.misalignment_std_rad / DEG,
            spec.bandwidth_hz, spec.update_rate_hz, 1e3 * spec.latency_s, spec.quantisation_step_rad_s / DEG,
        ))) for spec in self.specs]


EXPERIMENTS = (
    register(Experiment(
        name="gyro calibrate",
        description="Sweep a simulated unit about each axis on the rotary stage from about -FS to +FS, then run §3.6's "
                    "pipeline (time shift, rapid changes removed, 50 Hz Butterworth, degree-5 fit). Writes the "
                    "calibration JSON (rad/s) and prints the rate error before and after (°/s), as Fig. 34.",
        settings=CalibrateSettings, run=calibrate, robot=False)),
    register(Experiment(
        name="gyro integrate",
        description="Integrate a gyro log by quaternions (Eq. 17-19) or direction cosines (Eq. 14-16), after the gyro "
                    "interface (§3.5) if a calibration file is given. The log needs time_s and rate_x/y/z columns with "
                    "a unit suffix, _dps (°/s) or _radps (rad/s). Writes time_s, roll/pitch/yaw in degrees (z-y'-x'' "
                    "Euler angles) and the quaternion [x, y, z, w] (scalar last) at each log time.",
        settings=IntegrateSettings, run=integrate, robot=False, seed=False)),
    register(Experiment(
        name="gyro presets",
        description="The gyro presets and their error-model parameters (table in degrees; JSON in SI units).",
        settings=PresetSettings, run=presets, robot=False, seed=False)),
)
