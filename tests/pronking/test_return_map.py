"""The one-stance return map and the damped spring-mass rebound it is measured against."""

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rhex.control import HoldPosture
from rhex.experiments import return_map as rm
from rhex.experiments.drop_test import run_drop
from rhex.model import slip
from rhex.params import RobotParams
from rhex.plotting import return_map as rm_plot
from rhex.simulation import Simulation

P = RobotParams()
K, G = 6 * P.leg.stiffness, P.sim.gravity


def test_drop_rebound_is_elastic_without_damping():
    _, v = slip.drop_rebound(8.0, 11400, 1e-9, G, 0.2)
    assert v == pytest.approx(math.sqrt(2 * G * 0.2), rel=1e-6)      # energy is conserved


def test_drop_rebound_matches_an_ode_integration():
    m, c, h = P.sprung_mass, 6 * P.leg.damping, 0.02
    t_lo, v_lo = slip.drop_rebound(m, K, c, G, h)

    def leg_force(t, y):
        return K * y[0] + c * y[1]
    leg_force.terminal, leg_force.direction = True, -1
    sol = solve_ivp(lambda t, y: [y[1], G - (K * y[0] + c * y[1]) / m], (0, 1), [0.0, math.sqrt(2 * G * h)],
                    events=leg_force, rtol=1e-10, atol=1e-12)
    assert sol.t_events[0][0] == pytest.approx(t_lo, rel=1e-6)
    assert -sol.y_events[0][0][1] == pytest.approx(v_lo, rel=1e-6)


@pytest.mark.parametrize("damping", [16.28, 2.0])
def test_simulated_drop_rebounds_like_the_damped_spring_mass(damping):
    """Legs held straight, 5 cm drop: MuJoCo's vertical restitution is the closed form's less at most 0.035
    (the unsprung toes' impact and the floor's softness take a little more), and its stance is the
    closed form's plus a few ms (the soft floor is a spring in series with the legs')."""
    p = dataclasses.replace(P, leg=dataclasses.replace(P.leg, damping=damping, compliance_angle=0.0))   # radial
    h = 0.05
    _, log = run_drop(Simulation(p), HoldPosture(0.0), height=h, pitch=0.0, leg_angle=0.0)
    on = log.contact().any(axis=1)
    a = int(np.flatnonzero(on)[0])
    b = a + int(np.flatnonzero(~on[a:])[0])
    vz = log.body_pose()["vz_mps"]
    measured = -vz[b] / vz[a]
    t_lo, v_lo = slip.drop_rebound(p.sprung_mass, K, 6 * damping, G, h)
    closed = v_lo / math.sqrt(2 * G * h)
    assert 0.0 < closed - measured < 0.035          # measured 0.018 (16.28 N*s/m), 0.032 (2 N*s/m)
    stance_excess_ms = ((b - a) * log.period - t_lo) * 1e3
    assert 0.0 < stance_excess_ms < 5.0             # measured 2.0 ms, 1.5 ms (1 ms samples)


def test_return_map_command(run, tmp_path):
    """The README's findings. On the four-bar legs (spring tilted 34 deg) the stance takes 0.6 and 1.0 m/s
    touchdowns to about 1 m/s, Table 6's speed; on radial legs it takes both to about 0.8 m/s (with Table 9's
    damping per leg, from 1 m/s the robot falls back). With Table 9's damping per leg no stance gives back
    80 % of its vertical speed; read as the six legs' together every four-bar stance gives back more than it
    took. Every stance that holds its speed gives back more than passive radial legs would."""
    status, out, _ = run("return-map", "--damping", "16.28", "--damping", "2.7133", "--compliance-angle", "0",
                         "--compliance-angle", "34.38", "--forward-speed", "0.6", "--forward-speed", "1.0",
                         "--out", tmp_path, "--json")
    assert status == 0
    rows = json.loads(out)["rows"]
    assert len(rows) == 8
    assert all(r["touchdown_vz_mps"] == pytest.approx(-0.6, abs=0.01) for r in rows)   # lands as asked
    at = {(r["forward_speed_mps"], round(r["compliance_angle_deg"]), r["damping_nspm"]): r for r in rows}
    for r in rows:                                  # the passive column is the damped spring-mass, recomputed
        v_td = -r["touchdown_vz_mps"]
        _, v_lo = slip.drop_rebound(P.sprung_mass, K, 6 * r["damping_nspm"], G, v_td ** 2 / (2 * G))
        assert r["passive_restitution"] == pytest.approx(v_lo / v_td, rel=1e-9)
    for v in (0.6, 1.0):
        per_leg, together = at[v, 34, 16.28], at[v, 34, 2.7133]
        assert per_leg["restitution"] < 0.8                                  # measured 0.71, 0.64
        assert together["restitution"] > 1.0                                 # measured 1.16, 1.08
        for r in (per_leg, together):                                        # measured 0.98-1.05 m/s
            assert 0.95 < r["liftoff_vx_mps"] < 1.1
        assert 0.7 < at[v, 0, 2.7133]["liftoff_vx_mps"] < 0.85               # radial: measured 0.77
    held = [r for r in rows if r["liftoff_vx_mps"] is not None and r["liftoff_vx_mps"] > 0.5]
    assert len(held) == 7 and all(r["restitution"] > r["passive_restitution"] for r in held)   # the hips add
    assert all(r["outcome"] == "liftoff" and r["liftoff_vz_mps"] > 0 for r in held)
    radial = at[0.6, 0, 16.28]                                   # Table 9's radial leg: the hop dies, ~0.8 m/s
    assert radial["restitution"] < 0.8 and 0.7 < radial["liftoff_vx_mps"] < 0.9       # measured 0.65, 0.83
    fell = at[1.0, 0, 16.28]                                     # from 1 m/s it falls back: no liftoff, no numbers
    assert fell["outcome"] == "falls back"
    assert all(fell[key] is None for key in ("liftoff_vx_mps", "liftoff_vz_mps", "liftoff_pitch_deg",
                                              "stance_time_ms", "restitution"))
    assert fell["passive_restitution"] > 0 and fell["touchdown_vz_mps"] < 0         # what still means something
    assert {"return_map.csv", "return_map.json", "restitution.png"} <= {f.name for f in tmp_path.iterdir()}


@pytest.mark.parametrize("argv, words", [(["--damping", "-1"], "--damping"), (["--compliance-angle", "80"], "--compliance-angle"),
                                         (["--vertical-speed", "0.3"], "--vertical-speed"),
                                         (["--forward-speed", "5"], "--forward-speed")])
def test_return_map_bad_input_exits_2_with_one_message_and_writes_nothing(refused, tmp_path, argv, words):
    refused(["return-map", *argv, "--out", tmp_path / "x"], [words], tmp_path / "x")


def _stance(vz, vx=1.0, clearance=0.05, b=None, n=None):
    """A synthetic log for :func:`rm.stance_outcome`: rows of body speeds (m/s) and clearance (m), the stance
    on rows [0, b) of n (default: the toes leave on the last row)."""
    vz = np.asarray(vz, dtype=float)
    n = vz.size if n is None else n
    b = n - 1 if b is None else b
    return np.broadcast_to(np.asarray(vx, dtype=float), vz.shape), vz, np.broadcast_to(clearance, vz.shape), (0, b), n


def test_stance_outcomes_are_named_by_the_first_event():
    """Each outcome from its physical criterion, on synthetic speed traces (1 row each)."""
    down_up = np.r_[np.linspace(-0.6, 0.6, 50), 0.6]                    # compress, rebound, leave at +0.6
    assert rm.stance_outcome(*_stance(down_up)) == ("liftoff", 50)
    jolt = np.r_[np.linspace(-0.6, 0.04, 20), -0.01, np.linspace(0.0, 0.5, 20), 0.5]   # a jolt below 0.05 m/s
    assert rm.stance_outcome(*_stance(jolt))[0] == "liftoff"            # ... is no apex
    still_down = np.r_[np.linspace(-0.6, -0.2, 30), -0.2]               # the toes bounce off while compressing
    assert rm.stance_outcome(*_stance(still_down)) == ("leaves moving down", 30)
    at_rest = np.r_[np.linspace(-0.6, 0.0, 20), -0.01]                  # leaves at its lowest, not moving up
    assert rm.stance_outcome(*_stance(at_rest))[0] == "leaves moving down"
    rise_fall = np.r_[np.linspace(-0.6, 0.3, 30), np.linspace(0.28, -0.2, 20), -0.2]
    assert rm.stance_outcome(*_stance(rise_fall)) == ("falls back", 30 + 12)   # at its apex, toes still down
    again = np.r_[rise_fall[:-1], np.linspace(-0.2, 0.4, 20), 0.4]      # falls back, then rebounds and leaves
    assert rm.stance_outcome(*_stance(again)) == ("falls back", 42)
    loaded = np.zeros(500)                                              # legs loaded to the time limit
    assert rm.stance_outcome(*_stance(loaded, vx=1.0, b=500)) == ("falls back", 500)
    assert rm.stance_outcome(*_stance(loaded, vx=np.linspace(1.0, 0.05, 500), b=500)) == ("skids to a stop", 500)
    assert rm.stance_outcome(*_stance(loaded, vx=np.linspace(1.0, -0.3, 500), b=500))[0] == "skids to a stop"
    assert rm.stance_outcome(*_stance(loaded, vx=0.0, b=500))[0] == "falls back"   # had no speed to lose
    struck = np.r_[np.full(10, 0.05), np.full(40, -0.001), 0.05]        # the body box on the floor from row 10
    assert rm.stance_outcome(*_stance(down_up, clearance=struck)) == ("body hits the floor", 10)
    late = np.r_[np.full(45, 0.05), np.full(5, -0.001), 0.05]           # after the apex it is a fall back
    assert rm.stance_outcome(*_stance(rise_fall, clearance=late))[0] == "falls back"
    assert set(rm.OUTCOMES) == {"liftoff", "falls back", "skids to a stop", "leaves moving down",
                                "body hits the floor"}
    assert set(rm_plot.NO_LIFTOFF_MARKERS) == set(rm.OUTCOMES) - {"liftoff"}


def test_return_map_reports_a_liftoff_and_a_fall_back():
    """Table 9's radial legs (damping per leg): from 0.6 m/s the stance lifts off; from 1.0 m/s the body rises,
    stops with the front toe still down and comes down again (the README's "falls back"), so it has no
    liftoff state, stance time or restitution (measured: the toes left 0.35 s later at -0.17 m/s, going
    backwards at 0.55 m/s)."""
    result = rm.return_map(P, rm.ReturnMapSettings(forward_speed=(0.6, 1.0), damping=(16.28,), compliance_angle=(0.0,)))
    hop, fell = result.stances
    assert hop["outcome"] == "liftoff" and hop["liftoff_vz_mps"] > 0 and 0 < hop["restitution"] < 1   # 0.63
    assert 50 < hop["stance_time_ms"] < 150                             # measured 90 ms
    assert fell["outcome"] == "falls back"
    assert all(fell[key] is None for key in ("liftoff_vx_mps", "liftoff_vz_mps", "liftoff_pitch_deg",
                                              "stance_time_ms", "restitution"))
    assert fell["touchdown_vz_mps"] == pytest.approx(-0.6, abs=0.03)


def test_return_map_command_prints_non_liftoffs_by_name(run, tmp_path):
    """A body box 0.24 m thick (its underside 18 mm above the floor at touchdown) landing at -2 m/s: the legs
    compress more than that and the body hits the floor (a 0.2 m box does too). The table names the outcome
    and prints '-' for the liftoff state and restitution, and says what the outcome means; the JSON has None."""
    argv = ["return-map", "--damping", "16.28", "--compliance-angle", "0", "--forward-speed", "1.0",
            "--vertical-speed", "-2", "--set", "body.height=0.24"]
    status, out, _ = run(*argv, "--out", tmp_path / "table")
    assert status == 0
    header, _, row = out.splitlines()[1:4]
    cells = dict(zip(header.split(), row.replace("body hits the floor", "body_hits_the_floor").split()))
    assert cells["outcome"] == "body_hits_the_floor"
    assert all(cells[key] == "-" for key in ("liftoff_vx_mps", "liftoff_vz_mps", "liftoff_pitch_deg",
                                             "stance_time_ms", "restitution"))
    assert float(cells["passive_restitution"]) > 0
    assert "body hits the floor: the body box touches the floor" in out
    status, out, _ = run(*argv, "--out", tmp_path / "json", "--json")
    assert status == 0
    (row,) = json.loads(out)["rows"]
    assert row["outcome"] == "body hits the floor"
    assert row["restitution"] is None and row["liftoff_vz_mps"] is None and row["stance_time_ms"] is None
    written = json.loads((tmp_path / "json" / "return_map.json").read_text())
    assert written["rows"][0]["outcome"] == "body hits the floor"
    assert "outcome" in (tmp_path / "json" / "return_map.csv").read_text().splitlines()[0].split(",")


def test_restitution_figure_marks_non_liftoffs_and_plots_no_restitution_for_them(tmp_path, monkeypatch):
    figures = []
    monkeypatch.setattr(rm_plot, "save_figure", lambda fig, path: figures.append(fig))
    row = {"forward_speed_mps": 1.0, "compliance_angle_deg": 0.0, "passive_restitution": 0.35}
    rows = [dict(row, damping_nspm=16.28, outcome="falls back", restitution=None),
            dict(row, damping_nspm=2.71, outcome="liftoff", restitution=1.1)]
    rm_plot.restitution_figure(rm.ReturnMap(rows, [1.0], [0.0], -0.6, "sagittal", P.leg.stiffness), tmp_path / "r.png")
    ax, strip = figures[0].axes                                         # the plot and its "no liftoff" strip
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "falls back: no liftoff, no restitution" in labels
    series = next(line for line in ax.get_lines() if line.get_label().startswith("pronking controller"))
    y = dict(zip(series.get_xdata(), series.get_ydata()))
    assert np.isnan(y[16.28]) and y[2.71] == 1.1
    (mark,) = strip.get_lines()
    assert mark.get_marker() == rm_plot.NO_LIFTOFF_MARKERS["falls back"] and list(mark.get_xdata()) == [16.28]
    assert mark.get_color() == series.get_color()
    rm_plot.restitution_figure(rm.ReturnMap(rows[1:], [1.0], [0.0], -0.6, "sagittal", P.leg.stiffness),
                               tmp_path / "r.png")
    assert len(figures[1].axes) == 1                                    # every stance lifted off: no strip


def test_soft_damped_springs_that_never_unload_give_no_rebound():
    """On springs so soft that the weight sags them 44 mm (300 N/m per leg), the damping (16.28 N*s/m for the six
    legs) takes out the landing's 40 mm swing (0.6 m/s over omega) before the legs can lift the weight off
    again: the leg force never returns to zero, so there is no liftoff, (inf, 0), as for overdamped legs. On
    Table 9's 1879 N/m the same landing rebounds."""
    assert slip.rebound(8.0, 6 * 300.0, 16.28, 9.8, 0.6) == (math.inf, 0.0)
    t, v = slip.rebound(8.0, 6 * 1879.0, 16.28, 9.8, 0.6)
    assert math.isfinite(t) and 0.0 < v < 0.6
