"""The one-stance return map and the damped spring-mass rebound it is measured against."""

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rhex.control import HoldPosture
from rhex.experiments.drop_test import run_drop
from rhex.model import slip
from rhex.params import RobotParams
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
    measured = -log.qvel[b, 1] / log.qvel[a, 1]
    t_lo, v_lo = slip.drop_rebound(p.sprung_mass, K, 6 * damping, G, h)
    closed = v_lo / math.sqrt(2 * G * h)
    assert 0.0 < closed - measured < 0.035          # measured 0.024 (16.28 N*s/m), 0.009 (2 N*s/m)
    stance_excess_ms = ((b - a) * log.period - t_lo) * 1e3
    assert 0.0 < stance_excess_ms < 5.0             # measured 3.0 ms, 1.5 ms (1 ms samples)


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
        assert per_leg["restitution"] < 0.8                                  # measured 0.70, 0.63
        assert together["restitution"] > 1.0                                 # measured 1.13, 1.06
        for r in (per_leg, together):                                        # measured 0.99-1.03 m/s
            assert 0.95 < r["liftoff_vx_mps"] < 1.1
        assert 0.7 < at[v, 0, 2.7133]["liftoff_vx_mps"] < 0.85               # radial: measured 0.77
    held = [r for r in rows if r["liftoff_vx_mps"] is not None and r["liftoff_vx_mps"] > 0.5]
    assert len(held) == 7 and all(r["restitution"] > r["passive_restitution"] for r in held)   # the hips add
    radial = at[0.6, 0, 16.28]                                   # Table 9's radial leg: the hop dies, ~0.8 m/s
    assert radial["restitution"] < 0.8 and 0.7 < radial["liftoff_vx_mps"] < 0.9       # measured 0.63, 0.82
    assert at[1.0, 0, 16.28]["liftoff_vx_mps"] < 0.5             # from 1 m/s it falls back (measured -0.55 m/s)
    assert {"return_map.csv", "return_map.json", "restitution.png"} <= {f.name for f in tmp_path.iterdir()}


@pytest.mark.parametrize("argv, words", [(["--damping", "-1"], "--damping"), (["--compliance-angle", "80"], "--compliance-angle"),
                                         (["--vertical-speed", "0.3"], "--vertical-speed"),
                                         (["--forward-speed", "5"], "--forward-speed")])
def test_return_map_bad_input_exits_2_with_one_message_and_writes_nothing(refused, tmp_path, argv, words):
    refused(["return-map", *argv, "--out", tmp_path / "x"], [words], tmp_path / "x")
