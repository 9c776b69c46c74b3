"""The robot's MJCF, generated from :class:`rhex.params.RobotParams`.

Two kinds share one leg (the SLIP leg of Fig. 35):

* ``sagittal`` (§4.9, like the thesis's Working Model 2D simulation): the body is
  free in x, z and pitch; front, middle and rear legs each stand for a
  left/right pair, so each carries twice a leg's mass, stiffness, damping and
  rotor inertia, and two motors drive its hip.
* ``3d``: a free-floating body with six legs, three per side.

A leg is a hip hinge about the body's y axis (positive rotation moves the toe
backwards under the body, the direction RHex's legs turn when walking
forwards), a link carrying most of the leg's mass, a slide joint with
the leg's spring and damper (radial, or tilted by ``leg.compliance_angle``; positive = compression, stopped at full extension
and at ``leg.travel`` by end stops that engage ``END_STOP_MARGIN`` early), and a toe sphere, the only part of a leg that touches
the ground. Leg numbers follow the thesis (§4.6, "legs 1,2,4,5" are the front
four): 1-3 left front/middle/rear, 4-6 right front/middle/rear.

Each hip has one affine actuator, torque = ``ctrl + biasprm[2] * hip speed``: the
motor plant (rhex.actuation) sets both at every physics substep, so that MuJoCo's
implicit integrator applies the motors' back-EMF at the speed each substep ends with.
"""

from __future__ import annotations

import math

from rhex.model.kinds import ModelKind
from rhex.params import RobotParams

# The spring's end stops (full extension and ``leg.travel``), MuJoCo's soft limit constraint (chosen):
# (time constant s, damping ratio) = 1 ms, twice the 0.5 ms physics step (the stiffest MuJoCo allows), critically
# damped. An unloading toe reaches full extension at up to 1.6 m/s, 0.8 mm per physics step, so the stop
# engages 0.5 mm early (the margin) and the toe comes to rest 0.5 mm short of full extension, 1 N of preload;
# tests/foundation/test_soundness.py bounds the overshoot past either stop to 0.5 mm.
END_STOP_SOLREF = (0.001, 1.0)
END_STOP_MARGIN = 0.0005


def robot_mjcf(params: RobotParams, kind: ModelKind) -> str:
    """MJCF text of the robot alone (no floor, no physics options)."""
    b, leg = params.body, params.leg
    pair = float(kind.legs_per_model_leg)
    half_len = b.length / 2
    armature = pair * params.motor.rotor_inertia * params.motor.gear_ratio ** 2
    link_mass = pair * (leg.mass - leg.toe_mass)
    toe_mass = pair * leg.toe_mass
    link_len = leg.length - leg.toe_radius
    i_link = link_mass * link_len ** 2 / 12
    ixx = b.mass * (b.width ** 2 + b.height ** 2) / 12
    izz = b.pitch_inertia + b.mass * (b.width ** 2 - b.height ** 2) / 12

    if kind.planar:
        root = ('<joint name="root_x" type="slide" axis="1 0 0" class="root"/>\n'
                '      <joint name="root_z" type="slide" axis="0 0 1" class="root"/>\n'
                '      <joint name="root_pitch" type="hinge" axis="0 1 0" class="root"/>')
        hips = [(name, x, 0.0) for name, x in zip(kind.leg_names, (half_len, 0.0, -half_len))]
    else:
        root = '<freejoint name="root"/>'
        y = b.width / 2 + leg.lateral_offset
        hips = [(name, x, side * y) for name, (x, side) in
                zip(kind.leg_names, [(half_len, 1), (0.0, 1), (-half_len, 1), (half_len, -1), (0.0, -1), (-half_len, -1)])]

    legs = "\n".join(_leg_xml(name, x, y, link_len, link_mass, i_link, toe_mass) for name, x, y in hips)
    actuators = "\n".join(f'    <general name="{name}_hip" joint="{name}_hip" class="hip_motor"/>' for name, _, _ in hips)

    return f"""<mujoco model="rhex_{kind}">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="rhex">
      <joint limited="false" damping="0" armature="0"/>
      <default class="root"><joint armature="0" damping="0" stiffness="0"/></default>
      <default class="hip"><joint type="hinge" axis="0 1 0" armature="{armature:.6g}"/></default>
      <default class="spring">
        <joint type="slide" axis="{math.sin(leg.compliance_angle):.6g} 0 {math.cos(leg.compliance_angle):.6g}" stiffness="{pair * leg.stiffness:.6g}" damping="{pair * leg.damping:.6g}"
               springref="0" limited="true" range="0 {leg.travel:.6g}" solreflimit="{END_STOP_SOLREF[0]:.6g} {END_STOP_SOLREF[1]:.6g}" solimplimit="0.95 0.99 0.001" margin="{END_STOP_MARGIN:.6g}"/>
      </default>
      <default class="toe"><geom type="sphere" size="{leg.toe_radius:.6g}" contype="0" conaffinity="1" condim="3" rgba="0.1 0.1 0.1 1"/></default>
      <default class="visual"><geom contype="0" conaffinity="0" group="2" mass="0"/></default>
      <default class="hip_motor"><general gainprm="1" biastype="affine" biasprm="0 0 0"/></default>
    </default>
  </default>
  <worldbody>
    <body name="body" pos="0 0 0" childclass="rhex">
      {root}
      <inertial pos="0 0 0" mass="{b.mass:.6g}" diaginertia="{ixx:.6g} {b.pitch_inertia:.6g} {izz:.6g}"/>
      <geom name="body" type="box" size="{half_len:.6g} {b.width / 2:.6g} {b.height / 2:.6g}" mass="0"
            contype="0" conaffinity="1" condim="3" rgba="0.3 0.35 0.4 1"/>
      <site name="imu" pos="0 0 0" size="0.01"/>
{legs}
    </body>
  </worldbody>
  <actuator>
{actuators}
  </actuator>
  <sensor>
    <gyro name="body_gyro" site="imu"/>
    <accelerometer name="body_accelerometer" site="imu"/>
  </sensor>
</mujoco>
"""


def _leg_xml(name: str, x: float, y: float, link_len: float, link_mass: float, i_link: float, toe_mass: float) -> str:
    return f"""      <body name="{name}_leg" pos="{x:.6g} {y:.6g} 0">
        <joint name="{name}_hip" class="hip"/>
        <inertial pos="0 0 {-link_len / 2:.6g}" mass="{link_mass:.6g}" diaginertia="{i_link:.6g} {i_link:.6g} {i_link * 1e-2:.6g}"/>
        <geom class="visual" type="capsule" size="0.006" fromto="0 0 0 0 0 {-link_len:.6g}" rgba="0.8 0.5 0.1 1"/>
        <body name="{name}_toe" pos="0 0 {-link_len:.6g}">
          <joint name="{name}_spring" class="spring"/>
          <geom name="{name}_toe" class="toe" mass="{toe_mass:.6g}"/>
        </body>
      </body>"""
