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
from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from rhex.control.pitch_control import FRONT, REAR  # noqa: E402
from rhex.control.pitch_pronk import PitchControlledPronk, PitchGains  # noqa: E402
from rhex.experiments.gait import intervals  # noqa: E402
from rhex.experiments.speed_trials import TABLE6, TrialSettings, timed_run  # noqa: E402
from rhex.experiments.statistics import mean_std  # noqa: E402
from rhex.params import RobotParams  # noqa: E402
from rhex.sensing.gyro import gyro_preset  # noqa: E402
from rhex.simulation import RunLog  # noqa: E402
from rhex.experiments.figures import save_figure  # noqa: E402

GYRO = "vg941-3d"
START_DELAY = 1.4                  # s: 0.4 s settling + §3.3's 1 s bias average (module docstring)
SKID_SLIP = 0.005                  # m, chosen: half the toe sphere's radius; rolling error is a fraction of a mm
REVERSAL_SPEED = 1.0               # rad/s, chosen: a tenth of Table 7's 560 deg/s phase I sweep speed

ControllerFactory = Callable[[RobotParams, float], PitchControlledPronk]


def trial_settings(runs: int, *, timeout: float = 20.0, seed: int = 0) -> TrialSettings:
    """The speed trials' settings with the later start (module docstring); timeout counted from release."""
    return replace(TrialSettings(runs=runs, timeout=timeout, seed=seed), start_delay=START_DELAY)


def timed_trial(params: RobotParams, index: int, settings: TrialSettings, factory: ControllerFactory, *,
                kind: str = "sagittal") -> tuple[dict, RunLog, PitchControlledPronk]:
    """:func:`rhex.experiments.speed_trials.timed_run` with the controller from ``factory(params, start)``
    and the gyro fitted, diagnosed over the timed 2 m (or the whole run after the start); returns the row,
    the log and the controller."""
    run = timed_run(params, index, settings, factory, kind=kind, gyro=gyro_preset(GYRO))
    window = run.window or (int(run.row["start_s"] / run.log.period), run.log.n)
    run.row.update(diagnose(run.log, run.controller, window))
    return run.row, run.log, run.controller


def diagnose(log: RunLog, controller: PitchControlledPronk, window: tuple[int, int]) -> dict:
    """Pitch range, estimate error, toe slip and sweep reversals over log rows ``window`` (module docstring)."""
    k1, k2 = window
    rob = log.robot
    pose = log.body_pose()
    pitch = pose["pitch_rad"]
    estimate = np.array([h[1] for h in controller.history])
    command = np.array([h[2] for h in controller.history])
    hip = log.qpos[: log.n][:, rob.hip_qpos]
    hip_speed = log.qvel[: log.n][:, rob.hip_dof]
    toes, contact = log.toe_positions(), log.contact()
    r = rob.params.leg.toe_radius
    positions = {"front": rob.motor_to_joint[FRONT], "middle": rob.motor_to_joint[~FRONT & ~REAR],
                 "rear": rob.motor_to_joint[REAR]}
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


def factory(method: str, gains: PitchGains | None = None) -> ControllerFactory:
    """A controller factory for one method (gains: :meth:`PitchGains.of` the trial's parameters if None)."""
    return lambda params, start: PitchControlledPronk(params, method, gains, start_time=start)


def pitch_pronking(params: RobotParams, methods: Sequence[str], settings: TrialSettings, *, kind: str = "sagittal",
                   gain_scale: float = 1.0, progress: Callable[[int], None] | None = None) -> tuple[dict, dict]:
    """Every method's trials and summary; returns the result and, per method, run 1's (log, controller)."""
    gains = PitchGains.of(params).scaled(gain_scale)
    trials, summaries, examples = [], [], {}
    done = 0
    for method in methods:
        rows = []
        for i in range(settings.runs):
            row, log, ctl = timed_trial(params, i, settings, factory(method, gains), kind=kind)
            rows.append({"method": method, **row})
            if i == 0:
                examples[method] = (log, ctl)
            done += 1
            if progress is not None:
                progress(done)
        trials.extend(rows)
        summaries.append(summarise(method, rows))
    result = {
        "summary": summaries, "trials": trials, "findings": findings(summaries),
        "gains": {"kp_nm_per_rad": gains.kp, "kd_nms_per_rad": gains.kd, "plane_rad_per_rad": gains.plane,
                  "scale": gain_scale},
        "signs": "pitch and N about +y, positive nose down (the thesis's gamma = -pitch); plane + = front toes lower",
        "gyro": GYRO, "thesis_table6": TABLE6,
        "settings": {"runs": settings.runs, "run_up_m": settings.run_up, "distance_m": settings.distance,
                     "timeout_s": settings.timeout, "start_delay_s": settings.start_delay,
                     "start_spread_s": settings.start_spread, "seed": settings.seed, "model": kind,
                     "skid_slip_m": SKID_SLIP, "reversal_speed_radps": REVERSAL_SPEED},
    }
    return result, examples


def summarise(method: str, rows: list[dict]) -> dict:
    """One method's success rate, speed, power and ε (successful and all timed runs), pitch range, diagnosis."""
    good = [r for r in rows if r["success"]]
    timed = [r for r in rows if "elapsed_s" in r]

    def mean(key: str, among: list[dict]) -> float:
        return mean_std(r[key] for r in among if key in r)["mean"]

    reasons = Counter(r["failure"].split(" at t =")[0] for r in rows if r["failure"])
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


def plot_pitch(examples: dict, path: Path, title: str) -> None:
    """Run 1 of each method: true pitch (solid) and the gyro's estimate (dashed) against time, + nose down."""
    fig, ax = plt.subplots(figsize=(8, 4))
    for i, (method, (log, ctl)) in enumerate(examples.items()):
        estimate = np.degrees([h[1] for h in ctl.history])
        ax.plot(log.time, np.degrees(log.body_pose()["pitch_rad"]), color=f"C{i}", lw=0.9, label=f"{method}: true")
        ax.plot(log.time, estimate, color=f"C{i}", lw=0.9, ls="--", label=f"{method}: gyro estimate")
        ax.axvline(ctl.start_time, color=f"C{i}", lw=0.6, ls=":")
    ax.set_xlabel("time (s); dotted: pronk start")
    ax.set_ylabel("pitch (deg, + nose down)")
    ax.set_title(title, fontsize="medium")
    ax.legend(fontsize="x-small", ncol=2, loc="best")
    save_figure(fig, path)
