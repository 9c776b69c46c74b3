"""The robot's parameter set: thesis defaults, overridable from TOML and ``--set``.

Every value carries its unit and its source. Numbers from the thesis cite the
table or equation; numbers the thesis does not give are marked "chosen" with
the reason. Groups mirror the hardware: body, leg, motor, drive, battery,
sensors, ground and simulation.

Overrides use dotted keys, ``leg.stiffness = 2000`` on the command line or
``[leg]\\nstiffness = 2000`` in TOML. Anything out of range, of the wrong type,
NaN or unknown raises :class:`rhex.errors.InputError` naming the key and the
allowed range.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rhex.errors import InputError
from rhex.model.terrain import parse_terrain
from rhex.settings import allowed, check_value, coerce, parse_text, read_toml, setting

SURFACE_NAMES = ("linoleum", "tile", "carpet", "snow")
TABLE9_LEG_DAMPING = 16.28  # N*s/m, Table 9 "Leg damping"

# RHex's leg sets, as overrides of the defaults (``--legs``). "radial" is Table 9's leg as read: a radial
# spring-damper with 16.28 N*s/m per leg (damping ratio 0.16; with the drop test's mass it gives Table 8's
# 85.1 ms to 0.1 ms). On it the Table 7 gait does not pronk (README, "Pronking"). "four-bar" is RHex's
# compliant four-bar leg, "the legs used for pronking" (ch. 6): Table 9's damping read as the six legs'
# together (ratio 0.027) and the spring's axis tilted forward 0.6 rad (34 deg; chosen: not in the thesis,
# the middle of the 0.55-0.65 rad band where Table 7 pronks, with the drop test at 81.6 ms against Table 8).
LEG_SETS: dict[str, dict[str, float]] = {
    "radial": {},
    "four-bar": {"leg.damping": TABLE9_LEG_DAMPING / 6, "leg.compliance_angle": 0.6},
}


def _p(default: Any, unit: str, doc: str, **limits: Any) -> Any:
    """A parameter field with its unit, a one-line doc (with source) and its allowed range (:func:`rhex.settings.setting`)."""
    return setting(default, unit, doc, **limits)


@dataclass(frozen=True)
class BodyParams:
    """The rigid body (Table 9)."""

    # 7.6 kg from Table 9, the thesis's own simulation: with six 0.076 kg legs the
    # robot weighs 8.06 kg, which is Eq. 20's "8.0 kg"; §2.4's "7.5 kg" is a round figure.
    mass: float = _p(7.6, "kg", "body mass without legs (Table 9)")
    pitch_inertia: float = _p(0.171, "kg*m^2", "body inertia about the pitch axis (Table 9)")
    length: float = _p(0.4, "m", "body length; front and rear hips sit at +-length/2 (Table 9)")
    width: float = _p(0.2, "m", "body width between the hip planes (chosen: RHex's frame is about 0.2 m wide)")
    height: float = _p(0.1, "m", "body thickness (chosen: box model of RHex's frame)")


@dataclass(frozen=True)
class LegParams:
    """One compliant leg, the SLIP leg of Fig. 35: hip hinge, spring-damper (tilted as a four-bar's), toe."""

    stiffness: float = _p(1879.0, "N/m", "leg stiffness per leg, along the spring's axis (Table 9)")
    damping: float = _p(TABLE9_LEG_DAMPING, "N*s/m", "leg damping per leg (Table 9; the four-bar legs read it for all six, LEG_SETS)")
    mass: float = _p(0.076, "kg", "leg mass per leg (Table 9)")
    length: float = _p(0.14, "m", "hip axis to toe contact point, uncompressed (Table 9)")
    toe_mass: float = _p(0.02, "kg", "part of the leg mass below the spring (chosen: the toe and lower four-bar link)")
    toe_radius: float = _p(0.01, "m", "toe contact sphere radius (chosen: RHex's rubber toe)")
    # Fig. 35 draws RHex's four-bar springy legs, "the legs used for pronking" (ch. 6): a four-bar's
    # toe compresses along an arc, not along the hip-toe line. A positive tilt makes a compressing
    # toe move forward (+x at zero hip angle), so hip thrust (the ground pushing the toe forward)
    # loads the spring, which a radial leg cannot do. 0 = the radial SLIP leg of Fig. 35.
    compliance_angle: float = _p(0.0, "rad", "tilt of the leg spring's axis from the hip-toe line, + = toe moves forward as it compresses "
                                 "(0: the radial SLIP leg; the four-bar legs' tilt, LEG_SETS, is chosen)",
                                 low=-1.0, low_open=False, high=1.0)
    travel: float = _p(0.08, "m", "spring travel to the compression stop (chosen: above the 64 mm the rear legs reach landing a 30 cm drop "
                                  "under the pronking controller, below the 0.12 m the leg and toe allow)")
    lateral_offset: float = _p(0.03, "m", "3D model: hip plane outside the body side (chosen: legs clear the frame)")


@dataclass(frozen=True)
class MotorParams:
    """Maxon RE118751 DC motor and planetary gear (§2.2, Table 1)."""

    speed_constant: float = _p(61.26, "(rad/s)/V", "motor speed constant K_s; back-EMF = omega_motor / K_s (Table 1)")
    resistance: float = _p(1.33, "ohm", "armature resistance R_a (Table 1)")
    inductance: float = _p(120e-6, "H", "winding inductance L_a (§2.4, Eq. 11)", low=0.0, low_open=False)
    gear_ratio: float = _p(33.0625, "1", "planetary gear 33 1/16 : 1 (§2.2)")
    rotor_inertia: float = _p(1.08e-6, "kg*m^2", "rotor inertia at the motor shaft (chosen: Maxon RE 25 class datasheet value; not in the thesis)",
                              low=0.0, low_open=False)
    # Table 9's 6.3 N*m is the *stall* torque: Eq. 9 at d = 1 and 24.0 V through
    # R_a + R_amp + R_b gives 24/(1.33+0.45+0.267) A * 33.06/61.26 N*m/A = 6.33 N*m,
    # while the drive's 15 A peak would allow 8.1 N*m, so it is not a drive limit.
    # The plant produces it from Eq. 9; this value is kept to check that it does.
    stall_torque_nominal: float = _p(6.3, "N*m", "hip stall torque at 24.0 V (Table 9; reproduced by Eq. 9, see source)")
    # Table 9's 31.76 rad/s (§1.4: "5 rev/s") is below Eq. 9's electrical no-load
    # speed (25.9 V * 61.26 / 33.06 = 48 rad/s): it is the speed the hips are rated
    # for, so gaits are checked against it rather than the plant clamped to it.
    max_hip_speed: float = _p(31.76, "rad/s", "rated maximum hip speed, used to check gaits (Table 9, §1.4)")

    @property
    def back_emf_constant(self) -> float:
        """Back-EMF volts per hip rad/s, N / K_s (Eq. 9); also the hip torque per amp, N*m/A."""
        return self.gear_ratio / self.speed_constant


@dataclass(frozen=True)
class DriveParams:
    """SA60 PWM motor drive (§2.2, §2.4), one per motor."""

    amplifier_resistance: float = _p(0.45, "ohm", "drive input resistance R_amp (Table 1)", low=0.0, low_open=False)
    continuous_current: float = _p(10.0, "A", "continuous current limit; also the current sensor's full scale (§2.3)")
    peak_current: float = _p(15.0, "A", "peak current limit (§2.4: 'up to 15 A peak')")
    thermal_time_constant: float = _p(1.0, "s", "I^2t filter time constant of the continuous limit (chosen: SA60-class drives fold back over ~1 s)")
    quiescent_current: float = _p(0.165, "A", "bus current of one drive at zero torque (Table 2: 165 mA at 24 V with the 25 uH filter of the v1.1 board)",
                                  low=0.0, low_open=False)


@dataclass(frozen=True)
class BatteryParams:
    """The shared battery, V = V0 - I*R (Fig. 41)."""

    # Table 9's "24.0 V" is the nominal pack voltage; the V0 - I*R fit of Fig. 41
    # gives it at 7 A of load, so the fit is used and 24.0 V is not a parameter.
    open_circuit_voltage: float = _p(25.9, "V", "battery open-circuit voltage V0 (Fig. 41)")
    internal_resistance: float = _p(0.267, "ohm", "battery internal resistance R_b (Fig. 41)", low=0.0, low_open=False)
    electronics_power: float = _p(10.0, "W", "constant draw of the computer, I/O and sensors (chosen: a PC/104 stack; not in the thesis)",
                                  low=0.0, low_open=False)


@dataclass(frozen=True)
class SensorParams:
    """What the robot's computer reads (§2.2: encoders and the battery voltage)."""

    encoder_counts: int = _p(2000, "counts/rev", "motor encoder counts per motor revolution (chosen: 500-line quadrature, x4)", low=1, low_open=False)
    voltage_resolution: float = _p(0.0073, "V", "bus voltage ADC step (chosen: 12 bits over 30 V)")
    voltage_noise: float = _p(0.02, "V", "bus voltage measurement noise, RMS (chosen)", low=0.0, low_open=False)


@dataclass(frozen=True)
class GroundParams:
    """The floor (§4.7: linoleum, tile, carpet, snow)."""

    surface: str = _p("linoleum", "", "ground surface preset (§4.7)", choices=SURFACE_NAMES)
    friction: float | None = _p(None, "1", "toe-floor Coulomb friction coefficient in place of the surface preset's "
                                "(none: the preset's; §4.7 gives no numbers)", optional=True, high=2.0)
    terrain: str = _p("flat", "", "the ground ahead: flat, slope:DEG, step:HEIGHT_CM@X_M or rough:RMS_CM[:SEED] "
                      "(rhex.model.terrain; the thesis's floors are flat)")


@dataclass(frozen=True)
class SimParams:
    """Simulation settings."""

    gravity: float = _p(9.8062, "m/s^2", "acceleration of gravity (Table 9, §4.8)")
    control_rate: float = _p(1000.0, "Hz", "control loop rate (§4.4: 1 kHz real-time loop)")
    timestep: float = _p(0.0005, "s", "MuJoCo physics step (chosen by the dt vs dt/2 convergence check)",
                         low=1e-5, low_open=False, high=0.001)


@dataclass(frozen=True)
class RobotParams:
    """The whole parameter set; ``RobotParams()`` holds the thesis defaults."""

    body: BodyParams = field(default_factory=BodyParams)
    leg: LegParams = field(default_factory=LegParams)
    motor: MotorParams = field(default_factory=MotorParams)
    drive: DriveParams = field(default_factory=DriveParams)
    battery: BatteryParams = field(default_factory=BatteryParams)
    sensors: SensorParams = field(default_factory=SensorParams)
    ground: GroundParams = field(default_factory=GroundParams)
    sim: SimParams = field(default_factory=SimParams)

    @property
    def total_mass(self) -> float:
        """Body plus six legs, kg."""
        return self.body.mass + 6 * self.leg.mass

    @property
    def total_stiffness(self) -> float:
        """The six legs' springs in parallel, N/m (Eq. 20's k)."""
        return 6 * self.leg.stiffness

    @property
    def sprung_mass(self) -> float:
        """The mass the leg springs carry: body plus six legs less their toes, kg."""
        return self.body.mass + 6 * (self.leg.mass - self.leg.toe_mass)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, dict[str, Any]]) -> "RobotParams":
        """The parameters a :meth:`to_dict` (e.g. a ``run.json``'s ``params``) holds, checked."""
        return cls().with_overrides({f"{group}.{name}": value for group, values in data.items()
                                     for name, value in values.items()})

    def with_overrides(self, overrides: dict[str, Any]) -> "RobotParams":
        """A copy with dotted-key overrides applied and checked, e.g. ``{"leg.stiffness": 2000.0}``."""
        groups = {g.name: dataclasses.asdict(getattr(self, g.name)) for g in dataclasses.fields(self)}
        for key, value in overrides.items():
            group, name = _split_key(key)
            groups[group][name] = coerce(key, _field(group, name), value)
        new = RobotParams(**{name: _GROUP_TYPES[name](**values) for name, values in groups.items()})
        new.validate()
        return new

    def validate(self) -> None:
        """Check every value against its allowed range and the cross-field rules."""
        for gname, gtype in _GROUP_TYPES.items():
            group = getattr(self, gname)
            for f in dataclasses.fields(gtype):
                check_value(f"{gname}.{f.name}", f, getattr(group, f.name))
        if self.body.pitch_inertia < self.body.mass * self.body.height ** 2 / 12:
            raise InputError(f"body.pitch_inertia = {self.body.pitch_inertia} kg*m^2 is too small for a "
                             f"{self.body.mass} kg body {self.body.height} m thick; allowed: at least "
                             f"body.mass*body.height^2/12 = {self.body.mass * self.body.height ** 2 / 12:.4g} kg*m^2")
        if self.leg.toe_mass >= self.leg.mass:
            raise InputError(f"leg.toe_mass = {self.leg.toe_mass} kg must be less than leg.mass = {self.leg.mass} kg")
        if self.leg.toe_radius >= self.leg.length / 2:
            raise InputError(f"leg.toe_radius = {self.leg.toe_radius} m must be less than half of leg.length = {self.leg.length} m")
        if self.leg.travel >= self.leg.length - 2 * self.leg.toe_radius:
            raise InputError(f"leg.travel = {self.leg.travel} m must be less than leg.length - 2*leg.toe_radius "
                             f"= {self.leg.length - 2 * self.leg.toe_radius:.4g} m")
        # The robot must be able to stand: its springs carry the weight within their travel, and the body clears
        # the floor on them (the standing pose every run starts from, RobotModel.set_standing).
        cos_tilt = math.cos(self.leg.compliance_angle)
        weight = self.sprung_mass * self.sim.gravity * cos_tilt
        compression = weight / self.total_stiffness
        if compression >= self.leg.travel:
            raise InputError(f"leg.stiffness = {self.leg.stiffness:g} N/m cannot carry the robot: standing compresses the "
                             f"springs {compression * 1e3:.1f} mm, beyond leg.travel = {self.leg.travel * 1e3:g} mm; "
                             f"allowed: leg.stiffness above {weight / (6 * self.leg.travel):.4g} N/m with these masses")
        standing = self.leg.length - compression * cos_tilt
        if standing <= self.body.height / 2:
            raise InputError(f"body.height = {self.body.height:g} m does not clear the floor: standing, the body centre "
                             f"is {standing:.4g} m up (leg.length less the springs' compression); allowed: body.height "
                             f"below {2 * standing:.4g} m")
        parse_terrain(self.ground.terrain)
        if self.drive.peak_current < self.drive.continuous_current:
            raise InputError(f"drive.peak_current = {self.drive.peak_current} A must be at least "
                             f"drive.continuous_current = {self.drive.continuous_current} A")
        steps = 1.0 / (self.sim.control_rate * self.sim.timestep)
        if abs(steps - round(steps)) > 1e-6 or round(steps) < 1:
            raise InputError(f"sim.timestep = {self.sim.timestep} s must divide the control period "
                             f"1/sim.control_rate = {1.0 / self.sim.control_rate} s into a whole number of steps")
        self.check_integrable()

    def check_integrable(self) -> None:
        """The leg's spring on its toe, free in flight, rings at omega = sqrt(k / m_toe): the physics step follows it
        while omega dt <= 1, its period at least 2 pi steps (the defaults: 0.15)."""
        stiffest = self.leg.toe_mass / self.sim.timestep ** 2
        if self.leg.stiffness > stiffest:
            raise InputError(f"leg.stiffness = {self.leg.stiffness:g} N/m is too stiff for sim.timestep = "
                             f"{self.sim.timestep:g} s: the spring rings on its {self.leg.toe_mass:g} kg toe faster "
                             f"than a step can follow; allowed: leg.stiffness up to leg.toe_mass / sim.timestep^2 = "
                             f"{stiffest:.4g} N/m, or a shorter sim.timestep")


_GROUP_TYPES: dict[str, type] = {
    "body": BodyParams, "leg": LegParams, "motor": MotorParams, "drive": DriveParams,
    "battery": BatteryParams, "sensors": SensorParams, "ground": GroundParams, "sim": SimParams,
}


def describe() -> list[dict[str, Any]]:
    """One row per parameter: key, default, unit, allowed range and source, for ``rhex params show``."""
    rows = []
    for gname, gtype in _GROUP_TYPES.items():
        for f in dataclasses.fields(gtype):
            rows.append({"key": f"{gname}.{f.name}", "default": f.default, "unit": f.metadata["unit"],
                         "allowed": allowed(f), "doc": f.metadata["doc"]})
    return rows


def load_params(toml_path: Path | None = None, sets: list[str] | None = None, legs: str = "radial") -> RobotParams:
    """The defaults, then the leg set ``legs`` (a key of LEG_SETS), a TOML file's values, then ``KEY=VALUE``
    strings from ``--set``."""
    if legs not in LEG_SETS:
        raise InputError(f"--legs = {legs!r} is unknown; allowed: {', '.join(LEG_SETS)}")
    overrides: dict[str, Any] = dict(LEG_SETS[legs])
    if toml_path is not None:
        overrides.update(_read_toml(Path(toml_path)))
    for item in sets or []:
        if "=" not in item:
            raise InputError(f"--set expects KEY=VALUE (e.g. leg.stiffness=2000), got {item!r}")
        key, text = item.split("=", 1)
        overrides[key.strip()] = _parse_text(key.strip(), text.strip())
    params = RobotParams()
    return params.with_overrides(overrides) if overrides else params


def on_leg_set(params: RobotParams, legs: str) -> RobotParams:
    """``params`` moved onto the leg set ``legs``, for an experiment that runs more than one robot from one
    parameter set (e.g. walking on the radial legs, pronking on the four-bar): every parameter a leg set sets
    that still holds some leg set's value takes ``legs``'s value; any other value is the user's and is kept,
    as :func:`load_params` applies it after the leg set. (A user value equal to a leg set's is
    indistinguishable from that set, and moves with it.)"""
    defaults = RobotParams()
    changes = {}
    for key in sorted({k for values in LEG_SETS.values() for k in values}):
        group, name = key.split(".")

        def of(leg_set: str) -> float:
            return LEG_SETS[leg_set].get(key, getattr(getattr(defaults, group), name))

        if any(getattr(getattr(params, group), name) == of(s) for s in LEG_SETS):
            changes[key] = of(legs)
    return params.with_overrides(changes) if changes else params


def _read_toml(path: Path) -> dict[str, Any]:
    data = read_toml(path, "parameter file")
    flat: dict[str, Any] = {}
    for group, values in data.items():
        if group not in _GROUP_TYPES:
            raise InputError(f"parameter file {path}: unknown group [{group}]; allowed: {', '.join(_GROUP_TYPES)}")
        if not isinstance(values, dict):
            raise InputError(f"parameter file {path}: '{group}' must be a table like [{group}]")
        for name, value in values.items():
            key = f"{group}.{name}"
            try:                                 # each value on its own: its errors name the file
                f = _field(*_split_key(key))
                flat[key] = coerce(key, f, value)
                check_value(key, f, flat[key])
            except InputError as exc:
                raise InputError(f"parameter file {path}: {exc}") from None
    return flat


def _split_key(key: str) -> tuple[str, str]:
    parts = key.split(".")
    if len(parts) != 2 or parts[0] not in _GROUP_TYPES:
        raise InputError(f"unknown parameter {key!r}; keys look like GROUP.NAME with GROUP one of {', '.join(_GROUP_TYPES)} "
                         "(see 'rhex params show')")
    names = [f.name for f in dataclasses.fields(_GROUP_TYPES[parts[0]])]
    if parts[1] not in names:
        raise InputError(f"unknown parameter {key!r}; {parts[0]} has: {', '.join(names)}")
    return parts[0], parts[1]


def _field(group: str, name: str) -> dataclasses.Field:
    return next(f for f in dataclasses.fields(_GROUP_TYPES[group]) if f.name == name)


def _parse_text(key: str, text: str) -> Any:
    """A ``--set`` value: :func:`rhex.settings.parse_text`'s (a number, a bare string, or ``none``)."""
    group, name = _split_key(key)
    return parse_text(key, _field(group, name), text)


