"""Speed trials with pitch feedback in the pronk (§5.5): no feedback, kinematic, touchdown plane.

Every method runs the same seeded trials (:mod:`rhex.experiments.speed_trials`:
2 m run-up, 2 m timed, the same variations of the initial state) with the
VG941-3D gyro fitted (§3.5), so the only difference is the feedback
(:class:`rhex.control.pitch_pronk.PitchControlledPronk`). One change to the
speed trials' settings, for all three: the pronk starts 1.4 s after release
(not 0.2 s) so the controller can average the gyro bias over a still second,
as §3.3 did, after 0.4 s of settling on the springs (chosen: the stand's
pitch oscillation, ~0.15 s period and damping ratio ~0.2, has decayed below
5 % of its +-1 deg start by then).

§5.5 says why both methods failed on the robot: touchdown plane control
"appeared to disturb the robot's touchdown angles enough to cause skidding",
kinematic control "disrupted the backward motion of the legs during stance
with forward torques". The diagnosis measures both from the true state
(analysis only, never shown to the controller), over the timed 2 m (the whole
run after the start if it never crossed both lines):

* skidding: each toe's slip in each contact, the contact point's travel less
  what rolling the toe sphere explains: dx_centre - r d(theta + p) (the centre
  of a sphere on a flat floor stays above its contact point, whatever the spring
  does); a contact slipping more than ``SKID_SLIP`` is a skid;
* disturbed sweep: a front or rear leg's contact during which its hip turns
  forwards (toe moving ahead) faster than ``REVERSAL_SPEED``.

What it shows (``rhex pitch-pronk --runs 10``, seed 0, on the four-bar pronking legs): no
feedback 10 / 10 at 1.00 m/s, kinematic 10 / 10 at 1.01 m/s, plane 9 / 10 at 0.78 m/s. Kinematic
feedback at these gains asks |N| ~ 4.6 N*m, a few tenths of a N*m per hip: the pitch range hardly
changes (-0.4 deg of 17 deg) and sweep reversals rise a little (0.07 -> 0.10 of front/rear
stances). The plane feedback narrows the pitch range by 3.3 deg, but slows the gait by a fifth
and loses a run; reversals rise to 0.12. Toe slip hardly changes (skids 0.4-2 % of contacts for
every method). As in §5.5, neither method makes the open-loop pronk better.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rhex.control.legs import FRONT_PAIR, REAR_PAIR
from rhex.control.pitch_pronk import METHODS, PitchControlledPronk, PitchGains
from rhex.control.pronk import PronkGait
from rhex.control.touchdown import TouchdownSettings
from rhex.errors import InputError
from rhex.experiments.contract import Experiment, Progress, Result, register
from rhex.series import intervals
from rhex.experiments.speed_trials import TABLE6, TimedRun, TrialSettings, timed_runs
from rhex.experiments.statistics import mean_std
from rhex.model import MODEL_KINDS
from rhex.params import RobotParams
from rhex.settings import Namer, setting
from rhex.simulation import BATCH, RunLog
from rhex.tables import format_table, write_csv

START_DELAY = 1.4                  # s: 0.4 s settling + §3.3's 1 s bias average (module docstring)
SKID_SLIP = 0.005                  # m, chosen: half the toe sphere's radius; rolling error is a fraction of a mm
REVERSAL_SPEED = 1.0               # rad/s, chosen: a tenth of Table 7's 560 deg/s phase I sweep speed
SUMMARY_COLUMNS = ("method", "runs", "successes", "speed_mps", "power_w", "specific_resistance", "timed_runs",
                   "timed_speed_mps", "timed_power_w", "timed_specific_resistance", "pitch_range_deg",
                   "estimate_error_max_deg", "slip_mm", "skid_share", "reversal_share", "command_mean_abs",
                   "command_limited_share", "startup_stubs")
TRIAL_COLUMNS = ("method", "run", "success", "elapsed_s", "speed_mps", "power_w", "specific_resistance",
                 "stance_time_ms", "pitch_range_deg", "max_abs_pitch_deg", "estimate_error_max_deg", "slip_mm",
                 "slip_front_mm", "slip_middle_mm", "slip_rear_mm", "skid_share", "reversal_share", "command_mean_abs",
                 "command_limited_share", "failure", "startup_failure")

ControllerFactory = Callable[[RobotParams, float], PitchControlledPronk]


@dataclass(frozen=True)
class PitchPronkSettings(TrialSettings):
    """The speed trials (§4.6) with the later start (module docstring; timeout counted from release), the
    methods compared, the model, the feedback gains' scale and the pronking controller's settings."""

    runs: int = setting(10, "", "runs per method", low=1, low_open=False, high=1000)
    start_delay: float = setting(START_DELAY, "s", "the gait starts this long after release (module docstring)",
                                 low=0.0, low_open=False, cli=False)
    methods: tuple[str, ...] = setting(METHODS, "", f"pitch feedback methods, from {', '.join(METHODS)} (§5.3)",
                                       sep=",", metavar="M,M,...")
    model: str = setting("sagittal", "", "sagittal-plane (§4.9) or full 3D model", choices=MODEL_KINDS)
    gain_scale: float = setting(1.0, "", "multiply every feedback gain by this (1: the gains chosen from Table 9's "
                                "pitch inertia and Eq. 20's stance time)", high=1000.0, metavar="X")
    gait: PronkGait = setting(doc="the pronking gait (Table 7)", default_factory=PronkGait, cli=False)
    touchdown: TouchdownSettings = setting(doc="the current-based touchdown detector (§4.5, Fig. 36)",
                                           default_factory=TouchdownSettings, cli=False)

    def check(self, name: Namer) -> None:
        super().check(name)
        given = ",".join(self.methods)
        unknown = [m for m in self.methods if m not in METHODS]
        if unknown or not self.methods:
            what = f"unknown {', '.join(map(repr, unknown))}" if unknown else "none given"
            raise InputError(f"{name.of('methods')} {given!r}: {what}; allowed: one or more of {', '.join(METHODS)}")
        if len(set(self.methods)) != len(self.methods):
            raise InputError(f"{name.of('methods')} {given!r} repeats a method")

    def controller(self, params: RobotParams, method: str, feedback: PitchGains | None,
                   start: float) -> PitchControlledPronk:
        """Pitch feedback ``method`` in the pronk, its gait starting at ``start`` (s)."""
        return PitchControlledPronk(params, method, feedback, self.gait.front, self.gait.back,
                                    touchdown=self.touchdown, start_time=start)


def factory(settings: PitchPronkSettings, method: str, feedback: PitchGains | None = None) -> ControllerFactory:
    """A controller factory for one method (feedback gains: :meth:`PitchGains.of` the trial's robot if None)."""
    return lambda params, start: settings.controller(params, method, feedback, start)


def timed_trials(params: RobotParams, indices: Sequence[int], settings: PitchPronkSettings, make: ControllerFactory,
                 *, seed: int = 0, workers: int = 1, progress: Callable[[float], None] | None = None) -> list[TimedRun]:
    """:func:`rhex.experiments.speed_trials.timed_runs` with the controller from ``make(params, start)``
    and the gyro it reads fitted, each row diagnosed over the timed 2 m (or the whole run after the start)."""
    runs = timed_runs(params, indices, settings, make, seed=seed, kind=settings.model, workers=workers,
                      progress=progress)
    for run in runs:
        window = run.window or (int(run.row["start_s"] / run.log.period), run.log.n)
        run.row.update(diagnose(run.log, run.controller, window))
    return runs


def diagnose(log: RunLog, controller: PitchControlledPronk, window: tuple[int, int]) -> dict:
    """Pitch range, estimate error, toe slip and sweep reversals over log rows ``window`` (module docstring)."""
    k1, k2 = window
    rob = log.robot
    pose = log.body_pose()
    pitch = pose["pitch_rad"]
    estimate = np.array([h[1] for h in controller.history])
    command = np.array([h[2] for h in controller.history])
    hip, hip_speed = log.leg_hip_angle, log.leg_hip_speed
    toes, contact = log.toe_positions(), log.contact()
    r = rob.params.leg.toe_radius
    positions = {"front": rob.motor_to_joint[FRONT_PAIR], "middle": rob.motor_to_joint[~FRONT_PAIR & ~REAR_PAIR],
                 "rear": rob.motor_to_joint[REAR_PAIR]}
    slips: dict[str, list[float]] = {}
    reversed_ = []
    for name, legs in positions.items():
        slips[name] = []
        for j in np.unique(legs):
            for a, b in intervals(contact[:, j]):
                if a < k1 or b > k2 or b - a < 2:
                    continue
                turn = (hip[b - 1, j] + pitch[b - 1]) - (hip[a, j] + pitch[a])
                slips[name].append(float(toes[b - 1, j, 0] - toes[a, j, 0] - r * turn))
                if name != "middle":
                    reversed_.append(bool(hip_speed[a:b, j].min() < -REVERSAL_SPEED))
    every = np.abs(np.concatenate([slips[n] for n in slips])) if any(slips.values()) else np.zeros(0)
    k0 = int(round(controller.start_time / log.period))
    ran = slice(k0, log.n)
    return {
        "pitch_range_deg": float(np.degrees(np.ptp(pitch[k1:k2]))) if k2 > k1 else float("nan"),
        "estimate_error_max_deg": float(np.degrees(np.abs(estimate[ran] - pitch[ran]).max()))
        if log.n > k0 else float("nan"),
        "max_abs_pitch_deg": float(np.degrees(np.abs(pitch[ran]).max())) if log.n > k0 else float("nan"),
        "slip_mm": _slip(every),
        "slip_front_mm": _slip(np.abs(slips["front"])), "slip_middle_mm": _slip(np.abs(slips["middle"])),
        "slip_rear_mm": _slip(np.abs(slips["rear"])),
        "skid_share": float(np.mean(every > SKID_SLIP)) if every.size else float("nan"),
        "reversal_share": float(np.mean(reversed_)) if reversed_ else float("nan"),
        "command_mean_abs": float(np.abs(command[k1:k2]).mean()) if k2 > k1 else float("nan"),
        "command_limited_share": controller.limited_steps / controller.active_steps if controller.active_steps else 0.0,
    }


def _slip(values: np.ndarray) -> float:
    return float(np.mean(values) * 1e3) if np.size(values) else float("nan")


def pitch_pronking(params: RobotParams, settings: PitchPronkSettings = PitchPronkSettings(), *, seed: int = 0,
                   progress: Progress | None = None, workers: int = 1) -> PitchPronking:
    """Every method's trials (the same seeded runs, as batches on ``workers`` threads) and summary, and run 1's
    log and controller per method."""
    settings.validate()
    feedback = PitchGains.of(params).scaled(settings.gain_scale)
    trials, summaries, examples = [], [], {}
    total = settings.runs * len(settings.methods)
    for method in settings.methods:
        rows, kinds = [], []
        for first in range(0, settings.runs, BATCH):
            batch = range(first, min(first + BATCH, settings.runs))
            report = None if progress is None else (lambda done, before=len(trials) + first, n=len(batch):
                                                    progress(before + done * n, total))
            for i, run in zip(batch, timed_trials(params, batch, settings, factory(settings, method, feedback),
                                                  seed=seed, workers=workers, progress=report)):
                rows.append({"method": method, **run.row})
                kinds.append(run.failure_kind)
                if i == 0:
                    examples[method] = (run.log, run.controller)
        trials.extend(rows)
        summaries.append(summarise(method, rows, kinds))
    return PitchPronking(summaries, trials, findings(summaries), feedback, settings, seed, examples)


@dataclass
class PitchPronking(Result):
    """Per method the summary (:func:`summarise`) and every trial's row, §5.5's comparison (:func:`findings`),
    the feedback gains and run 1's (log, controller) per method for the figure; files: the trials' and the
    summaries' tables, the JSON and the figure."""

    summaries: list[dict]
    trials: list[dict]
    findings: dict
    feedback: PitchGains
    settings: PitchPronkSettings
    seed: int
    examples: dict[str, tuple[RunLog, PitchControlledPronk]]
    folder: Path | None = None     # where write() put the files

    stem = "pitch_pronk"
    columns = TRIAL_COLUMNS

    @property
    def gyro(self) -> str:
        """The gyro the controllers read (the preset their calibration is of)."""
        return next(iter(self.examples.values()))[1].reads()["gyro"]

    def to_json(self) -> dict:
        s, g = self.settings, self.feedback
        return {
            "summary": self.summaries, "trials": self.trials, "findings": self.findings,
            "gains": {"kp_nm_per_rad": g.kp, "kd_nms_per_rad": g.kd, "plane_rad_per_rad": g.plane,
                      "scale": s.gain_scale},
            "signs": "pitch and N about +y, positive nose down (the thesis's gamma = -pitch); plane + = front toes lower",
            "gyro": self.gyro, "thesis_table6": TABLE6,
            "settings": {"runs": s.runs, "run_up_m": s.run_up, "distance_m": s.distance, "timeout_s": s.timeout,
                         "start_delay_s": s.start_delay, "start_spread_s": s.start_spread, "seed": self.seed,
                         "model": s.model, "skid_slip_m": SKID_SLIP, "reversal_speed_radps": REVERSAL_SPEED},
        }

    def rows(self) -> list[dict]:
        return self.trials

    def write(self, out: Path | None) -> list[Path]:
        """``pitch_pronk.csv`` (the trials), ``pitch_pronk_summary.csv`` and ``pitch_pronk.json``."""
        written = super().write(out)
        write_csv(out / "pitch_pronk_summary.csv", self.summaries, SUMMARY_COLUMNS)
        self.folder = out
        return [*written, out / "pitch_pronk_summary.csv"]

    def figures(self, out: Path | None) -> list[Path]:
        from rhex.plotting.pitch import plot_pitch

        plot_pitch(self.examples, out / "pitch_pronk.png",
                   f"Run 1 per method ({self.settings.model}; gyro {self.gyro})")
        return [out / "pitch_pronk.png"]

    def report(self) -> str:
        g = self.feedback
        lines = [format_table(self.summaries, SUMMARY_COLUMNS,
                              title=f"Pitch feedback in the pronk, {self.settings.runs} runs per method (speed, power, "
                                    "ε over successful runs; timed_*: every run that crossed both lines)"),
                 f"gains: kp {g.kp:.3g} N*m/rad, kd {g.kd:.3g} N*m*s/rad, plane {g.plane:.3g} rad/rad (scale "
                 f"{self.settings.gain_scale:g}); command_mean_abs: |N| in N*m (kinematic) or |plane| in rad; skid: a "
                 f"contact slipping over {SKID_SLIP * 1e3:g} mm; reversal: a front/rear stance with the hip turning "
                 f"forwards faster than {REVERSAL_SPEED:g} rad/s"]
        lines += [f"{s['method']} failures: " + "; ".join(f"{n} x {why}" for why, n in s["failures"].items())
                  for s in self.summaries if s["failures"]]
        lines.append("§5.5: plane control 'appeared to disturb the robot's touchdown angles enough to cause "
                     "skidding'; kinematic control 'disrupted the backward motion of the legs during stance with "
                     "forward torques'.")
        lines.append(f"wrote {self.folder}/pitch_pronk.csv, pitch_pronk_summary.csv, pitch_pronk.json, pitch_pronk.png")
        return "\n".join(lines)


def summarise(method: str, rows: list[dict], failure_kinds: list[str]) -> dict:
    """One method's success rate, speed, power and ε (successful and all timed runs), pitch range, diagnosis;
    its failures counted by kind (:attr:`rhex.experiments.speed_trials.TimedRun.failure_kind`)."""
    good = [r for r in rows if r["success"]]
    timed = [r for r in rows if "elapsed_s" in r]

    def mean(key: str, among: list[dict]) -> float:
        return mean_std(r[key] for r in among if key in r)["mean"]

    reasons = Counter(kind for kind in failure_kinds if kind)
    return {
        "method": method, "runs": len(rows), "successes": len(good), "success_rate": len(good) / len(rows),
        "speed_mps": mean("speed_mps", good), "power_w": mean("power_w", good),
        "specific_resistance": mean("specific_resistance", good),
        "timed_runs": len(timed), "timed_speed_mps": mean("speed_mps", timed), "timed_power_w": mean("power_w", timed),
        "timed_specific_resistance": mean("specific_resistance", timed),
        "pitch_range_deg": mean("pitch_range_deg", rows), "estimate_error_max_deg": mean("estimate_error_max_deg", rows),
        "slip_mm": mean("slip_mm", rows), "slip_front_mm": mean("slip_front_mm", rows),
        "slip_rear_mm": mean("slip_rear_mm", rows), "skid_share": mean("skid_share", rows),
        "reversal_share": mean("reversal_share", rows), "command_mean_abs": mean("command_mean_abs", rows),
        "command_limited_share": mean("command_limited_share", rows),
        "startup_stubs": sum(bool(r["startup_failure"]) for r in rows),
        "failures": dict(reasons),
    }


def findings(summaries: list[dict]) -> dict:
    """Each method against no feedback, in §5.5's terms: success, skidding (plane), sweep reversals (kinematic)."""
    base = next((s for s in summaries if s["method"] == "none"), None)
    out: dict = {}
    if base is None:
        return {"verdict": "no comparison: run --methods with none"}
    for s in summaries:
        if s["method"] == "none":
            continue
        out[s["method"]] = {
            "successes_change": s["successes"] - base["successes"],
            "pitch_range_change_deg": s["pitch_range_deg"] - base["pitch_range_deg"],
            "skid_share_change": s["skid_share"] - base["skid_share"],
            "reversal_share_change": s["reversal_share"] - base["reversal_share"],
            "slip_change_mm": s["slip_mm"] - base["slip_mm"],
        }
    return out


EXPERIMENT = register(Experiment(
    name="pitch-pronk",
    description="The Table 6 speed trials with the VG941-3D gyro fitted and pitch feedback on its estimate (bias "
                "averaged over a still second before the start, §3.3): none, kinematic pitch control in stance "
                "(Eq. 32, N = -(kp pitch + kd rate)) or touchdown-plane control in flight (Eq. 34, plane = k pitch). "
                "Per method: successes, speed, power, specific resistance, pitch range, toe slip (skidding) and hip "
                "reversals in stance, against §5.5. Signs: pitch and N positive nose down (the thesis's are nose "
                "up); plane positive = front toes lower.",
    settings=PitchPronkSettings, run=pitch_pronking, legs="four-bar", out="runs/pitch-pronk", progress="run",
    batched=True))
