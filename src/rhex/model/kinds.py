"""The two model kinds as objects: which legs each has, how its six motors map to them, and where its body
state lives in MuJoCo's ``qpos``/``qvel`` (no MuJoCo import: the numbers follow :mod:`rhex.model.robot`'s
root joints).

* ``sagittal`` (§4.9): root joints x, z, pitch; three model legs (front, middle, rear), each standing for a
  left/right pair, so motors 1 and 4, 2 and 5, 3 and 6 drive one leg each pair.
* ``3d``: a free joint (position, then the attitude quaternion w, x, y, z; the linear velocity in world axes,
  then the angular velocity in body axes, as MuJoCo's free joint has them); six legs, one per motor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class ModelKind:
    name: str
    leg_names: tuple[str, ...]
    motor_to_joint: tuple[int, ...]    # (6,) model leg driven by each motor (thesis leg numbers 1-6)
    planar: bool                       # the body moves only in x, z and pitch
    x_qpos: int                        # qpos address of the body's forward position
    z_qpos: int                        # qpos address of the body's height
    forward_dof: int                   # qvel address of the body's forward speed
    vertical_dof: int                  # qvel address of the body's vertical speed
    rate_dofs: tuple[int, ...]         # qvel addresses of the body's angular velocity, in body axes
    rate_axes: tuple[int, ...]         # the body axes (0 x, 1 y, 2 z) those rates are about
    quat_qpos: int | None              # qpos address of the attitude quaternion (w, x, y, z), None: pitch only

    @property
    def n_legs(self) -> int:
        return len(self.leg_names)

    @property
    def legs_per_model_leg(self) -> int:
        """How many of the robot's legs one model leg stands for (its mass, spring and rotor inertia)."""
        return 6 // self.n_legs

    def motor_joint(self) -> np.ndarray:
        return np.array(self.motor_to_joint)

    def __str__(self) -> str:
        return self.name


SAGITTAL = ModelKind("sagittal", ("front", "middle", "rear"), (0, 1, 2, 0, 1, 2), planar=True,
                     x_qpos=0, z_qpos=1, forward_dof=0, vertical_dof=1, rate_dofs=(2,), rate_axes=(1,), quat_qpos=None)
THREE_D = ModelKind("3d", ("left_front", "left_middle", "left_rear", "right_front", "right_middle", "right_rear"),
                    (0, 1, 2, 3, 4, 5), planar=False,
                    x_qpos=0, z_qpos=2, forward_dof=0, vertical_dof=2, rate_dofs=(3, 4, 5), rate_axes=(0, 1, 2), quat_qpos=3)
KINDS = {k.name: k for k in (SAGITTAL, THREE_D)}
MODEL_KINDS = tuple(KINDS)


def model_kind(name: str | ModelKind) -> ModelKind:
    """The kind named ``name`` ('sagittal' or '3d')."""
    if isinstance(name, ModelKind):
        return name
    try:
        return KINDS[name]
    except KeyError:
        raise ValueError(f"model kind must be one of {MODEL_KINDS}, got {name!r}") from None
