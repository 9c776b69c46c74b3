"""The §5.4 drop rig: the sign of the pitch response to each method's commands, touchdown found from the current."""

import math

import numpy as np
import pytest

from rhex.experiments.pitch_drop import PitchDropSettings, pitch_drop
from rhex.params import RobotParams

P = RobotParams()
DEG = math.radians(1.0)


@pytest.fixture(scope="module")
def kinematic():
    return pitch_drop(P, PitchDropSettings(method="kinematic", moments=(-100.0, 0.0, 100.0), touchdown_angle=10 * DEG))


def test_kinematic_commands_turn_the_pitch_at_liftoff_their_way(kinematic):
    """Positive N (nose down, the thesis's negative) ends the stance more nose-down than zero, negative N more
    nose-up; the robot flies every time and the wrangle catches it at the apex."""
    rows = {r["moment_nm"]: r for r in kinematic.rows()}
    assert all(r["caught_at"] == "apex" and r["stance_ms"] > 80 for r in rows.values())
    assert rows[-100.0]["pitch_liftoff_deg"] < rows[0.0]["pitch_liftoff_deg"] < rows[100.0]["pitch_liftoff_deg"]
    assert rows[-100.0]["peak_pitch_rate_dps"] < rows[0.0]["peak_pitch_rate_dps"] < 0     # nose-up swing in stance
    assert kinematic.findings["controls_pitch"] is True
    # Eq. 32 at 10 deg asks opposite torques front and rear: the drives saturate part of the stance
    assert 0 < rows[100.0]["saturated_front"] <= 1 and rows[0.0]["saturated_front"] == 0.0


def test_touchdown_is_found_from_the_estimated_current_not_from_contact(kinematic):
    """The controller's touchdown (the torque window's start) follows the true contact by a few ms."""
    for trial in kinematic.trials:
        lag = trial.controller.stance_start - trial.touchdown
        assert 0.0 < lag < 0.006
        assert trial.controller.window == pytest.approx(math.pi * math.sqrt(P.total_mass / (6 * P.leg.stiffness)))


def test_touchdown_plane_sets_the_touchdown_order_and_pitch():
    """Front toes first (positive plane) pivot the body about them: nose up; rear first: nose down (§5.3)."""
    result = pitch_drop(P, PitchDropSettings(method="plane", planes=(-DEG, 0.0, DEG), middle_angle=15 * DEG))
    rows = {r["plane_deg"]: r for r in result.rows()}
    front_first, rear_first = rows[1.0], rows[-1.0]
    assert front_first["touchdown_front_ms"] < front_first["touchdown_middle_ms"] < front_first["touchdown_rear_ms"]
    assert rear_first["touchdown_rear_ms"] < rear_first["touchdown_middle_ms"] < rear_first["touchdown_front_ms"]
    assert front_first["detected_front_ms"] < front_first["detected_rear_ms"]       # seen from the currents too
    assert rows[1.0]["pitch_liftoff_deg"] < rows[0.0]["pitch_liftoff_deg"] < rows[-1.0]["pitch_liftoff_deg"]
    assert result.findings["controls_pitch"] is True
    assert np.isfinite([r["peak_pitch_rate_dps"] for r in rows.values()]).all()
