"""The parameter set holds the thesis's numbers and rejects bad overrides with a clear message."""

import pytest

from rhex.errors import InputError
from rhex.params import RobotParams, load_params


def test_defaults_are_the_thesis_values():
    p = RobotParams()
    # Table 9
    assert (p.leg.stiffness, p.leg.damping, p.body.mass, p.body.pitch_inertia) == (1879.0, 16.28, 7.6, 0.171)
    assert (p.body.length, p.leg.mass, p.leg.length, p.sim.gravity) == (0.4, 0.076, 0.14, 9.8062)
    assert (p.motor.stall_torque_nominal, p.motor.max_hip_speed) == (6.3, 31.76)
    # Table 1, §2.2, §2.4, Fig. 41
    assert (p.motor.speed_constant, p.motor.resistance, p.drive.amplifier_resistance) == (61.26, 1.33, 0.45)
    assert p.motor.gear_ratio == 33 + 1 / 16 and p.motor.inductance == 120e-6
    assert (p.drive.continuous_current, p.drive.peak_current) == (10.0, 15.0)
    assert (p.battery.open_circuit_voltage, p.battery.internal_resistance) == (25.9, 0.267)
    # Eq. 20's "8.0 kg" is the body with its six legs
    assert p.total_mass == pytest.approx(8.0, abs=0.06)


def test_toml_then_set_overrides(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text("[leg]\nstiffness = 2000\n[ground]\nsurface = 'carpet'\n")
    p = load_params(f, ["leg.stiffness=2100", "sensors.encoder_counts=4000"])
    assert p.leg.stiffness == 2100.0 and p.ground.surface == "carpet" and p.sensors.encoder_counts == 4000


def test_an_optional_value_is_none_from_a_file_as_on_the_command_line(tmp_path):
    """TOML has no null: a file says "none" for an optional number, as --set does."""
    f = tmp_path / "p.toml"
    f.write_text("[ground]\nfriction = 0.5\n")
    assert load_params(f).ground.friction == 0.5
    f.write_text("[ground]\nfriction = 'None'\n")
    assert load_params(f).ground.friction is None and load_params(None, ["ground.friction=none"]).ground.friction is None


@pytest.mark.parametrize("item, words", [
    ("body.mass=0", ["body.mass", "> 0 kg"]),
    ("leg.stiffness=-5", ["leg.stiffness", "> 0 N/m"]),
    ("leg.damping=nan", ["leg.damping", "finite"]),
    ("leg.stifness=2000", ["leg.stifness", "stiffness"]),
    ("wheel.radius=1", ["wheel.radius", "GROUP.NAME"]),
    ("leg.stiffness=soft", ["leg.stiffness", "number"]),
    ("ground.surface=ice", ["ground.surface", "linoleum"]),
    ("sensors.encoder_counts=2.5", ["sensors.encoder_counts", "whole number"]),
    ("sim.timestep=0.0003", ["sim.timestep", "whole number of steps"]),
    ("leg.stiffness", ["KEY=VALUE"]),
    # standing would compress the springs 130 mm, past their 80 mm travel (the robot could not stand)
    ("leg.stiffness=100", ["leg.stiffness = 100 N/m", "leg.travel = 80 mm", "above 162.1 N/m"]),
    ("body.height=0.3", ["body.height = 0.3 m", "below 0.2662 m"]),
])
def test_bad_set_names_key_and_allowed_range(item, words):
    with pytest.raises(InputError) as err:
        load_params(None, [item])
    for w in words:
        assert w in str(err.value)


def test_toml_wrong_type_and_unknown_group(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text("[leg]\nstiffness = 'stiff'\n")
    with pytest.raises(InputError, match="leg.stiffness must be a number"):
        load_params(f)
    f.write_text("[legs]\nstiffness = 1\n")
    with pytest.raises(InputError, match=r"unknown group \[legs\]"):
        load_params(f)
    f.write_text("[leg\n")
    with pytest.raises(InputError, match="not valid TOML"):
        load_params(f)


def test_stall_torque_of_table9_is_the_plants_stall_at_24_volts():
    """6.3 N*m (Table 9) is what the Eq. 9 plant gives at full duty and stall from a 24.0 V battery, well
    below the drive's 15 A limit (8.1 N*m); from Fig. 41's 25.9 V it gives 6.8 N*m."""
    import numpy as np

    from rhex.actuation import Actuators

    def stall(volts):
        p = RobotParams().with_overrides({"battery.open_circuit_voltage": volts, "drive.quiescent_current": 0.0,
                                          "battery.electronics_power": 0.0})
        plant = Actuators(p, 1e-3)
        for _ in range(5):
            plant.step(np.array([1.0, 0, 0, 0, 0, 0]), np.zeros(6))
        return plant.torque[0]

    p = RobotParams()
    assert stall(24.0) == pytest.approx(p.motor.stall_torque_nominal, rel=0.01)
    assert stall(25.9) == pytest.approx(6.83, rel=0.01)
    assert p.drive.peak_current * p.motor.gear_ratio / p.motor.speed_constant > 8.0


def test_the_softest_legs_allowed_still_stand():
    """Just above the refused stiffness the robot stands on its springs near the end of their travel, its body
    off the floor: the limit is where standing stops being possible, not an arbitrary bound."""
    from rhex.control import HoldPosture
    from rhex.simulation import Simulation

    soft = RobotParams().with_overrides({"leg.stiffness": 170.0})
    log = Simulation(soft, "sagittal").run(HoldPosture(), 1.0)
    assert log.complete
    compression = log.qpos[log.n - 1][log.robot.spring_qpos]
    assert 0.07 < compression.max() < soft.leg.travel + 0.5e-3
    assert log.body_clearance()[-1] > 0.0
