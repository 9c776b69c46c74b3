"""§3.7's attitude-estimator trials, simulated, for every Table 4 gyro, with and without calibration, and fused.

The thesis (§3.7): "ten one-minute trials of pronking and one ten-minute
trial. During each trial the robot would begin from a known orientation,
pronk around the room ..., and was then returned to its original
orientation. Change in inertially-measured orientation on the yaw and pitch
axes was recorded at the end of each trial" (Table 5: pitch 1.3° and yaw
2.9° RMS over one minute; 3.1° and 3.1° over ten). The target: "a maximum of
3 degrees drift in one minute" (§3.7, §3.3 requirement 2).

Here a trial is one 3D simulation (:func:`room_trial_log`): the robot stands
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

Angles are radians inside; the result dictionary reports degrees, in keys
ending in ``_deg`` or ``_dps``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from rhex.control import Controller, HoldPosture, Sensors
from rhex.control.pronk import PronkController, RoomCircuit
from rhex.control.tripod import TripodWalk
from rhex.estimation.bias import RestSettings, rest_bias
from rhex.estimation.calibration import calibrate_on_rotary_stage
from rhex.estimation.fusion import FusionSettings, fuse
from rhex.estimation.gyro_interface import GyroInterface
from rhex.estimation.integrators import integrate_quaternion
from rhex.estimation.quaternions import dcm_from_quaternion, euler_rpy_from_quaternion
from rhex.experiments.statistics import rms
from rhex.params import RobotParams
from rhex.sensing.accelerometer import STANDARD_GRAVITY, AccelerometerUnit, accelerometer_preset
from rhex.sensing.gyro import DEG, PRESETS, GyroSpec, GyroUnit, gyro_preset
from rhex.simulation import RunLog, Simulation
from rhex.experiments.figures import save_figure  # noqa: E402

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
    "pronk-room": (_pronk_room, "pronk around the room (§3.7): straight runs and ~9 deg turns right and left, "
                                "stopping 2 s before the end"),
    "pronk": (_pronk, "pronk straight ahead with the Table 7 gait, stopping 2 s before the end"),
    "stand": (_stand, "stand still throughout (bias and noise only)"),
    "tripod": (_tripod, "walk the alternating tripod (RHexLib gait), stopping 2 s before the end"),
}


class RestThenMove(Controller):
    """Hold every hip straight down for ``rest_s``, then run ``inner`` with its clock starting at zero."""

    def __init__(self, inner: Controller, rest_s: float):
        super().__init__()
        self.inner = inner
        self.rest_s = rest_s
        self.hold = HoldPosture()
        self.name = inner.name
        self.state_names = inner.state_names
        self.moving = False

    def step(self, sensors: Sensors) -> np.ndarray:
        if sensors.time < self.rest_s - 1e-9:
            return self.hold.step(sensors)
        shifted = dataclasses.replace(sensors, time=sensors.time - self.rest_s)
        if not self.moving:
            self.inner.reset(shifted)
            self.moving = True
        duty = self.inner.step(shifted)
        self.leg_state[:] = self.inner.leg_state
        return duty


def room_trial_log(
    params: RobotParams, duration_s: float, seed: int, *, controller_factory: MotionFactory, rest_s: float = REST_S
) -> RunLog:
    """One §3.7 trial on the 3D model: ``rest_s`` standing still, then ``duration_s`` of the factory's controller.

    ``seed`` seeds the simulation's sensor noise and is passed to the factory
    (for a seeded route, say). The log is ``rest_s + duration_s`` long.
    """
    controller = RestThenMove(controller_factory(params, duration_s, seed), rest_s)
    return Simulation(params, "3d", seed=seed).run(controller, rest_s + duration_s)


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
        if log.robot.kind != "3d":
            raise ValueError(f"attitude trials need a 3D run log, not a {log.robot.kind!r} one")
        if log.n < 2:
            raise ValueError("the run log holds fewer than two samples")
        n = log.n
        wxyz = log.qpos[:n, 3:7]
        return cls(
            # the log's IMU row k is sensed at t_k: the mean of rows k and k+1 stands for [t_k, t_(k+1))
            body_rate_rad_s=0.5 * (log.imu[: n - 1, 0:3] + log.imu[1:n, 0:3]),
            specific_force_m_s2=0.5 * (log.imu[: n - 1, 3:6] + log.imu[1:n, 3:6]),
            attitude_xyzw=np.column_stack([wxyz[:, 1:4], wxyz[:, 0]]),
            sample_period_s=log.period,
            complete=log.complete,
        )


@dataclass(frozen=True)
class AttitudeTrialSettings:
    """The trials of §3.7 and the sensors' identities."""

    trials: int = 10                 # §3.7 "ten one-minute trials"
    short_s: float = 60.0            # §3.7
    long_trials: int = 1             # §3.7 "one ten-minute trial"
    long_s: float = 600.0            # §3.7
    rest_s: float = REST_S
    unit_seed: int = 0               # which gyro and accelerometer units
    seed: int = 0                    # trials, power-ups, noise, calibration sweeps
    accelerometer: str = "mems-10g"

    def spec_limit_deg(self) -> float:
        """The §3.7 target scaled to the short trial's length: 3° per minute of motion."""
        return SPEC_DEG_PER_MINUTE * self.short_s / 60.0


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


def attitude_trials(
    params: RobotParams,
    *,
    motion: MotionFactory,
    gyros: Sequence[str],
    settings: AttitudeTrialSettings = AttitudeTrialSettings(),
    motion_name: str = "custom",
    progress: Callable[[str], None] | None = None,
) -> tuple[dict, dict]:
    """Simulate the trials once, then evaluate every gyro in ``gyros`` (preset slugs) on them.

    Returns (result, curves): the JSON-able result (module docstring; degrees)
    and the error-growth curves for :func:`plot_error_growth`. ``progress`` is
    called with a short label after each simulated trial and each gyro.
    """
    specs = [gyro_preset(slug) for slug in gyros]
    accel_unit = AccelerometerUnit.draw(accelerometer_preset(settings.accelerometer), unit_seed=settings.unit_seed)
    counts = {"short": settings.trials, "long": settings.long_trials}
    durations = {"short": settings.short_s, "long": settings.long_s}
    truths: dict[str, list[TrialTruth]] = {length: [] for length in LENGTHS}
    trial_rows: dict[str, list[dict]] = {length: [] for length in LENGTHS}
    for li, length in enumerate(LENGTHS):
        for i in range(counts[length]):
            trial_seed = settings.seed * 100_000 + li * 10_000 + i
            log = room_trial_log(params, durations[length], trial_seed, controller_factory=motion, rest_s=settings.rest_s)
            truth = TrialTruth.from_log(log)
            truths[length].append(truth)
            trial_rows[length].append({
                "trial": i + 1, "seed": trial_seed, "duration_s": durations[length], "complete": truth.complete,
                "failure": None if log.failure is None else str(log.failure),
                "peak_rate_dps": (np.abs(truth.body_rate_rad_s).max(axis=0) / DEG).tolist(),
                "peak_specific_force_g": float(np.linalg.norm(truth.specific_force_m_s2, axis=1).max() / params.sim.gravity),
                "distance_m": float(np.hypot(*(log.qpos[log.n - 1, 0:2] - log.qpos[0, 0:2]))),
            })
            if progress is not None:
                progress(f"{length} trial {i + 1}")
    # Random streams: [seed, 1, length, trial, gyro] gyro power-ups, [seed, 2, length, trial] accelerometer,
    # [seed, 3, unit, gyro] calibration sweeps.
    forces = {length: [accel_unit.measure(t.specific_force_m_s2, sample_rate_hz=1.0 / t.sample_period_s,
                                          rng=np.random.default_rng([settings.seed, 2, li, i]))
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
        calibration, _ = calibrate_on_rotary_stage(unit, rng=np.random.default_rng([settings.seed, 3, settings.unit_seed, gi]))
        sensors = _Sensors(unit=unit, calibrated=GyroInterface.from_calibration(calibration), accelerometer=accel_unit,
                           fusion=FusionSettings.for_sensors(spec, accel_unit.spec, gravity_m_s2=params.sim.gravity),
                           rest=RestSettings(search_s=settings.rest_s))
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
                estimates, accepted = _estimates(truth, sensors, forces[length][i], (settings.seed, 1, li, i, gi))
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
                             lambda i, gi=gi: (settings.seed, 1, 0, i, gi))
        results[spec.slug] = gyro_result
        if progress is not None:
            progress(f"gyro {spec.slug}")

    result = {
        "motion": motion_name,
        "settings": dataclasses.asdict(settings),
        "spec_limit_deg": settings.spec_limit_deg(),
        "thesis_table5": TABLE5,
        "trials": trial_rows,
        "reference": reference,
        "gyros": results,
        "yaw_note": ("yaw is unobservable from gravity; without a magnetometer the fusion's yaw drifts as the calibrated "
                     "integration's does"),
    }
    return result, curves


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


def plot_error_growth(curves: dict, path: Path, *, length: str = "long", title: str = "") -> None:
    """Each second's largest |pitch| and |yaw| error in the first trial of ``length``, one column per gyro (PNG, degrees)."""
    slugs = [s for s in curves if length in curves[s]]
    fig, axes = plt.subplots(2, max(1, len(slugs)), figsize=(4.0 * max(1, len(slugs)), 6.0), sharex=True, squeeze=False)
    for column, slug in enumerate(slugs):
        data = curves[slug][length]
        for row, axis in ((0, 1), (1, 2)):
            ax = axes[row, column]
            for variant in VARIANTS:
                ax.semilogy(data["time_s"], np.maximum(data[variant][:, axis] / DEG, 1e-4), lw=0.8, label=variant)
            ax.axhline(SPEC_DEG_PER_MINUTE, color="k", lw=0.6, ls="--")
            ax.set_ylim(1e-3, 360.0)
            ax.set_title(f"{slug}: largest |{AXES[axis]} error| each {ENVELOPE_S:g} s", fontsize="medium")
            ax.set_xlabel("time (s)")
            ax.set_ylabel("error (deg)")
    axes[0, 0].legend(fontsize="small")
    fig.suptitle(title or f"Attitude error growth, first {length} trial (dashed: §3.7's 3°)")
    save_figure(fig, path, dpi=100)
