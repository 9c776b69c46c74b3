"""Specific resistance against speed for walking and pronking (§4.8, Fig. 44), in the 3D model.

ε = P / (m g v) with P the mean electrical power the battery delivers (the
thesis measured it at the battery, §4.8), m the robot's total mass and v the
mean forward speed. Walking: the tripod walk at several clock periods
(duty 0.5, 45 deg sweep: the statically stable family of ``rhex walk-sweep``)
and at RHexLib's parameters. Pronking: the Table 7 gait and the same gait
with the front and back touchdown angles moved together by -4 to +4 deg, to
span a range of speeds; each point says whether the run had a failure
(flip, body strike, toe stub), since an unsuccessful run's ε still measures
what the gait cost.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from rhex.control.pronk import TABLE7_BACK, TABLE7_FRONT, PronkController  # noqa: E402
from rhex.control.tripod import RHEXLIB_GAIT, TripodGait  # noqa: E402
from rhex.experiments.gait import gait_summary  # noqa: E402
from rhex.experiments.walking import WalkSettings, walk  # noqa: E402
from rhex.params import LEG_SETS, RobotParams  # noqa: E402
from rhex.simulation import Simulation  # noqa: E402
from rhex.experiments.figures import save_figure  # noqa: E402

WALK_PERIODS = (0.35, 0.45, 0.6, 0.8)            # s, duty 0.5, sweep 45 deg, offset 0
PRONK_ANGLE_SHIFTS = (-4.0, -2.0, 0.0, 2.0, 4.0)  # deg added to Table 7's touchdown angles
THESIS_PRONK_EPSILON = 1.85                      # Table 6 mean (§4.6)


def energetics(params: RobotParams, *, pronk_params: RobotParams | None = None, duration: float = 8.0,
               settle: float = 2.0, seed: int = 0, progress: Callable[[int], None] | None = None) -> dict:
    """Walking (on ``params``) and pronking (on ``pronk_params``, default ``params`` on the four-bar legs:
    RHex pronked on them, ch. 6) points (speed, power, ε) and the comparison the thesis draws (§4.8)."""
    pronk_params = params.with_overrides(LEG_SETS["four-bar"]) if pronk_params is None else pronk_params
    rows = []
    walks = [("walk", f"period {T:g} s, duty 0.5, sweep 45 deg", TripodGait(T, 0.5, math.radians(45), 0.0))
             for T in WALK_PERIODS] + [("walk", "RHexLib (0.53 s, duty 0.6226, sweep 40 deg)", RHEXLIB_GAIT)]
    for gait_name, label, gait in walks:
        summary, _ = walk(params, gait, WalkSettings(duration=duration, settle=settle, seed=seed))
        rows.append(_row(gait_name, label, summary))
        if progress:
            progress(len(rows))
    for shift in PRONK_ANGLE_SHIFTS:
        front = replace(TABLE7_FRONT, touchdown_angle=TABLE7_FRONT.touchdown_angle + math.radians(shift))
        back = replace(TABLE7_BACK, touchdown_angle=TABLE7_BACK.touchdown_angle + math.radians(shift))
        log = Simulation(pronk_params, "3d", seed=seed).run(PronkController(pronk_params, front, back), duration)
        summary = gait_summary(log, start=settle)
        label = "Table 7" if shift == 0 else f"Table 7, touchdown angles {shift:+g} deg"
        rows.append(_row("pronk", label, summary))
        if progress:
            progress(len(rows))
    walk_eps = [r["specific_resistance"] for r in rows if r["gait"] == "walk" and math.isfinite(r["specific_resistance"])]
    pronk_eps = [r["specific_resistance"] for r in rows if r["gait"] == "pronk" and math.isfinite(r["specific_resistance"])]
    best_walk, best_pronk = (min(walk_eps) if walk_eps else float("nan")), (min(pronk_eps) if pronk_eps else float("nan"))
    return {"points": rows, "lowest_walking_epsilon": best_walk, "lowest_pronking_epsilon": best_pronk,
            "pronking_cheaper": bool(best_pronk < best_walk), "thesis": {"pronking_epsilon": THESIS_PRONK_EPSILON,
                                                                        "pronking_cheaper": True},
            "settings": {"model": "3d", "surface": params.ground.surface, "duration_s": duration,
                         "settle_s": settle, "seed": seed,
                         "pronking_leg": {"damping_nspm": pronk_params.leg.damping,
                                          "compliance_angle_deg": math.degrees(pronk_params.leg.compliance_angle)}}}


def _row(gait: str, label: str, summary: dict) -> dict:
    return {"gait": gait, "parameters": label, "speed_mps": summary.get("speed_mps", float("nan")),
            "power_w": summary.get("power_w", float("nan")),
            "specific_resistance": summary.get("specific_resistance", float("nan")),
            "failure": summary.get("failure", "")}


def energetics_figure(result: dict, path: Path) -> None:
    """Fig. 44: specific resistance against speed, walking and pronking."""
    fig, ax = plt.subplots(figsize=(7, 5))
    for gait, marker in (("walk", "o"), ("pronk", "s")):
        pts = [r for r in result["points"] if r["gait"] == gait and math.isfinite(r["specific_resistance"])]
        ok = [r for r in pts if not r["failure"]]
        bad = [r for r in pts if r["failure"]]
        ax.plot([r["speed_mps"] for r in ok], [r["specific_resistance"] for r in ok], marker, label=f"{gait}")
        if bad:
            ax.plot([r["speed_mps"] for r in bad], [r["specific_resistance"] for r in bad], marker, mfc="none",
                    label=f"{gait} (run had a failure)")
    ax.axhline(THESIS_PRONK_EPSILON, ls="--", c="grey", label="thesis pronking, Table 6")
    ax.set_xlabel("speed (m/s)")
    ax.set_ylabel("specific resistance ε = P/(m g v)")
    ax.set_yscale("log")
    ax.set_title(f"Energetics of walking and pronking, 3D model on {result['settings']['surface']} (cf. Fig. 44)")
    ax.legend(fontsize="small")
    save_figure(fig, path)
