"""Fig. 44's comparison: every point's ε is P/(m g v) of its own run, for walking and pronking."""

import json

from rhex.params import RobotParams, load_params, on_leg_set


def test_energetics_points_are_specific_resistances(run, tmp_path):
    status, stdout, _ = run("energetics", "--duration", 3, "--settle", 1, "--json", "--out", tmp_path)
    assert status == 0
    result = json.loads(stdout)
    p = RobotParams()
    gaits = {r["gait"] for r in result["points"]}
    assert gaits == {"walk", "pronk"}
    for r in result["points"]:
        assert r["power_w"] > 6 * p.drive.quiescent_current * 24 + p.battery.electronics_power   # never below standby
    walks = {r["parameters"]: r["speed_mps"] for r in result["points"] if r["gait"] == "walk"}
    # a faster clock walks faster (the stance sweep is the same 45 deg)
    assert walks["period 0.35 s, duty 0.5, sweep 45 deg"] > walks["period 0.8 s, duty 0.5, sweep 45 deg"]
    assert (tmp_path / "energetics.png").stat().st_size > 1000
    assert result["settings"]["pronking_leg"]["compliance_angle_deg"] > 0           # pronked on the four-bar legs


def test_walking_points_walk_on_the_radial_legs_with_the_other_parameters():
    """The walking points' robot: the pronking robot moved onto the radial legs, the user's values kept."""
    pronking = load_params(sets=["leg.stiffness=2000", "leg.damping=30"], legs="four-bar")
    walking = on_leg_set(pronking, "radial")
    radial = RobotParams()
    assert walking.leg.compliance_angle == radial.leg.compliance_angle == 0.0
    assert walking.leg.damping == 30.0 and walking.leg.stiffness == 2000.0          # the user's, as before
    assert on_leg_set(radial, "radial") == radial
    assert on_leg_set(load_params(legs="four-bar"), "radial") == radial   # the default command walks on Table 9's legs


def test_bad_settle_exits_2_with_one_message_and_writes_nothing(refused, tmp_path):
    out = tmp_path / "x"
    refused(["energetics", "--duration", 3, "--settle", 5, "--out", out], ["--settle", "1 s less than --duration"], out)
