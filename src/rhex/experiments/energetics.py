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

The command pronks on the robot it is given (``--legs``, default four-bar: RHex pronked on them, ch. 6)
and walks on the radial legs (§1.3's walk is a radial leg's): the walking points' robot is the given
one moved onto the radial leg set (:func:`rhex.params.on_leg_set`), ``--params`` and ``--set`` values
applying to both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

from rhex.control.pronk import PronkController, PronkGait, ServoGains
from rhex.control.touchdown import TouchdownSettings
from rhex.control.tripod import WalkGains
from rhex.errors import InputError
from rhex.experiments.contract import Experiment, Progress, Result, register
from rhex.experiments.gait import gait_summary
from rhex.experiments.speed_trials import TABLE6
from rhex.experiments.walking import THESIS_SPEED_MPS, WalkSettings
from rhex.experiments.walking import walks as walk_runs
from rhex.params import RobotParams, on_leg_set
from rhex.settings import Namer, Settings, setting
from rhex.simulation import Run, run_batch

WALK_PERIODS = (0.35, 0.45, 0.6, 0.8)            # s, duty 0.5, sweep 45 deg, offset 0
PRONK_ANGLE_SHIFTS = (-4.0, -2.0, 0.0, 2.0, 4.0)  # deg added to Table 7's touchdown angles
THESIS_PRONK_EPSILON = 1.85                      # Table 6 mean (§4.6)
# Table 6 prints 15 of its 20 trials; their slowest and fastest speed (m/s) and lowest and highest ε
TABLE6_SPANS = ((0.82078, 1.1009), (1.6102, 2.1912))
THESIS_EPSILON_BOUND = 2.0    # §4.8: the pronk is one of two gaits "to achieve a specific resistance less than 2.0"
MIN_SETTLE_S = 0.5                               # s, the shortest settling time (chosen)
MIN_MEASURED_S = 1.0                             # s, the shortest measurement (chosen)


@dataclass(frozen=True)
class EnergeticsSettings(Settings):
    """How long each gait runs and when its measurement starts; the controllers' settings."""

    duration: float = setting(8.0, "s", f"simulated time per gait (above {MIN_SETTLE_S + MIN_MEASURED_S:g} s: "
                              f"{MIN_SETTLE_S:g} s settling and {MIN_MEASURED_S:g} s measured)",
                              low=MIN_SETTLE_S + MIN_MEASURED_S, high=600.0)
    settle: float = setting(2.0, "s", "measure from this long after the start", low=MIN_SETTLE_S, low_open=False)
    gait: PronkGait = setting(doc="the pronking points' gait before the touchdown-angle shifts (Table 7)",
                              default_factory=PronkGait, cli=False)
    gains: ServoGains = setting(doc="the pronking servo gains per phase (§4.5)", default_factory=ServoGains, cli=False)
    touchdown: TouchdownSettings = setting(doc="the current-based touchdown detector (§4.5, Fig. 36)",
                                           default_factory=TouchdownSettings, cli=False)
    walk_gains: WalkGains = setting(doc="the walking hips' PD gains (chosen)", default_factory=WalkGains, cli=False)

    def check(self, name: Namer) -> None:
        if self.settle >= self.duration - MIN_MEASURED_S:
            raise InputError(f"{name.of('settle')} = {name.show('settle', self.settle)} is out of range; allowed: "
                             f"{MIN_SETTLE_S:g} s to {MIN_MEASURED_S:g} s less than {name.of('duration')}")


def energetics(params: RobotParams, settings: EnergeticsSettings = EnergeticsSettings(), *, seed: int = 0,
               progress: Progress | None = None, workers: int = 1) -> Energetics:
    """Walking (on ``params`` moved onto the radial legs) and pronking (on ``params``) points: speed, power, ε,
    each measured from ``settings.settle`` to the end of its run (§4.8)."""
    walking = on_leg_set(params, "radial")
    timing = {"duration": settings.duration, "settle": settings.settle, "gains": settings.walk_gains}
    walks = [(f"period {T:g} s, duty 0.5, sweep 45 deg", WalkSettings(T, 0.5, math.radians(45), 0.0, **timing))
             for T in WALK_PERIODS] + [("RHexLib (0.53 s, duty 0.6226, sweep 40 deg)", WalkSettings(**timing))]
    total = len(walks) + len(PRONK_ANGLE_SHIFTS)
    rows = [_row("walk", label, summary) for (label, _), (_, summary) in
            zip(walks, walk_runs(walking, [s for _, s in walks], seed=seed, workers=workers))]
    if progress:
        progress(len(rows), total)
    front, back = settings.gait.front, settings.gait.back
    runs = [Run(PronkController(params, replace(front, touchdown_angle=front.touchdown_angle + math.radians(shift)),
                                replace(back, touchdown_angle=back.touchdown_angle + math.radians(shift)),
                                gains=settings.gains, touchdown=settings.touchdown), settings.duration, seed=seed)
            for shift in PRONK_ANGLE_SHIFTS]
    for shift, log in zip(PRONK_ANGLE_SHIFTS, run_batch(params, "3d", runs, workers=workers)):
        label = "Table 7" if shift == 0 else f"Table 7, touchdown angles {shift:+g} deg"
        rows.append(_row("pronk", label, gait_summary(log, start=settings.settle)))
    if progress:
        progress(len(rows), total)
    return Energetics(rows, params.ground.surface, settings, seed,
                      {"damping_nspm": params.leg.damping, "compliance_angle_deg": math.degrees(params.leg.compliance_angle)})


def _row(gait: str, label: str, summary: dict) -> dict:
    return {"gait": gait, "parameters": label, "speed_mps": summary.get("speed_mps", float("nan")),
            "power_w": summary.get("power_w", float("nan")),
            "specific_resistance": summary.get("specific_resistance", float("nan")),
            "failure": summary.get("failure", "")}


@dataclass
class Energetics(Result):
    """Every gait's point (speed, power, ε, failure) and the comparison the thesis draws (§4.8: pronking is
    cheaper than walking); files: the table, its JSON and Fig. 44 redrawn."""

    points: list[dict]
    surface: str                 # ground.surface
    settings: EnergeticsSettings
    seed: int
    pronking_leg: dict           # the pronking legs' damping and compliance angle

    stem = "energetics"
    columns = ("gait", "parameters", "speed_mps", "power_w", "specific_resistance", "failure")

    @property
    def title(self) -> str:
        return f"Specific resistance against speed, 3D model, {self.surface} (Fig. 44)"

    def lowest(self, gait: str) -> float:
        """The lowest finite ε among ``gait``'s points (NaN if none)."""
        eps = [r["specific_resistance"] for r in self.points
               if r["gait"] == gait and math.isfinite(r["specific_resistance"])]
        return min(eps) if eps else float("nan")

    def to_json(self) -> dict:
        best_walk, best_pronk = self.lowest("walk"), self.lowest("pronk")
        return {"points": self.points, "lowest_walking_epsilon": best_walk, "lowest_pronking_epsilon": best_pronk,
                "pronking_cheaper": bool(best_pronk < best_walk),
                "thesis": {"pronking_epsilon": THESIS_PRONK_EPSILON, "pronking_cheaper": True},
                "settings": {"model": "3d", "surface": self.surface, "duration_s": self.settings.duration,
                             "settle_s": self.settings.settle, "seed": self.seed, "pronking_leg": self.pronking_leg}}

    def rows(self) -> list[dict]:
        return self.points

    def report(self) -> str:
        return (super().report() + f"\nlowest ε: walking {self.lowest('walk'):.2f}, pronking {self.lowest('pronk'):.2f} "
                f"(thesis: pronking {THESIS_PRONK_EPSILON}, cheaper than walking)")

    def figures(self, out: Path | None) -> list[Path]:
        from rhex.plotting.energetics import energetics_figure

        energetics_figure(self, out / "energetics.png", thesis_pronk=(TABLE6["speed_mps"], THESIS_PRONK_EPSILON),
                          thesis_pronk_ranges=TABLE6_SPANS, thesis_epsilon_bound=THESIS_EPSILON_BOUND,
                          thesis_walk_speed=THESIS_SPEED_MPS)
        return [out / "energetics.png"]


EXPERIMENT = register(Experiment(
    name="energetics",
    description="Walk (tripod, several periods) and pronk (Table 7 and touchdown-angle variants) in the 3D model on "
                "the ground.surface floor (default linoleum); table, CSV, JSON and a PNG of specific resistance "
                "against speed (§4.8, Fig. 44). The pronking points use --legs (default four-bar, RHex's pronking "
                "legs, ch. 6), the walking points the radial legs; --params and --set apply to both.",
    settings=EnergeticsSettings, run=energetics, legs="four-bar", out="runs/energetics", progress="gait",
    batched=True))
