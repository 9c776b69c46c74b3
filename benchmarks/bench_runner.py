"""Speed of the simulation: raw MuJoCo stepping against the full 1 kHz runner, one robot and batches.

Per model (``sagittal``, ``3d``), real-time factors (simulated robot-seconds per wall second):

* ``raw_rtf``: ``mj_step`` alone on the same model and scene, replaying the physics of the pronk
  below (its recorded actuator inputs per substep, from the same start; the replay is checked to end
  in the same state, to the bit): what the engine costs for that motion, with nothing else;
* ``stand_rtf``: the runner with the stand controller;
* ``pronk_rtf``: the runner with the pronking controller (Table 7), plant, sensors, checks and log;
* ``batch_pronk_rtf``: 64 pronking robots in lockstep (seeds and start times differ), one thread;
* ``batch_pronk_rtf_threads``: the same on 2 threads;
* ``closed_pronk_rtf`` and ``batch_closed_rtf``: the closed-loop pronk (its launch, its VG941-3D gyro read
  as it runs), one robot and 64 in lockstep on one thread;

their ratios to ``raw_rtf``, and at the top level the wall time of ``rhex --help`` and of
``rhex slip --json`` (new processes, best of 3). Everything is measured in one run, so the ratios hold
while this machine's load changes its absolute timings. Targets: ``pronk_rtf >= 0.5 raw_rtf``,
``batch_pronk_rtf >= 0.8 raw_rtf``.

    python3 benchmarks/bench_runner.py [--duration S] [--robots N] [--json]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

import mujoco
import numpy as np

from rhex.control import HoldPosture
from rhex.control.closed_loop import ClosedLoopPronk
from rhex.control.pronk import PronkController
from rhex.params import RobotParams
from rhex.simulation import InitialState, Run, Simulation, fitted_sensors, run_batch
from rhex.simulation import runner

TARGETS = {"pronk_rtf": 0.5, "batch_pronk_rtf": 0.8}    # of raw_rtf (issue 14)
RATIOS = ("stand_rtf", "pronk_rtf", "batch_pronk_rtf", "batch_pronk_rtf_threads", "closed_pronk_rtf",
          "batch_closed_rtf")


def wall(f, repeats: int = 3) -> float:
    """Best wall time of ``repeats`` calls of ``f``, s."""
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - start)
    return best


def recorded_pronk(params: RobotParams, kind: str, duration: float) -> tuple[Simulation, np.ndarray, np.ndarray,
                                                                           np.ndarray]:
    """A pronk whose actuator inputs (ctrl and the affine bias, per substep) are recorded as MuJoCo is stepped."""
    sim = Simulation(params, kind)
    ctrl, bias = [], []
    init = runner._Physics.__init__

    def recording(physics, *args):
        init(physics, *args)
        step = physics.step

        def recorded_step(ids):
            ctrl.append(physics.ctrl[0].copy())
            bias.append(physics.bias[0, :, 2].copy())
            step(ids)

        physics.step = recorded_step

    runner._Physics.__init__ = recording
    try:
        log = sim.run(PronkController(params), duration)
    finally:
        runner._Physics.__init__ = init
    assert log.complete
    return sim, np.array(ctrl), np.array(bias), sim.data.qpos.copy()      # the state the run ended in


def raw_rtf(params: RobotParams, kind: str, duration: float) -> float:
    sim, ctrl, bias, end = recorded_pronk(params, kind, duration)
    m, d = sim.model, mujoco.MjData(sim.model)

    def replay():
        sim.robot.set_standing(d)
        for c, b in zip(ctrl, bias):
            d.ctrl[:] = c
            m.actuator_biasprm[:, 2] = b
            mujoco.mj_step(m, d)

    elapsed = wall(replay)
    assert np.array_equal(d.qpos, end), "the replay left the pronk's motion"
    return duration / elapsed


def pronk_runs(params: RobotParams, robots: int, duration: float, closed: bool = False) -> list[Run]:
    """Pronks of one kind; the closed loops stand 0.3 s longer first (their gyro bias) and carry their gyro."""
    rng = np.random.default_rng(0)
    runs = []
    for i in range(robots):
        start, pitch = 0.2 + 0.05 * rng.uniform(-1, 1), float(np.radians(1) * rng.uniform(-1, 1))
        controller = (ClosedLoopPronk(params, start_time=start + 0.3) if closed else
                      PronkController(params, start_time=start))
        runs.append(Run(controller, duration, InitialState(pitch=pitch), seed=i, **fitted_sensors(controller)))
    return runs


def startup(args: list[str]) -> float:
    command = [sys.executable, "-m", "rhex", *args]
    return wall(lambda: subprocess.run(command, check=True, capture_output=True))


def measure(kind: str, duration: float, robots: int) -> dict:
    params = RobotParams()
    for closed in (False, True):                                          # compile the kernels once
        run_batch(params, kind, pronk_runs(params, 2, 0.6, closed), workers=2)
    raw = raw_rtf(params, kind, duration)
    sim = Simulation(params, kind)
    out = {"raw_rtf": raw,
           "stand_rtf": duration / wall(lambda: sim.run(HoldPosture(), duration)),
           "pronk_rtf": duration / wall(lambda: sim.run(PronkController(params), duration)),
           "closed_pronk_rtf": duration / wall(lambda: run_batch(params, kind, pronk_runs(params, 1, duration, True)))}
    for name, workers, closed in (("batch_pronk_rtf", 1, False), ("batch_pronk_rtf_threads", 2, False),
                                  ("batch_closed_rtf", 1, True)):
        logs = []
        elapsed = wall(lambda: logs.append(run_batch(params, kind, pronk_runs(params, robots, duration, closed),
                                                     workers=workers)), repeats=1)
        assert all(log.complete for log in logs[0])
        out[name] = robots * duration / elapsed
    out.update({f"{name}_ratio": out[name] / raw for name in RATIOS})
    out["targets_met"] = all(out[f"{name}_ratio"] >= target for name, target in TARGETS.items())
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--duration", type=float, default=3.0, help="simulated seconds per run (default 3)")
    parser.add_argument("--robots", type=int, default=64, help="robots in a batch (default 64)")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = parser.parse_args()
    result = {kind: measure(kind, args.duration, args.robots) for kind in ("sagittal", "3d")}
    result["startup_help_s"] = startup(["--help"])
    result["startup_slip_s"] = startup(["slip", "--json"])
    result["robots"], result["duration_s"] = args.robots, args.duration
    if args.json:
        print(json.dumps(result, indent=2))
        return
    names = ("raw_rtf", *RATIOS)
    print(f"{'model':>9} " + " ".join(f"{n:>24}" for n in names))
    for kind in ("sagittal", "3d"):
        r = result[kind]
        cells = [f"{r['raw_rtf']:.1f}"] + [f"{r[n]:.1f} ({r[n + '_ratio']:.2f})" for n in names[1:]]
        print(f"{kind:>9} " + " ".join(f"{c:>24}" for c in cells))
    print(f"rhex --help {result['startup_help_s']:.2f} s; rhex slip --json {result['startup_slip_s']:.2f} s")


if __name__ == "__main__":
    main()
