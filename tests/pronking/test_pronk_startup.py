"""``rhex pronk`` judges the steady gait apart from the start-up from standing: the start-up's stubs are
start-up events (exit 0), a steady gait that stubs exits 3 and names it, and a body that cannot pronk says
"no hops" with null statistics, never NaN."""

import json
import math

import pytest

from rhex.experiments.pronk import SETTLE_S
from rhex.experiments.gait import SETTLE_STANCE
from rhex.model import slip
from rhex.params import LEG_SETS, RobotParams

P = RobotParams().with_overrides(LEG_SETS["four-bar"])


def no_nan(text: str) -> dict:
    def refuse(constant):
        raise ValueError(f"{constant} in the JSON")
    return json.loads(text, parse_constant=refuse)


def test_the_start_up_stub_is_a_start_up_event_and_the_run_exits_0(run, tmp_path):
    status, stdout, stderr = run("pronk", "--duration", 4.5, "--json", "--out", tmp_path / "pronk")
    assert status == 0, stderr
    summary = no_nan(stdout)
    startup = summary["startup"]
    assert startup["gait_start_s"] == 0.2
    assert startup["settled"]                                          # the hops settled before the cap
    assert 0.5 < startup["duration_s"] < SETTLE_S                      # measured 1.2-1.5 s
    assert startup["end_s"] == pytest.approx(startup["gait_start_s"] + startup["duration_s"])
    stubs = [e for e in startup["events"] if e["event"] == "toe stub"]
    assert startup["toe_stubs"] == len(stubs) and all(e["time_s"] < startup["end_s"] for e in stubs)
    assert all(e["time_s"] > startup["gait_start_s"] for e in stubs)   # measured: 1-4 stubs, 0.77-1.4 s (none standing)
    assert summary["failure"] == "" and summary["toe_stubs"] == 0      # none in the steady gait
    assert summary["hops"] > 8 and "note" not in summary
    # the steady window starts at the start-up's end: spring-mass stances, not the start-up's long ones
    stance_s = slip.stance_time(P.total_mass, P.total_stiffness)
    assert summary["stance_time_ms"]["mean"] < SETTLE_STANCE * stance_s * 1e3
    assert summary["window_s"] == pytest.approx(4.5 - startup["end_s"], abs=2e-3)


def test_a_steady_gait_that_stubs_exits_3_and_names_the_stub(run, tmp_path):
    """On Table 9's radial legs the hops never settle into a pronk (README, the return map): the robot
    shuffles and stubs a toe every ~0.6 s, after the start-up's cap as before it."""
    status, stdout, stderr = run("pronk", "--legs", "radial", "--duration", 4.5, "--out", tmp_path / "radial")
    assert status == 3, stderr
    failure = next(line for line in stdout.splitlines() if line.startswith("failure:"))
    assert "toe stub" in failure
    t = float(failure.split("at t = ")[1].split(" s")[0])
    record = no_nan((tmp_path / "radial" / "run.json").read_text())
    startup = record["summary"]["startup"]
    assert t >= startup["end_s"] and record["summary"]["toe_stubs"] >= 1
    assert "the steady gait failed: toe stub" in stderr


def test_a_body_too_heavy_to_pronk_says_no_hops_and_writes_no_nan(run, tmp_path):
    """A 30 kg body (four times RHex's) sinks onto the floor: no hops, so no stance or flight times and no
    touchdown latencies to average; the table says "no hops", the JSON has null, and the body on the floor
    after the start-up is the steady gait's failure."""
    status, stdout, stderr = run("pronk", "--set", "body.mass=30", "--duration", 4.5, "--out", tmp_path / "heavy")
    assert "nan" not in stdout.lower()
    for quantity in ("stance time", "flight time", "touchdown detection latency, median / 95 %",
                     "missed / false touchdowns"):
        row = next(line for line in stdout.splitlines() if line.strip().startswith(quantity))
        assert "no hops" in row, row
    summary = no_nan((tmp_path / "heavy" / "run.json").read_text())["summary"]
    assert summary["hops"] == 0 and summary["note"].startswith("no hops")
    assert summary["stance_time_ms"] == {"mean": None, "std": None, "n": 0}
    assert summary["flight_time_ms"]["mean"] is None and summary["ground_clearance_m"]["mean"] is None
    td = summary["touchdown_detection"]
    assert td["latency_ms"] == {"median": None, "p95": None} and td["missed_per_100_hops"] is None
    assert summary["stance_energy"] == {"stances": 0}
    assert summary["sensors"] == {"gyro": None, "accelerometer": None}      # Table 7's open loop reads neither
    assert math.isfinite(summary["power_w"]) and abs(summary["speed_mps"]) < 0.05   # measurable: it stays put
    assert not summary["startup"]["settled"]                           # never settled: cut at the cap
    assert status == 3 and summary["failure"], stderr
