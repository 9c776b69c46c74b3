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

Command: ``rhex current validate`` (:data:`EXPERIMENT`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rhex.control.interface import Controller
from rhex.control.pronk import PronkController
from rhex.control.tripod import TripodWalk
from rhex.estimation.motor_current import MotorCurrentEstimator
from rhex.experiments.contract import Experiment, Progress, Result, register
from rhex.experiments.statistics import rms
from rhex.params import LEG_SETS, RobotParams, on_leg_set
from rhex.sensing.current_sensor import HallCurrentSensor, HallSensorSpec
from rhex.settings import Settings, setting
from rhex.simulation import Run, RunLog, run_groups
from rhex.tables import format_table

# §2.3: RMS error 0.68 A = 6.8 % FS walking, 0.87 A = 8.7 % FS pronking; regression coefficient
# "between 0.8 and 0.82" for both runs; after correction 0.57 A = 5.7 % and 0.75 A = 7.5 %.
THESIS = {
    "walking": {"rms_error_a": 0.68, "rms_error_pct_fs": 6.8, "regression_coefficient": [0.80, 0.82],
                "rms_error_corrected_pct_fs": 5.7},
    "pronking": {"rms_error_a": 0.87, "rms_error_pct_fs": 8.7, "regression_coefficient": [0.80, 0.82],
                 "rms_error_corrected_pct_fs": 7.5},
}
ANALYSIS_START = 1.0     # s (chosen): both controllers leave standing at 0.2 s and are in their gait within 0.5 s
MIN_DURATION = ANALYSIS_START + 0.5    # s: at least half a second of gait to analyse
MAX_DURATION = 600.0     # s (chosen)

# model kind and controller class (built with the parameters) of each run
RUNS: dict[str, tuple[str, type[Controller]]] = {"walking": ("3d", TripodWalk), "pronking": ("sagittal", PronkController)}


def record_runs(params: dict[str, RobotParams], duration: float, seed: int, *, workers: int = 1,
                progress: Callable[[float], None] | None = None) -> dict[str, RunLog]:
    """Simulate the walking and the pronking run (``duration`` s each, each on its ``params[name]``), on
    ``workers`` threads (two models: one batch each, side by side); ``progress(done)``: the fraction done."""
    groups = [(params[name], kind, [Run(controller(params[name]), duration, seed=seed)])
              for name, (kind, controller) in RUNS.items()]
    return {name: logs[0] for name, logs in zip(RUNS, run_groups(groups, workers=workers, progress=progress))}


def turned_hip_speed(log: RunLog) -> np.ndarray:
    """(n - 1, 6) each motor's hip speed over every period, the angle it turned / the period, rad/s: the speed
    the plant's back-EMF saw (its substeps end at the speeds whose mean this is)."""
    return np.diff(log.hip_angle, axis=0) / log.period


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
        "run": name, "model": log.robot.kind.name, "controller": RUNS[name][1].name, "complete": log.complete,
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


@dataclass(frozen=True)
class CurrentSettings(Settings):
    """The two runs of §2.3's comparison."""

    duration: float = setting(5.0, "s", f"simulated time of each run (the first {ANALYSIS_START:g} s are start-up; "
                              "chosen: a few seconds of each gait, as Fig. 8-11)", low=MIN_DURATION, low_open=False,
                              high=MAX_DURATION)
    legs: str = setting("four-bar", "", "leg set of the pronking run (four-bar: RHex's pronking legs, ch. 6; radial: "
                        "Table 9 as read); the walking run uses the radial legs; --params and --set apply on top",
                        choices=tuple(LEG_SETS))


def current_validation(params: RobotParams, settings: CurrentSettings = CurrentSettings(), *, seed: int = 0,
                       progress: Progress | None = None, workers: int = 1) -> CurrentValidation:
    """Both runs, recorded and analysed: the walk on ``params``' radial legs, the pronk on ``settings.legs``
    (:func:`rhex.params.on_leg_set`); each run's sensors draw from their own seeded stream."""
    runs = {"walking": on_leg_set(params, "radial"), "pronking": on_leg_set(params, settings.legs)}
    total = len(runs) * settings.duration
    logs = record_runs(runs, settings.duration, seed, workers=workers,
                       progress=None if progress is None else lambda done: progress(done * total, total))
    analyses = {name: analyse_run(name, log, runs[name], HallCurrentSensor(rng=np.random.default_rng([seed, i])))
                for i, (name, log) in enumerate(logs.items())}
    return CurrentValidation(runs=analyses, failures=[f"{name}: {log.failure}" for name, log in logs.items()
                                                      if not log.complete],
                             seed=seed, duration=settings.duration, full_scale=params.drive.continuous_current)


COLUMNS = (
    "run", "model", "RMS error (A)", "RMS error (% FS)", "thesis (% FS)", "coefficient a", "thesis a",
    "corrected (% FS)", "thesis corrected (% FS)", "corr(error, I)", "error/I slope", "RMS current (A)",
)
BUDGET_COLUMNS = (
    "run", "Eq. 10 on plant inputs (A)", "+ encoder speed (A)",
    "+ measured V_s (A)", "Hall sensor alone (A)", "total (A)",
)
BUDGET_KEYS = ("eq10_on_plant_inputs", "with_encoder_speed", "with_measured_bus_voltage", "hall_sensor_alone", "total")


@dataclass
class CurrentValidation(Result):
    """Per run, Eq. 10 against the Hall sensor beside §2.3's figures, and its error budget; Fig. 8-12."""

    runs: dict[str, RunAnalysis]
    failures: list[str]          # "run: why" of each run that stopped early
    seed: int
    duration: float              # s
    full_scale: float            # A, the drive's continuous current (§2.3's FS)

    stem = "current_validation"
    title = "Eq. 10 against the Hall sensor (§2.3); error = estimate - measured"
    columns = COLUMNS + BUDGET_COLUMNS[1:]

    def to_json(self) -> dict:
        return {**{name: a.summary for name, a in self.runs.items()}, "sensor": sensor_summary(),
                "settings": {"duration_s": self.duration, "seed": self.seed, "analysis_start_s": ANALYSIS_START,
                             "full_scale_a": self.full_scale}}

    def fit_rows(self) -> list[dict]:
        """One row per run: the §2.3 figures beside the thesis's."""
        return [_fit_row(a.summary) for a in self.runs.values()]

    def budget_rows(self) -> list[dict]:
        """One row per run: the RMS error as Eq. 10's inputs move from the plant's to the robot's."""
        return [{"run": a.name, **dict(zip(BUDGET_COLUMNS[1:], (a.summary["error_budget_a"][k] for k in BUDGET_KEYS)))}
                for a in self.runs.values()]

    def rows(self) -> list[dict]:
        return [{**fit, **budget} for fit, budget in zip(self.fit_rows(), self.budget_rows())]

    def report(self) -> str:
        return "\n\n".join([
            format_table(self.fit_rows(), COLUMNS, title=f"{self.title}, FS = {self.full_scale:g} A"),
            format_table(self.budget_rows(), BUDGET_COLUMNS,
                         title="Error budget: RMS error (A) as Eq. 10's inputs move from the plant's to the robot's")])

    def figures(self, out: Path | None) -> list[Path]:
        if out is None:
            return []
        from rhex.plotting.current import write_figures

        return write_figures(self.runs, out, self.seed)

    def status(self) -> tuple[int, str | None]:
        if self.failures:
            return 1, f"{'; '.join(self.failures)}; the figures cover the partial runs"
        return 0, None


def _fit_row(s: dict) -> dict:
    t = s["thesis"]
    low, high = t["regression_coefficient"]
    return {
        "run": s["run"], "model": s["model"], "RMS error (A)": s["rms_error_a"], "RMS error (% FS)": s["rms_error_pct_fs"],
        "thesis (% FS)": t["rms_error_pct_fs"], "coefficient a": s["regression_coefficient"],
        "thesis a": f"{low:g}-{high:g}", "corrected (% FS)": s["rms_error_corrected_pct_fs"],
        "thesis corrected (% FS)": t["rms_error_corrected_pct_fs"], "corr(error, I)": s["error_current_correlation"],
        "error/I slope": s["error_current_slope"], "RMS current (A)": s["rms_current_a"],
    }


def sensor_summary(spec: HallSensorSpec = HallSensorSpec()) -> dict:
    """The sensor model's numbers, for the result (SI)."""
    return {
        "sensitivity_v_per_a": spec.sensitivity, "supply_voltage_v": spec.supply_voltage,
        "supply_noise_rms_v": spec.supply_noise * spec.supply_voltage, "intrinsic_noise_rms_v": spec.intrinsic_noise,
        "adc_bits": spec.adc_bits, "adc_range_v": list(spec.adc_range), "adc_step_a": spec.adc_step / spec.sensitivity,
        "noise_rms_at_5a": spec.noise_rms(spec.reference_current), "noise_rms_at_0a": spec.noise_rms(0.0),
        "thesis_noise_rms_at_5a": spec.noise_at_reference,
    }


EXPERIMENT = register(Experiment(
    name="current validate",
    description="Record a tripod walk (3D model) and a pronk (sagittal model), measure every motor's current with a "
                "simulated Honeywell CSLB1AD Hall sensor (0.32 A RMS at 5 A, Fig. 12) and compare it with Eq. 10 "
                "computed from the logged duty, measured bus voltage and encoder speed (§2.3). Prints, per run, the "
                "RMS error (A, % of the 10 A full scale), the regression coefficient of measured on estimate and the "
                "corrected error beside the thesis's, and an error budget; writes current_validation.csv, "
                "current_validation.json and the figures (PNG) of Fig. 8-12.",
    settings=CurrentSettings, run=current_validation, out="runs/current", progress="s",
    epilog="exit status 1: a run stopped early (the figures cover the partial runs)", batched=True))
