"""The motor-model validation of §2.3: Eq. 10's current estimate against a Hall sensor, walking and pronking.

The thesis fitted a Hall-effect sensor (Honeywell CSLB1AD, read by the MPC550
card) to one motor and compared it with Eq. 10 "during a short sequence of
walking and pronking" (Fig. 8-11). Here both runs are simulated and every
motor carries a simulated sensor (:mod:`rhex.sensing.current_sensor`).

The estimate is computed from what the robot computer had, exactly as the
touchdown detector does (:class:`rhex.control.pronk.PronkController`): at the
end of each 1 ms period, the duty just applied, the measured bus voltage V_s
and the encoder difference over the period give Eq. 10's current of that
period. It is compared with the sensor's reading of the plant's mean current
over the same period.

Per run: RMS error in A and in % of full scale (the drive's 10 A continuous
current, §2.3), the regression "fudge factor" of §2.3 (measured ~ a * estimate,
fitted through the origin: Eq. 10 gives zero current at zero net voltage and
the sensor's offset is calibrated, so an intercept has nothing physical to
absorb; the affine fit is reported beside it to show its intercept is small),
the corrected RMS error, and how the error correlates with current. An error
budget replays Eq. 10 with the inputs moved one at a time from the plant's own
to the robot's, so each omission of Eq. 10 and each reading is priced.

Walking: ``rhex.control.tripod.TripodWalk(params)`` (the alternating tripod
on a Buehler clock, §1.3, Fig. 3) with its defaults on the 3D model.
Pronking: ``rhex.control.pronk.PronkController(params)`` with its defaults on
the sagittal model, on the pronking run's own parameters (RHex pronked on its
four-bar legs, ch. 6). Both start standing and are under way by ANALYSIS_START.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from rhex.control.interface import Controller  # noqa: E402
from rhex.control.pronk import PronkController  # noqa: E402
from rhex.control.tripod import TripodWalk  # noqa: E402
from rhex.estimation.motor_current import MotorCurrentEstimator  # noqa: E402
from rhex.experiments.statistics import rms  # noqa: E402
from rhex.params import LEG_SETS, RobotParams  # noqa: E402
from rhex.sensing.current_sensor import HallCurrentSensor, HallSensorSpec  # noqa: E402
from rhex.simulation import RunLog, Simulation  # noqa: E402
from rhex.experiments.figures import save_figure  # noqa: E402

# §2.3: RMS error 0.68 A = 6.8 % FS walking, 0.87 A = 8.7 % FS pronking; regression coefficient
# "between 0.8 and 0.82" for both runs; after correction 0.57 A = 5.7 % and 0.75 A = 7.5 %.
THESIS = {
    "walking": {"rms_error_a": 0.68, "rms_error_pct_fs": 6.8, "regression_coefficient": [0.80, 0.82],
                "rms_error_corrected_pct_fs": 5.7},
    "pronking": {"rms_error_a": 0.87, "rms_error_pct_fs": 8.7, "regression_coefficient": [0.80, 0.82],
                 "rms_error_corrected_pct_fs": 7.5},
}
ANALYSIS_START = 1.0     # s (chosen): both controllers leave standing at 0.2 s and are in their gait within 0.5 s
FIGURE_WINDOW = 1.0      # s of leg 1 on the time plots (chosen: a few strides, like Fig. 8-11)

# model kind and controller class (built with the parameters) of each run
RUNS: dict[str, tuple[str, type[Controller]]] = {"walking": ("3d", TripodWalk), "pronking": ("sagittal", PronkController)}


def record_runs(params: dict[str, RobotParams], duration: float, seed: int,
                progress: Callable[[float], None] | None = None) -> dict[str, RunLog]:
    """Simulate the walking and the pronking run (``duration`` s each, each on its ``params[name]``);
    ``progress`` gets simulated seconds so far."""
    logs = {}
    for i, (name, (kind, controller)) in enumerate(RUNS.items()):
        report = None if progress is None else (lambda t, done=i * duration: progress(done + t))
        logs[name] = Simulation(params[name], kind, seed=seed).run(controller(params[name]), duration, progress=report)
    return logs


def turned_hip_speed(log: RunLog) -> np.ndarray:
    """(n - 1, 6) each motor's hip speed over every period, the angle it turned / the period, rad/s: the speed
    the plant's back-EMF saw (its substeps end at the speeds whose mean this is)."""
    rob = log.robot
    return np.diff(log.qpos[: log.n][:, rob.motor_hip_qpos], axis=0) / log.period


def plant_input_estimate(log: RunLog, params: RobotParams) -> np.ndarray:
    """(n - 1, 6) Eq. 10 on the plant's own inputs: the period's duty, mean true bus voltage and hip speed, A.

    This is the plant's current exactly when it has no winding inductance and no drive limits: Eq. 10 is linear,
    so the period's mean current is Eq. 10 of the period's means, and the battery resistance is in the bus
    voltage, which Eq. 10 takes as measured."""
    estimator = MotorCurrentEstimator(params)
    return estimator(log.duty[:-1], log.bus_voltage[:-1, None], turned_hip_speed(log))


def robot_estimate(log: RunLog, params: RobotParams) -> np.ndarray:
    """(n - 1, 6) Eq. 10 of period j from the robot computer's readings at its end, A.

    Duty of period j, measured bus voltage and encoder speed read at the start of period j + 1 (the encoder
    speed is the count difference over period j), as the touchdown detector computes it."""
    _, encoder_speed = log.encoder_readings()
    estimator = MotorCurrentEstimator(params)
    return estimator(log.duty[:-1], log.measured_bus_voltage[1:, None], encoder_speed[1:])


def current_fit(estimate: np.ndarray, measured: np.ndarray, full_scale: float) -> dict[str, float]:
    """§2.3's figures of one run: RMS error (A, % FS), the fitted coefficient a of measured ~ a * estimate,
    the corrected RMS error, the affine fit, and the error's correlation and slope against measured current.

    The error is estimate - measured (positive: Eq. 10 overestimates)."""
    e, m = np.ravel(estimate), np.ravel(measured)
    if e.size < 2:
        nan = float("nan")
        return dict.fromkeys(("rms_error_a", "rms_error_pct_fs", "regression_coefficient", "rms_error_corrected_a",
                              "rms_error_corrected_pct_fs", "regression_slope", "regression_intercept_a",
                              "error_current_correlation", "error_current_slope"), nan)
    error = e - m
    error_rms = rms(error)
    a = float(m @ e / (e @ e))
    corrected = rms(m - a * e)
    slope, intercept = np.polyfit(e, m, 1)
    return {
        "rms_error_a": error_rms,
        "rms_error_pct_fs": 100.0 * error_rms / full_scale,
        "regression_coefficient": a,
        "rms_error_corrected_a": corrected,
        "rms_error_corrected_pct_fs": 100.0 * corrected / full_scale,
        "regression_slope": float(slope),
        "regression_intercept_a": float(intercept),
        "error_current_correlation": float(np.corrcoef(error, m)[0, 1]),
        "error_current_slope": float(np.polyfit(m, error, 1)[0]),
    }


@dataclass
class RunAnalysis:
    """One run's summary (JSON-ready) and the per-period traces behind its figures (window rows only)."""

    name: str
    summary: dict
    time: np.ndarray = field(repr=False)       # (k,) s, start of each period
    true: np.ndarray = field(repr=False)       # (k, 6) plant's mean current, A
    measured: np.ndarray = field(repr=False)   # (k, 6) Hall sensor, A
    estimate: np.ndarray = field(repr=False)   # (k, 6) Eq. 10 from the robot's readings, A


def analyse_run(name: str, log: RunLog, params: RobotParams, sensor: HallCurrentSensor) -> RunAnalysis:
    """Measure the run's currents with the Hall sensor and compare Eq. 10 with them (module docstring)."""
    n, full_scale = log.n, params.drive.continuous_current
    true = log.motor_current[:-1]
    measured = sensor.measure(true)
    estimate = robot_estimate(log, params)
    w = slice(min(int(round(ANALYSIS_START / log.period)), n - 1), n - 1)

    duty, v_true = log.duty[:-1], log.bus_voltage[:-1, None]
    estimator = MotorCurrentEstimator(params)
    _, encoder_speed = log.encoder_readings()
    limit = (np.isclose(np.abs(true), params.drive.peak_current, rtol=0, atol=1e-9)
             | np.isclose(np.abs(true), params.drive.continuous_current, rtol=0, atol=1e-9))[w]
    plant_error = (plant_input_estimate(log, params) - true)[w]
    budget = {
        "eq10_on_plant_inputs": rms(plant_error),
        "eq10_on_plant_inputs_unlimited": rms(plant_error[~limit]),
        "with_encoder_speed": rms((estimator(duty, v_true, encoder_speed[1:]) - true)[w]),
        "with_measured_bus_voltage": rms((estimate - true)[w]),
        "hall_sensor_alone": rms((measured - true)[w]),
        "total": rms((estimate - measured)[w]),
    }
    fit = current_fit(estimate[w], measured[w], full_scale)
    error, current = (estimate - measured)[w].ravel(), true[w].ravel()
    summary = {
        "run": name, "model": log.robot.kind, "controller": RUNS[name][1].name, "complete": log.complete,
        "failure": None if log.complete else str(log.failure),
        "analysis_window_s": [w.start * log.period, w.stop * log.period],
        "samples": int(error.size),
        **fit,
        "error_true_current_correlation": float(np.corrcoef(error, current)[0, 1]) if error.size > 1 else float("nan"),
        "error_true_current_slope": float(np.polyfit(current, error, 1)[0]) if error.size > 1 else float("nan"),
        "rms_current_a": rms(current),
        "peak_current_a": float(np.abs(current).max()) if current.size else float("nan"),
        "current_limited_fraction": float(limit.mean()) if limit.size else float("nan"),
        "rms_error_per_leg_a": [rms((estimate - measured)[w][:, i]) for i in range(6)],
        "error_budget_a": budget,
        "thesis": THESIS[name],
    }
    return RunAnalysis(name, summary, log.time[: n - 1][w], true[w], measured[w], estimate[w])


def current_validation(params: RobotParams, duration: float = 5.0, seed: int = 0,
                       progress: Callable[[float], None] | None = None, *, pronk_params: RobotParams | None = None
                       ) -> tuple[dict[str, RunAnalysis], dict[str, RunLog]]:
    """Both runs (the pronk on ``pronk_params``, default ``params`` on the four-bar legs), recorded and
    analysed; each run's sensors draw from their own seeded stream."""
    runs = {"walking": params,
            "pronking": params.with_overrides(LEG_SETS["four-bar"]) if pronk_params is None else pronk_params}
    logs = record_runs(runs, duration, seed, progress)
    analyses = {name: analyse_run(name, log, runs[name], HallCurrentSensor(rng=np.random.default_rng([seed, i])))
                for i, (name, log) in enumerate(logs.items())}
    return analyses, logs


def sensor_summary(spec: HallSensorSpec = HallSensorSpec()) -> dict:
    """The sensor model's numbers, for the result (SI)."""
    return {
        "sensitivity_v_per_a": spec.sensitivity, "supply_voltage_v": spec.supply_voltage,
        "supply_noise_rms_v": spec.supply_noise * spec.supply_voltage, "intrinsic_noise_rms_v": spec.intrinsic_noise,
        "adc_bits": spec.adc_bits, "adc_range_v": list(spec.adc_range), "adc_step_a": spec.adc_step / spec.sensitivity,
        "noise_rms_at_5a": spec.noise_rms(spec.reference_current), "noise_rms_at_0a": spec.noise_rms(0.0),
        "thesis_noise_rms_at_5a": spec.noise_at_reference,
    }


# --- figures (PNG; like Fig. 8-12) ------------------------------------------------------------------------------

def write_figures(analyses: dict[str, RunAnalysis], out: Path, seed: int) -> list[str]:
    """Fig. 8-11 per run and Fig. 12 for the sensor; returns the file names written."""
    out.mkdir(parents=True, exist_ok=True)
    names = []
    for a in analyses.values():
        for suffix, draw in (("currents", _currents_figure), ("error_vs_current", _error_figure),
                             ("corrected", _corrected_figure)):
            path = out / f"{a.name}_{suffix}.png"
            draw(a, path)
            names.append(path.name)
    _sensor_figure(out / "sensor_noise.png", np.random.default_rng([seed, len(analyses)]))
    names.append("sensor_noise.png")
    return names


def _window(a: RunAnalysis) -> slice:
    return slice(0, int(np.searchsorted(a.time, a.time[0] + FIGURE_WINDOW))) if a.time.size else slice(0, 0)


def _currents_figure(a: RunAnalysis, path: Path) -> None:
    """Fig. 8/9: leg 1's measured current and Eq. 10's estimate against time."""
    k = _window(a)
    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(a.time[k], a.true[k, 0], color="0.7", lw=2.5, label="plant (true mean)")
    ax.plot(a.time[k], a.measured[k, 0], lw=0.8, label="Hall sensor (measured)")
    ax.plot(a.time[k], a.estimate[k, 0], lw=1.0, label="Eq. 10 estimate")
    s = a.summary
    ax.set_title(f"{a.name}, leg 1: RMS error {s['rms_error_a']:.2f} A = {s['rms_error_pct_fs']:.1f} % FS "
                 f"(all legs; thesis {s['thesis']['rms_error_pct_fs']} %), cf. Fig. {8 if a.name == 'walking' else 9}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("motor current (A)")
    ax.legend(fontsize="small")
    save_figure(fig, path)


def _error_figure(a: RunAnalysis, path: Path) -> None:
    """Error against measured current, all legs, with the fitted line."""
    s = a.summary
    m, error = a.measured.ravel(), (a.estimate - a.measured).ravel()
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.plot(m, error, ".", ms=1.5, alpha=0.3, rasterized=True)
    if m.size > 1:
        line = np.array([m.min(), m.max()])
        intercept = float(np.mean(error) - s["error_current_slope"] * np.mean(m))
        ax.plot(line, intercept + s["error_current_slope"] * line, "k-",
                label=f"slope {s['error_current_slope']:.3f} A/A, r = {s['error_current_correlation']:.2f}")
        ax.legend(fontsize="small")
    ax.axhline(0.0, color="0.5", lw=0.5)
    ax.set_xlabel("measured current (A)")
    ax.set_ylabel("estimate - measured (A)")
    ax.set_title(f"{a.name}: error against current (§2.3)")
    save_figure(fig, path)


def _corrected_figure(a: RunAnalysis, path: Path) -> None:
    """Fig. 10/11: measured against estimate with the fitted coefficient, and leg 1 before and after correction."""
    s = a.summary
    coef = s["regression_coefficient"]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.5), gridspec_kw={"width_ratios": [1, 1.6]})
    e, m = a.estimate.ravel(), a.measured.ravel()
    ax1.plot(e, m, ".", ms=1.5, alpha=0.3, rasterized=True)
    if e.size:
        line = np.array([e.min(), e.max()])
        ax1.plot(line, line, "k--", lw=0.8, label="measured = estimate")
        ax1.plot(line, coef * line, "r-", lw=1.0, label=f"measured = {coef:.3f} x estimate")
        ax1.legend(fontsize="small")
    ax1.set_xlabel("Eq. 10 estimate (A)")
    ax1.set_ylabel("measured (A)")
    k = _window(a)
    ax2.plot(a.time[k], a.measured[k, 0], lw=0.8, label="measured")
    ax2.plot(a.time[k], coef * a.estimate[k, 0], lw=1.0, label=f"{coef:.3f} x estimate")
    ax2.set_xlabel("time (s)")
    ax2.set_ylabel("leg 1 motor current (A)")
    ax2.legend(fontsize="small")
    fig.suptitle(f"{a.name}: RMS error {s['rms_error_pct_fs']:.1f} % FS before, {s['rms_error_corrected_pct_fs']:.1f} % "
                 f"after correction (thesis {s['thesis']['rms_error_pct_fs']} / "
                 f"{s['thesis']['rms_error_corrected_pct_fs']} %), cf. Fig. {10 if a.name == 'walking' else 11}")
    save_figure(fig, path)


def _sensor_figure(path: Path, rng: np.random.Generator, spec: HallSensorSpec = HallSensorSpec()) -> None:
    """Fig. 12: one second of the sensor measuring a constant 5.0 A."""
    t = np.arange(1000) * 1e-3
    reading = HallCurrentSensor(spec, rng=rng).measure(np.full(t.size, spec.reference_current))
    noise = rms(reading - spec.reference_current)
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(t, reading, lw=0.6, label="sensor reading")
    ax.axhline(spec.reference_current, color="k", lw=1.0, label=f"{spec.reference_current:.1f} A source")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("measured current (A)")
    ax.set_title(f"Hall sensor at a constant {spec.reference_current:.1f} A: {noise:.3f} A RMS "
                 f"(thesis up to {spec.noise_at_reference} A, Fig. 12)")
    ax.legend(fontsize="small")
    save_figure(fig, path)


