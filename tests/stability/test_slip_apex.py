"""The SLIP's apex return map, where the answer is known (§4.1-4.3; Seyfarth et al. 2002): a conservative map
has one multiplier of 1, its other multiplier is the slope of the one-dimensional apex-height map, and a steep
fixed angle of attack runs self-stably in a band of speeds and unstably above it."""

import math

import numpy as np
import pytest

from rhex.model.slip_apex import Slip, apex_map, fixed_height, height_map, multipliers

RUNNER = Slip(mass=80.0, stiffness=20000.0, length=1.0, gravity=9.81, attack=math.radians(68))   # Seyfarth's runner


def _fixed_point(energy: float) -> tuple[float, float]:
    """The lower of the 1-D map's fixed points at ``energy`` (the running one, just above touchdown height)."""
    low = RUNNER.length * math.sin(RUNNER.attack) + 1e-3
    heights = np.linspace(low, low + 0.2, 41)
    gaps = [height_map(RUNNER, energy, h) - h for h in heights]
    i = next(i for i in range(40) if gaps[i] * gaps[i + 1] < 0)
    h = fixed_height(RUNNER, energy, heights[i], heights[i + 1])
    return h, math.sqrt(2.0 * (energy / RUNNER.mass - RUNNER.gravity * h))


def test_the_map_conserves_energy():
    for height, speed in ((1.0, 5.0), (0.96, 6.0), (1.1, 4.5)):
        nxt = apex_map(RUNNER, height, speed)
        assert nxt is not None
        assert RUNNER.energy(*nxt) == pytest.approx(RUNNER.energy(height, speed), rel=1e-8)


@pytest.mark.parametrize("energy, stable", [(1785.0, True), (2225.0, False)])
def test_one_multiplier_is_one_and_the_other_the_height_maps_slope(energy, stable):
    """At 1785 J (about 5.1 m/s) the 68 deg runner is self-stable; at 2225 J (about 6.1 m/s), above its band, not."""
    height, speed = _fixed_point(energy)
    assert apex_map(RUNNER, height, speed)[0] == pytest.approx(height, abs=1e-9)
    _, lam = multipliers(RUNNER, height, speed)
    unit = lam[np.argmin(np.abs(lam - 1.0))]
    other = lam[np.argmax(np.abs(lam - 1.0))]
    assert unit.real == pytest.approx(1.0, abs=1e-3) and abs(unit.imag) < 1e-9
    step = 1e-6
    slope = (height_map(RUNNER, energy, height + step) - height_map(RUNNER, energy, height - step)) / (2 * step)
    assert other.real == pytest.approx(slope, abs=1e-3)
    assert (abs(other) < 1.0) == stable


def test_a_runner_that_cannot_reach_the_ground_first_or_turns_back_falls():
    assert apex_map(RUNNER, 0.9, 5.0) is None             # apex below the touchdown height L0 sin(alpha)
    assert apex_map(RUNNER, 1.2, 0.3) is None             # too slow: the body turns back over the foot
