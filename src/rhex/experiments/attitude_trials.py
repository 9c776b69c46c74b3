"""§3.7's attitude-estimator trials, simulated, for every Table 4 gyro, with and without calibration, and fused.

The thesis (§3.7): "ten one-minute trials of pronking and one ten-minute
trial. During each trial the robot would begin from a known orientation,
pronk around the room ..., and was then returned to its original
orientation. Change in inertially-measured orientation on the yaw and pitch
axes was recorded at the end of each trial" (Table 5: pitch 1.3° and yaw
2.9° RMS over one minute; 3.1° and 3.1° over ten). The target: "a maximum of
3 degrees drift in one minute" (§3.7, §3.3 requirement 2).

Here a trial is one 3D simulation (:func:`room_trial_logs`): the robot stands
still for ``rest_s`` (it settles on its springs, then §3.3's one-second bias
average), then moves under the caller's controller. The simulation knows the
true attitude at every instant, so each estimate is compared with it
throughout (the maximum error) and at the end (the final error, Table 5's
number; the thesis could only look at the end). All trials are simulated
once; every gyro then measures the same motions. For each gyro, one unit
(``unit_seed``) is drawn and calibrated once on the rotary stage (§3.6), and
each trial powers it up anew (a new turn-on bias and noise). The variants:

* ``uncalibrated``: the reported rates as they come (no decoupling matrix, no
  error polynomial);
* ``calibrated``: through the gyro interface of §3.5 (decoupling, then the
  §3.6 polynomial);
* ``fusion``: the calibrated rates fused with the accelerometer by the
  error-state Kalman filter of :mod:`rhex.estimation.fusion`.

Each removes the bias averaged at rest (§3.3) and starts from the true
initial attitude (the "known orientation"). Errors are estimated minus true
roll, pitch and yaw (z-y'-x'' Euler angles, wrapped to ±180°), and the tilt
(the angle between the estimated and true vertical); Table 5's figure is the
RMS over trials of the final error. A "reference" row
integrates the true rates: the floor set by the log's 1 ms sampling.

Why a variant fails the 3°-per-minute target is found by removing one error
source of the gyro model at a time (range, bias, scale/nonlinearity/axes,
bandwidth/sampling/latency, noise/quantisation; for the fusion also the
accelerometer's errors) and re-running the short trials with the same draws:
a source counts as a reason when removing it halves that axis's RMS error.
Range saturation is also read straight off the true rates.

Angles are radians inside; the result reports degrees, in keys ending in
``_deg`` or ``_dps``. Command: ``rhex attitude-trials`` (:data:`EXPERIMENT`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rhex.control import Controller, HoldPosture, RestThenMove
from rhex.control.pronk import PronkController, RoomCircuit
from rhex.control.schedule import START_TIME
from rhex.control.tripod import TripodWalk
from rhex.errors import InputError
from rhex.estimation.bias import RestSettings, rest_bias
from rhex.estimation.fusion import FusionSettings, fuse
from rhex.estimation.gyro_interface import GyroInterface
from rhex.estimation.integrators import integrate_quaternion
from rhex.estimation.quaternions import dcm_from_quaternion, euler_rpy_from_quaternion
from rhex.experiments.contract import Experiment, Progress, Result, register
from rhex.experiments.rotary_stage import calibrate_on_rotary_stage
from rhex.experiments.statistics import rms
from rhex.params import LEG_SETS, RobotParams, on_leg_set
from rhex.sensing.accelerometer import ACCELEROMETER_PRESETS, STANDARD_GRAVITY, AccelerometerUnit, accelerometer_preset
from rhex.sensing.gyro import DEG, PRESETS, GyroSpec, GyroUnit, gyro_preset
from rhex.settings import Namer, Settings, setting
from rhex.simulation import BATCH, Run, RunLog, run_batch
from rhex.tables import format_table

VARIANTS = ("uncalibrated", "calibrated", "fusion")
LENGTHS = ("short", "long")
AXES = ("roll", "pitch", "yaw")
MEASURES = AXES + ("tilt",)   # the columns of attitude_errors
TABLE5 = {  # §3.7, Table 5: RMS over trials of the final error
    "short": {"duration_s": 60.0, "trials": 10, "pitch_rms_deg": 1.3, "yaw_rms_deg": 2.9},
    "long": {"duration_s": 600.0, "trials": 1, "pitch_rms_deg": 3.1, "yaw_rms_deg": 3.1},
}
SPEC_DEG_PER_MINUTE = 3.0   # §3.7 "a maximum of 3 degrees drift in one minute"; §3.3 requirement 2
BIAS_SPEC_RAD_S = 0.05 * DEG  # §3.3 requirement 2a "bias rate stability (< 0.05 deg/s error)"
REST_S = 2.0                # chosen: 0.5 s to settle on the springs, then §3.3's one second of averaging, with margin
STOP_MARGIN_S = 2.0         # chosen: gaits stop this long before a trial's end (land 0.4 s, then stand a gravity window)
ENVELOPE_S = 1.0            # chosen: error-growth curves keep each second's largest error (a gait's swings inside it)
HALVING = 0.5               # chosen: a source is a reason when removing it leaves at most half the error
SOURCES = ("range", "bias", "scale", "dynamics", "noise", "accelerometer")
MAX_TRIALS = 100            # chosen
MAX_DURATION_S = 3600.0     # chosen

MotionFactory = Callable[[RobotParams, float, int], Controller]
"""(params, motion duration s, trial seed) -> the controller that moves the robot after the rest."""


def _stand(params: RobotParams, duration_s: float, seed: int) -> Controller:
    return HoldPosture()


def _pronk(params: RobotParams, duration_s: float, seed: int) -> Controller:
    return PronkController(params, stop_time=duration_s - STOP_MARGIN_S)


def _tripod(params: RobotParams, duration_s: float, seed: int) -> Controller:
    return TripodWalk(params, stop_time=duration_s - STOP_MARGIN_S)


def _pronk_room(params: RobotParams, duration_s: float, seed: int) -> Controller:
    return RoomCircuit(params, stop_time=duration_s - STOP_MARGIN_S)


MOTIONS: dict[str, tuple[MotionFactory, str]] = {
    "pronk-room": (_pronk_room, "pronk around the room (§3.7): straight runs and turns right and left, "
                                "stopping 2 s before the end"),
    "pronk": (_pronk, "pronk straight ahead with the Table 7 gait, stopping 2 s before the end"),
    "stand": (_stand, "stand still throughout (bias and noise only)"),
    "tripod": (_tripod, "walk the alternating tripod (RHexLib gait), stopping 2 s before the end"),
}


def room_trial_logs(params: RobotParams, duration_s: float, seeds: Sequence[int], *, controller_factory: MotionFactory,
                    rest_s: float = REST_S, workers: int = 1,
                    progress: Callable[[float], None] | None = None) -> list[RunLog]:
    """§3.7 trials on the 3D model, one per seed, simulated as one batch: ``rest_s`` standing still, then
    ``duration_s`` of the factory's controller.

    A trial's seed seeds its simulation's sensor noise and is passed to the factory
    (for a seeded route, say). Each log is ``rest_s + duration_s`` long.
    """
    runs = [Run(RestThenMove(controller_factory(params, duration_s, seed), rest_s), rest_s + duration_s, seed=seed)
            for seed in seeds]
    return run_batch(params, "3d", runs, workers=workers, progress=progress)


@dataclass(frozen=True, eq=False)
class TrialTruth:
    """What a trial's estimators are measured against, from a 3D run log (SI, body axes).

    MuJoCo computes sensors at the start of a physics step, so the log's IMU
    row k+1 was sensed half a control period before t_(k+1): the middle of
    [t_k, t_(k+1)]. Row k here is therefore the log's row k+1, the rate over
    that period: integrating the true rates so stays within 0.07° of the true
    attitude over a minute of the Table 7 pronk, against 0.24° with row k.
    """

    body_rate_rad_s: NDArray[np.float64] = field(repr=False)      # (N, 3), over [t_k, t_(k+1))
    specific_force_m_s2: NDArray[np.float64] = field(repr=False)  # (N, 3), at the same instants
    attitude_xyzw: NDArray[np.float64] = field(repr=False)        # (N + 1, 4), scalar last, body-to-nav, t_0 … t_N
    sample_period_s: float
    complete: bool

    @classmethod
    def from_log(cls, log: RunLog) -> TrialTruth:
        """The truth of a 3D log; MuJoCo's scalar-first (w, x, y, z) attitude becomes scalar-last [x, y, z, w]."""
        if log.robot.kind.planar:
            raise ValueError(f"attitude trials need a 3D run log, not a {log.robot.kind.name!r} one")
        if log.n < 2:
            raise ValueError("the run log holds fewer than two samples")
        wxyz, rate, force = log.attitude_quaternion, log.body_rate, log.specific_force
        return cls(
            # the log's IMU row k is sensed at t_k: the mean of rows k and k+1 stands for [t_k, t_(k+1))
            body_rate_rad_s=0.5 * (rate[:-1] + rate[1:]),
            specific_force_m_s2=0.5 * (force[:-1] + force[1:]),
            attitude_xyzw=np.column_stack([wxyz[:, 1:4], wxyz[:, 0]]),
            sample_period_s=log.period,
            complete=log.complete,
        )


@dataclass(frozen=True)
class AttitudeTrialSettings(Settings):
    """The trials of §3.7, the motion, the gyros evaluated and the sensors' identities."""

    gyro: str = setting("all", "", f"gyro preset ({', '.join(PRESETS)}), several separated by commas, or all (Table 4)",
                        metavar="NAME|all")
    trials: int = setting(10, "", "number of short trials (§3.7: ten one-minute trials)", low=1, low_open=False,
                          high=MAX_TRIALS, metavar="N")
    duration_short: float = setting(60.0, "s", "motion time of a short trial (§3.7)", high=MAX_DURATION_S)
    long_trials: int = setting(1, "", "number of long trials (§3.7: one ten-minute trial)", low=1, low_open=False,
                               high=MAX_TRIALS, cli=False)
    duration_long: float = setting(600.0, "s", "motion time of a long trial (§3.7)", high=MAX_DURATION_S)
    rest: float = setting(REST_S, "s", "standing still before the motion (chosen: 0.5 s to settle on the springs, then "
                          "§3.3's one-second bias average, with margin)", low=RestSettings.min_window_s, low_open=False,
                          high=60.0, cli=False)
    controller: str = setting("pronk-room", "", "the motion after the rest; "
                              + "; ".join(f"{k}: {v[1]}" for k, v in MOTIONS.items()), choices=tuple(sorted(MOTIONS)))
    accelerometer: str = setting("mems-10g", "", f"accelerometer preset for the fusion ({', '.join(ACCELEROMETER_PRESETS)})",
                                 metavar="NAME")
    unit_seed: int = setting(0, "", "which manufactured gyro and accelerometer units", low=0, low_open=False)
    legs: str | None = setting(None, "", "leg set (default: four-bar, RHex's pronking legs, for the pronking motions; "
                               "radial for stand and tripod); --params and --set apply on top", choices=tuple(LEG_SETS),
                               optional=True)

    def check(self, name: Namer) -> None:
        shortest = STOP_MARGIN_S + START_TIME          # a gait starts after START_TIME, stops STOP_MARGIN_S early
        for key in ("duration_short", "duration_long"):
            if self.controller != "stand" and getattr(self, key) <= shortest:
                raise InputError(f"{name.of(key)} = {name.show(key, getattr(self, key))} is too short for the "
                                 f"{self.controller} motion to move; allowed: more than {shortest:g} s")
        try:
            self.gyros()
        except InputError as exc:
            raise InputError(f"{name.of('gyro')}: {exc}") from None
        try:
            accelerometer_preset(self.accelerometer)
        except InputError as exc:
            raise InputError(f"{name.of('accelerometer')}: {exc}") from None

    def gyros(self) -> list[str]:
        """The preset slugs ``gyro`` names: every Table 4 gyro for "all"."""
        if self.gyro.strip().lower() == "all":
            return list(PRESETS)
        return list(dict.fromkeys(gyro_preset(name).slug for name in self.gyro.split(",")))

    def leg_set(self) -> str:
        """``legs``, or by default the four-bar legs for the pronking motions and the radial ones otherwise."""
        return self.legs or ("four-bar" if self.controller.startswith("pronk") else "radial")

    def spec_limit_deg(self) -> float:
        """The §3.7 target scaled to the short trial's length: 3° per minute of motion."""
        return SPEC_DEG_PER_MINUTE * self.duration_short / 60.0


@dataclass(frozen=True, eq=False)
class _Sensors:
    """One gyro unit, its calibration, the accelerometer unit, and how they are read in a trial."""

    unit: GyroUnit
    calibrated: GyroInterface
    accelerometer: AccelerometerUnit
    fusion: FusionSettings
    rest: RestSettings


def _estimates(truth: TrialTruth, sensors: _Sensors, force: NDArray[np.float64], gyro_seed: Sequence[int],
               *, unit: GyroUnit | None = None, interface: GyroInterface | None = None
               ) -> tuple[dict[str, NDArray[np.float64]], float]:
    """Attitude histories (N + 1, 4, [x, y, z, w]) of the three variants, and the fusion's gravity acceptance."""
    unit = sensors.unit if unit is None else unit
    calibrated = sensors.calibrated if interface is None else interface
    dt = truth.sample_period_s
    raw = unit.measure(truth.body_rate_rad_s, sample_rate_hz=1.0 / dt, rng=np.random.default_rng(list(gyro_seed)))
    out: dict[str, NDArray[np.float64]] = {}
    start = truth.attitude_xyzw[0]
    corrected = {"uncalibrated": GyroInterface().correct(raw), "calibrated": calibrated.correct(raw)}
    biases = {variant: rest_bias(rates, force, sample_rate_hz=1.0 / dt, gravity_m_s2=sensors.fusion.gravity_m_s2,
                                 settings=sensors.rest)
              for variant, rates in corrected.items()}
    for variant, rates in corrected.items():
        out[variant] = integrate_quaternion(rates - biases[variant].bias_rad_s, sample_period_s=dt, initial_quaternion_xyzw=start)
    bias = biases["calibrated"]
    settings = dataclasses.replace(sensors.fusion, initial_bias_std_rad_s=float(max(np.max(bias.standard_error_rad_s), 1e-6)))
    fused = fuse(corrected["calibrated"], force, sample_period_s=dt, settings=settings, initial_quaternion_xyzw=start,
                 initial_bias_rad_s=bias.bias_rad_s)
    out["fusion"] = fused.attitude_xyzw
    return out, fused.acceptance


def attitude_errors(estimate_xyzw: NDArray[np.float64], truth_xyzw: NDArray[np.float64]) -> NDArray[np.float64]:
    """Estimated minus true [roll, pitch, yaw, tilt] (rad) of scalar-last attitudes, row by row.

    Roll, pitch and yaw are Euler-angle differences wrapped to ±π (Table 5's
    quantities; an estimate that passes 90° of pitch flips roll and yaw by
    180°). Tilt is the angle between the estimated and true vertical, in [0, π],
    free of any axis convention.
    """
    difference = euler_rpy_from_quaternion(estimate_xyzw) - euler_rpy_from_quaternion(truth_xyzw)
    up_estimate = dcm_from_quaternion(estimate_xyzw)[..., 2, :]
    up_true = dcm_from_quaternion(truth_xyzw)[..., 2, :]
    tilt = np.arctan2(np.linalg.norm(np.cross(up_estimate, up_true), axis=-1), np.einsum("...i,...i->...", up_estimate, up_true))
    return np.column_stack([(difference + math.pi) % (2.0 * math.pi) - math.pi, tilt])


@dataclass(frozen=True)
class _UnclippedSpec(GyroSpec):
    """A gyro that never saturates, its nonlinearity still scaled to the real range (the range ablation)."""

    nonlinearity_range_rad_s: float = 1.0

    @property
    def nonlinearity_coefficients(self) -> NDArray[np.float64]:
        real = {f.name: getattr(self, f.name) for f in dataclasses.fields(GyroSpec)}
        return dataclasses.replace(GyroSpec(**real), input_range_rad_s=self.nonlinearity_range_rad_s).nonlinearity_coefficients


def _without(unit: GyroUnit, calibrated: GyroInterface, source: str, sample_rate_hz: float) -> tuple[GyroUnit, GyroInterface]:
    """The unit with one error source removed (and the interface that then fits it)."""
    spec = unit.spec
    axes, scale = unit.misalignment_matrix, unit.scale_factor_errors
    if source == "range":
        real = {f.name: getattr(spec, f.name) for f in dataclasses.fields(GyroSpec)}
        spec = _UnclippedSpec(**(real | {"input_range_rad_s": math.inf}), nonlinearity_range_rad_s=spec.input_range_rad_s)
    elif source == "bias":
        spec = dataclasses.replace(spec, bias_turn_on_rad_s=0.0, bias_instability_rad_s=0.0)
    elif source == "noise":
        spec = dataclasses.replace(spec, angle_random_walk_rad_s_per_sqrt_hz=0.0, quantisation_step_rad_s=1e-12)
    elif source == "dynamics":
        spec = dataclasses.replace(spec, bandwidth_hz=100.0 * sample_rate_hz, update_rate_hz=None, latency_s=0.0)
    elif source == "scale":
        spec = dataclasses.replace(spec, nonlinearity_of_full_scale=0.0)
        axes, scale = np.eye(3), np.zeros(3)
        calibrated = GyroInterface()
    return GyroUnit(spec=spec, unit_seed=unit.unit_seed, misalignment_matrix=axes, scale_factor_errors=scale), calibrated


def _envelope(errors: NDArray[np.float64], sample_period_s: float) -> NDArray[np.float64]:
    """Largest |error| (rad) of each ENVELOPE_S block after t_0, per column."""
    size = max(1, round(ENVELOPE_S / sample_period_s))
    blocks = (errors.shape[0] - 1) // size
    return np.abs(errors[1 : 1 + blocks * size]).reshape(blocks, size, -1).max(axis=1)


def _length_summary(finals: NDArray[np.float64], maxima: NDArray[np.float64], duration_s: float) -> dict:
    """Table 5's statistics of one variant over one trial length; ``finals``/``maxima`` are (trials, 4) rad."""
    summary: dict = {"duration_s": duration_s, "trials": int(finals.shape[0])}
    for i, axis in enumerate(MEASURES):
        summary[f"{axis}_rms_deg"] = rms(finals[:, i]) / DEG
        summary[f"{axis}_mean_deg"] = float(np.mean(finals[:, i])) / DEG
        summary[f"{axis}_max_deg"] = float(np.max(maxima[:, i])) / DEG
    summary["final_roll_pitch_yaw_tilt_deg"] = (finals / DEG).tolist()
    return summary


def _saturation(truths: Sequence[TrialTruth], range_rad_s: float) -> dict:
    """How often the true body rates exceed the gyro's range (the gyro would clip there)."""
    rates = np.concatenate([t.body_rate_rad_s for t in truths])
    over = np.abs(rates) > range_rad_s
    return {"range_dps": range_rad_s / DEG, "fraction": float(np.any(over, axis=1).mean()),
            "fraction_by_axis": over.mean(axis=0).tolist(), "peak_dps": (np.abs(rates).max(axis=0) / DEG).tolist()}


def _source_detail(source: str, sensors: _Sensors, saturation: dict, calibration_rms_rad_s: float, variant: str) -> str:
    spec = sensors.unit.spec
    if source == "range":
        axis = AXES[int(np.argmax(saturation["peak_dps"]))]
        return (f"range: the true rates exceed ±{saturation['range_dps']:.0f} °/s on {100 * saturation['fraction']:.1f} % "
                f"of samples (peak {max(saturation['peak_dps']):.0f} °/s in {axis}); the gyro clips there")
    if source == "bias":
        return (f"bias: wander σ {spec.bias_instability_rad_s / DEG:.3g} °/s (τ {spec.bias_correlation_time_s:g} s) after "
                f"the rest average removed the turn-on bias (σ {spec.bias_turn_on_rad_s / DEG:.3g} °/s; "
                f"§3.3 asks < {BIAS_SPEC_RAD_S / DEG:g} °/s)")
    if source == "scale":
        left = ("uncompensated" if variant == "uncalibrated"
                else f"after the rotary-stage fit the rate error is {calibration_rms_rad_s / DEG:.3g} °/s rms")
        return (f"scale and nonlinearity: scale factor σ {100 * spec.scale_factor_error_std:.2g} %, nonlinearity "
                f"{100 * spec.nonlinearity_of_full_scale:.2g} % FS, axes σ {spec.misalignment_std_rad / DEG:.2g}°; {left}")
    if source == "dynamics":
        update = "analog" if spec.update_rate_hz is None else f"{spec.update_rate_hz:g} Hz updates"
        return (f"dynamics: {spec.bandwidth_hz:g} Hz bandwidth, {update}, {1e3 * spec.latency_s:.1f} ms latency "
                f"against the gait's rates")
    if source == "noise":
        rest_error = spec.angle_random_walk_rad_s_per_sqrt_hz / math.sqrt(sensors.rest.window_s)
        return (f"noise: angle random walk {spec.angle_random_walk_rad_s_per_sqrt_hz / DEG:.3g} °/s/√Hz (output step "
                f"{spec.quantisation_step_rad_s / DEG:.2g} °/s), which also leaves the {sensors.rest.window_s:g} s rest "
                f"average of the bias off by ±{rest_error / DEG:.3g} °/s (§3.3 asks < {BIAS_SPEC_RAD_S / DEG:g} °/s)")
    accel = sensors.accelerometer.spec
    return (f"accelerometer: bias σ {accel.bias_turn_on_m_s2 / STANDARD_GRAVITY * 1e3:.3g} mg, scale σ "
            f"{100 * accel.scale_factor_error_std:.2g} %, axes σ {accel.misalignment_std_rad / DEG:.2g}°")


def attitude_trials(params: RobotParams, settings: AttitudeTrialSettings = AttitudeTrialSettings(), *, seed: int = 0,
                    progress: Progress | None = None, workers: int = 1) -> AttitudeTrials:
    """Simulate the trials of ``settings.controller``'s motion once, on ``params`` moved onto
    ``settings.leg_set()`` (:func:`rhex.params.on_leg_set`), then evaluate every gyro of
    ``settings.gyros()`` on them; ``seed`` seeds the trials, power-ups, noise and calibration sweeps.
    ``progress`` counts the simulated trials and the gyros evaluated."""
    params = on_leg_set(params, settings.leg_set())
    motion = MOTIONS[settings.controller][0]
    specs = [gyro_preset(slug) for slug in settings.gyros()]
    accel_unit = AccelerometerUnit.draw(accelerometer_preset(settings.accelerometer), unit_seed=settings.unit_seed)
    counts = {"short": settings.trials, "long": settings.long_trials}
    durations = {"short": settings.duration_short, "long": settings.duration_long}
    steps, total = 0, settings.trials + settings.long_trials + len(specs)
    truths: dict[str, list[TrialTruth]] = {length: [] for length in LENGTHS}
    trial_rows: dict[str, list[dict]] = {length: [] for length in LENGTHS}
    for li, length in enumerate(LENGTHS):
        seeds = [seed * 100_000 + li * 10_000 + i for i in range(counts[length])]
        logs = []
        for first in range(0, len(seeds), BATCH):
            batch = seeds[first:first + BATCH]
            report = None if progress is None else (lambda done, before=steps + first, n=len(batch):
                                                    progress(before + done * n, total))
            logs.extend(room_trial_logs(params, durations[length], batch, controller_factory=motion,
                                        rest_s=settings.rest, workers=workers, progress=report))
        for i, (trial_seed, log) in enumerate(zip(seeds, logs)):
            truth = TrialTruth.from_log(log)
            truths[length].append(truth)
            pose = log.body_pose()
            trial_rows[length].append({
                "trial": i + 1, "seed": trial_seed, "duration_s": durations[length], "complete": truth.complete,
                "failure": None if log.failure is None else str(log.failure),
                "peak_rate_dps": (np.abs(truth.body_rate_rad_s).max(axis=0) / DEG).tolist(),
                "peak_specific_force_g": float(np.linalg.norm(truth.specific_force_m_s2, axis=1).max() / params.sim.gravity),
                "distance_m": float(np.hypot(pose["x_m"][-1] - pose["x_m"][0], pose["y_m"][-1] - pose["y_m"][0])),
            })
            steps += 1
    # Random streams: [seed, 1, length, trial, gyro] gyro power-ups, [seed, 2, length, trial] accelerometer,
    # [seed, 3, unit, gyro] calibration sweeps.
    forces = {length: [accel_unit.measure(t.specific_force_m_s2, sample_rate_hz=1.0 / t.sample_period_s,
                                          rng=np.random.default_rng([seed, 2, li, i]))
                       for i, t in enumerate(truths[length])]
              for li, length in enumerate(LENGTHS)}

    reference = {}
    for length in LENGTHS:
        if truths[length]:
            errors = [attitude_errors(integrate_quaternion(t.body_rate_rad_s, sample_period_s=t.sample_period_s,
                                                           initial_quaternion_xyzw=t.attitude_xyzw[0]), t.attitude_xyzw)
                      for t in truths[length]]
            reference[length] = _length_summary(np.array([e[-1] for e in errors]),
                                                np.array([np.abs(e).max(axis=0) for e in errors]), durations[length])

    limit = settings.spec_limit_deg() * DEG
    results: dict[str, dict] = {}
    curves: dict[str, dict] = {}
    for spec in specs:
        gi = list(PRESETS).index(spec.slug)   # the gyro's own random stream, whichever others are evaluated
        unit = GyroUnit.draw(spec, unit_seed=settings.unit_seed)
        calibration, _ = calibrate_on_rotary_stage(unit, rng=np.random.default_rng([seed, 3, settings.unit_seed, gi]))
        sensors = _Sensors(unit=unit, calibrated=GyroInterface.from_calibration(calibration), accelerometer=accel_unit,
                           fusion=FusionSettings.for_sensors(spec, accel_unit.spec, gravity_m_s2=params.sim.gravity),
                           rest=RestSettings(search_s=settings.rest))
        calibration_rms = rms([fit.residual_after_rms_rad_s for fit in calibration.axes])
        gyro_result: dict = {"name": spec.name, "unit_seed": settings.unit_seed,
                             "calibration_residual_rms_dps": calibration_rms / DEG, "saturation": {}}
        finals: dict[str, dict[str, list]] = {v: {length: [] for length in LENGTHS} for v in VARIANTS}
        maxima: dict[str, dict[str, list]] = {v: {length: [] for length in LENGTHS} for v in VARIANTS}
        acceptance: dict[str, list[float]] = {length: [] for length in LENGTHS}
        curves[spec.slug] = {}
        for li, length in enumerate(LENGTHS):
            if not truths[length]:
                continue
            gyro_result["saturation"][length] = _saturation(truths[length], spec.input_range_rad_s)
            for i, truth in enumerate(truths[length]):
                estimates, accepted = _estimates(truth, sensors, forces[length][i], (seed, 1, li, i, gi))
                acceptance[length].append(accepted)
                for variant in VARIANTS:
                    errors = attitude_errors(estimates[variant], truth.attitude_xyzw)
                    finals[variant][length].append(errors[-1])
                    maxima[variant][length].append(np.abs(errors).max(axis=0))
                    if i == 0:
                        curves[spec.slug].setdefault(length, {})[variant] = _envelope(errors, truth.sample_period_s)
                if i == 0:
                    blocks = curves[spec.slug][length]["uncalibrated"].shape[0]
                    curves[spec.slug][length]["time_s"] = (np.arange(blocks) + 1) * ENVELOPE_S
        for variant in VARIANTS:
            entry: dict = {length: _length_summary(np.array(finals[variant][length]), np.array(maxima[variant][length]),
                                                   durations[length])
                           for length in LENGTHS if truths[length]}
            if variant == "fusion":
                for length, summary in entry.items():
                    summary["gravity_acceptance"] = float(np.mean(acceptance[length]))
            gyro_result[variant] = entry
        _add_failure_reasons(gyro_result, truths["short"], forces["short"], sensors, calibration_rms, limit,
                             lambda i, gi=gi: (seed, 1, 0, i, gi))
        results[spec.slug] = gyro_result
        steps += 1
        if progress is not None:
            progress(steps, total)
    return AttitudeTrials(settings=settings, seed=seed, trials=trial_rows, reference=reference, gyros=results,
                          curves=curves)


YAW_NOTE = "yaw is unobservable from gravity; without a magnetometer the fusion's yaw drifts as the calibrated integration's does"
COLUMNS = (("gyro", "variant") + tuple(f"{axis}_{length}_rms_deg" for length in LENGTHS for axis in ("pitch", "yaw", "roll", "tilt"))
           + ("pitch_long_max_deg", "meets_spec", "failure_reasons"))


@dataclass
class AttitudeTrials(Result):
    """Per gyro and variant, Table 5's statistics over the short and long trials and why a variant misses §3.7's
    target; the trials themselves, the true-rate reference, and the error-growth curves of the figure."""

    settings: AttitudeTrialSettings
    seed: int
    trials: dict[str, list[dict]]        # per length, one row per simulated trial
    reference: dict[str, dict]           # per length, the true rates integrated
    gyros: dict[str, dict]               # per gyro slug: its variants' statistics, saturation and calibration
    curves: dict[str, dict] = field(repr=False)   # per gyro and length: each second's largest error, rad

    stem = "attitude_trials"
    title = "Attitude trials (§3.7, Table 5)"
    columns = COLUMNS

    def to_json(self) -> dict:
        s = self.settings
        return {
            "motion": s.controller,
            "settings": {"trials": s.trials, "short_s": s.duration_short, "long_trials": s.long_trials,
                         "long_s": s.duration_long, "rest_s": s.rest, "unit_seed": s.unit_seed, "seed": self.seed,
                         "accelerometer": accelerometer_preset(s.accelerometer).slug},
            "spec_limit_deg": s.spec_limit_deg(),
            "thesis_table5": TABLE5,
            "trials": self.trials,
            "reference": self.reference,
            "gyros": self.gyros,
            "yaw_note": YAW_NOTE,
        }

    def rows(self) -> list[dict]:
        """One row per gyro and variant: the RMS final errors (deg), the long trial's largest pitch error, the verdict."""
        rows = []
        for slug, gyro in self.gyros.items():
            for variant in VARIANTS:
                entry = gyro[variant]
                row = {"gyro": slug, "variant": variant, "meets_spec": entry["meets_spec"],
                       "failure_reasons": " | ".join(entry["failure_reasons"])}
                for length in LENGTHS:
                    for axis in MEASURES:
                        row[f"{axis}_{length}_rms_deg"] = entry[length][f"{axis}_rms_deg"]
                row["pitch_long_max_deg"] = entry["long"]["pitch_max_deg"]
                rows.append(row)
        return rows

    def report(self) -> str:
        s = self.settings
        short, long = f"{s.duration_short:g} s", f"{s.duration_long:g} s"
        title = (f"Attitude trials ({s.controller}; {s.trials} x {short} and {s.long_trials} x {long}): RMS over trials "
                 f"of the final error (deg); short/long = {short}/{long}")
        rows = self.rows()
        lines = [format_table(rows, COLUMNS[:-1], title=title),
                 f"Table 5 (VG941-3D, pronking): pitch {TABLE5['short']['pitch_rms_deg']} / yaw {TABLE5['short']['yaw_rms_deg']} "
                 f"deg over 1 min, {TABLE5['long']['pitch_rms_deg']} / {TABLE5['long']['yaw_rms_deg']} deg over 10 min. True "
                 "rates integrated: " + ", ".join(f"{length} pitch {self.reference[length]['pitch_rms_deg']:.3f} deg"
                                                  for length in LENGTHS),
                 f"target: {s.spec_limit_deg():.3g} deg over {short} (§3.7: 3 deg per minute). {YAW_NOTE}."]
        lines += [f"  {row['gyro']} {row['variant']}: {reason}"
                  for row in rows for reason in (row["failure_reasons"].split(" | ") if row["failure_reasons"] else [])]
        return "\n".join(lines)

    def figures(self, out: Path | None) -> list[Path]:
        if out is None:
            return []
        from rhex.plotting.attitude import plot_error_growth

        path = out / "error_growth.png"
        plot_error_growth(self.curves, path, variants=VARIANTS, axis_names=AXES, spec_deg=SPEC_DEG_PER_MINUTE,
                          envelope_s=ENVELOPE_S, table5=TABLE5,
                          title=f"cf. Table 5: attitude error growth, {self.settings.controller}, "
                                f"{self.settings.duration_long:g} s trial")
        return [path]


def _add_failure_reasons(gyro_result: dict, truths: Sequence[TrialTruth], forces: Sequence[NDArray[np.float64]],
                         sensors: _Sensors, calibration_rms: float, limit_rad: float,
                         gyro_seed: Callable[[int], tuple[int, ...]]) -> None:
    """Set ``meets_spec`` and ``failure_reasons`` on each variant from the short trials, removing one source at a time.

    ``gyro_seed(i)`` is the seed of short trial i's gyro power-up, so each run repeats the original draws.
    """
    failing = {variant: [axis for axis in AXES if gyro_result[variant].get("short", {}).get(f"{axis}_rms_deg", 0.0)
                         > limit_rad / DEG] for variant in VARIANTS}
    for variant in VARIANTS:
        gyro_result[variant]["meets_spec"] = not failing[variant] if truths else None
        gyro_result[variant]["failure_reasons"] = []
    if not truths or not any(failing.values()):
        return
    dt = truths[0].sample_period_s
    saturation = gyro_result["saturation"]["short"]
    without: dict[str, dict[str, NDArray[np.float64]]] = {}
    for source in SOURCES:
        finals: dict[str, list] = {v: [] for v in VARIANTS}
        for i, truth in enumerate(truths):
            if source == "accelerometer":
                estimates, _ = _estimates(truth, sensors, truth.specific_force_m_s2, gyro_seed(i))
            else:
                unit, interface = _without(sensors.unit, sensors.calibrated, source, 1.0 / dt)
                estimates, _ = _estimates(truth, sensors, forces[i], gyro_seed(i), unit=unit, interface=interface)
            for variant in VARIANTS:
                finals[variant].append(attitude_errors(estimates[variant][-1:], truth.attitude_xyzw[-1:])[0])
        without[source] = {v: rms(finals[v], axis=0) for v in VARIANTS}
    for variant, axes in failing.items():
        reasons = []
        for axis in axes:
            a = AXES.index(axis)
            now = gyro_result[variant]["short"][f"{axis}_rms_deg"]
            ranked = sorted((without[s][variant][a] / DEG, s) for s in SOURCES if s != "accelerometer" or variant == "fusion")
            chosen = [(left, s) for left, s in ranked if left <= HALVING * now]
            for left, source in chosen:
                reasons.append(f"{axis} {now:.2f}° ({left:.2f}° without it): "
                               + _source_detail(source, sensors, saturation, calibration_rms, variant))
            if not chosen:
                left, source = ranked[0]
                reasons.append(f"{axis} {now:.2f}°: no single source halves it; the largest, removed, leaves {left:.2f}°: "
                               + _source_detail(source, sensors, saturation, calibration_rms, variant))
            if variant == "fusion" and axis == "yaw":
                reasons.append("yaw: unobservable from gravity (no magnetometer), so the fusion cannot correct it")
        gyro_result[variant]["failure_reasons"] = reasons


EXPERIMENT = register(Experiment(
    name="attitude-trials",
    description="Simulate the §3.7 trials on the 3D model (a rest, then the chosen motion; ten one-minute trials and "
                "one ten-minute trial by default) and estimate the attitude with each Table 4 gyro: raw rates, rates "
                "through the rotary-stage calibration (§3.5-3.6), and the calibrated gyro fused with an accelerometer "
                "(Kalman filter, §3.8). Prints the RMS over trials of the final pitch, yaw and roll errors against the "
                "simulation's true attitude (degrees, as Table 5) and why a variant misses §3.7's 3 degrees per minute; "
                "writes attitude_trials.json, attitude_trials.csv and error_growth.png to --out.",
    settings=AttitudeTrialSettings, run=attitude_trials, out="runs/attitude-trials", progress="step",
    batched=True))
