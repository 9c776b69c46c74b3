"""The SA60 motor drive's design calculations (§2.4, "Motor Drive Redesign"): PWM, LC filter, heat sink.

* ``drive pwm``: mean and RMS H-bridge output against duty for unipolar and locked anti-phase modulation,
  and the ripple current and dissipation they give in the bare motor at stall (Fig. 17);
* ``drive filter``: the periodic steady state of bridge, LC filter and motor, ripple current and
  zero-torque power, beside Eq. 11, Eq. 12 and Table 2's measurements;
* ``drive heatsink``: the largest sink resistance by the junction rule (Eq. 13) and the case rule, and
  R_cs, R_sink reduced from sink tests (Table 3).

No robot and no randomness: each is a calculation on its settings. The settings keep the units their
options carry in their names (``carrier_khz``, ``motor_inductance_uh``, ``capacitance_uf``: the command
line has no kHz, µH or µF edge unit); V, ohm, W, °C and °C/W otherwise. Each command may write its table
as CSV (``--csv PATH``).
"""

from __future__ import annotations

import math
import shlex
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from rhex.errors import InputError
from rhex.experiments.contract import Experiment, Progress, Result, register
from rhex.hardware import heatsink
from rhex.hardware.lc_filter import (BRIDGE_RESISTANCE_OHM, FIGURE_17_MOTOR_POWER_W, FILTER_CAPACITANCE_F,
                                     MOTOR_INDUCTANCE_H, MOTOR_RESISTANCE_OHM, THESIS_FILTER_CASES, FilterCase,
                                     LCFilter, MotorLoad, drive_steady_state, lc_corner_frequency,
                                     motor_corner_frequency)
from rhex.hardware.pwm import (CARRIER_FREQUENCY_HZ, TEST_SUPPLY_VOLTAGE_V, Modulation, average_voltage, leg_duties,
                               rms_voltage)
from rhex.settings import Namer, Settings, setting
from rhex.tables import format_table, write_csv

EQ11_MOTOR_CORNER_HZ = 1724.0  # §2.4, Eq. 11
EQ12_LC_CORNER_HZ = 6786.0  # §2.4, Eq. 12
PWM_DUTIES = (-1.0, -0.75, -0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0)

MICRO = 1e-6
KILO = 1e3
MILLI = 1e-3


def _csv_file(doc: str) -> Any:
    return setting(None, "", doc, optional=True, output=True, metavar="PATH")


@dataclass(frozen=True)
class BridgeSettings(Settings):
    """The bridge and the motor it drives (§2.4; defaults: the thesis's bench case)."""

    supply_v: float = setting(TEST_SUPPLY_VOLTAGE_V, "V", "bridge supply (§2.4)", metavar="V")
    carrier_khz: float = setting(CARRIER_FREQUENCY_HZ / KILO, "kHz", "PWM carrier frequency (§2.4)", metavar="KHZ")
    motor_inductance_uh: float = setting(MOTOR_INDUCTANCE_H / MICRO, "µH", "motor winding inductance (Eq. 11)",
                                         metavar="UH")
    motor_resistance_ohm: float = setting(MOTOR_RESISTANCE_OHM, "ohm", "motor winding resistance (Eq. 11)",
                                          metavar="OHM")
    bridge_resistance_ohm: float = setting(BRIDGE_RESISTANCE_OHM, "ohm", "bridge (MOSFET) series resistance (Table 1)",
                                           low_open=False, metavar="OHM")

    @property
    def carrier_hz(self) -> float:
        return self.carrier_khz * KILO

    def motor(self) -> MotorLoad:
        return MotorLoad(inductance=self.motor_inductance_uh * MICRO, resistance=self.motor_resistance_ohm)


@dataclass(frozen=True)
class PwmSettings(BridgeSettings):
    """The duties of the table (§2.4), into the bare motor."""

    duty: tuple[float, ...] = setting(PWM_DUTIES, "", "signed duty commands (§2.4; default -1 to 1 in steps of 0.25)",
                                      low=-1.0, low_open=False, high=1.0, nargs="+", metavar="D")
    csv: Path | None = _csv_file("write the table as CSV to this file")


@dataclass(frozen=True)
class FilterSettings(BridgeSettings):
    """The operating point and the filters of Table 2 (or one custom LC filter, Eq. 12)."""

    duty: float = setting(0.0, "", "signed duty (0: zero torque, Table 2)", low=-1.0, low_open=False, high=1.0,
                          metavar="D")
    modulation: str = setting(Modulation.LOCKED_ANTIPHASE.value, "", "bridge modulation (locked-antiphase: the "
                              "SA60's mode, §2.4)", choices=tuple(m.value for m in Modulation))
    inductance_uh: float | None = setting(None, "µH", "filter inductance of a single custom filter (default: the four "
                                          "Table 2 cases)", optional=True, metavar="UH")
    capacitance_uf: float = setting(FILTER_CAPACITANCE_F / MICRO, "µF", "filter capacitance of every filtered case "
                                    "(Eq. 12)", metavar="UF")
    capacitor_esr_ohm: float = setting(0.0, "ohm", "filter capacitor series resistance", low_open=False, metavar="OHM")
    csv: Path | None = _csv_file("write the table as CSV to this file")

    def cases(self) -> list[FilterCase]:
        """The filters to compute: Table 2's (with this capacitance and ESR), or the one custom filter."""
        capacitance = self.capacitance_uf * MICRO
        if self.inductance_uh is None:
            return [FilterCase(c.label, None if c.lc_filter is None else
                               LCFilter(c.lc_filter.inductance, capacitance, self.capacitor_esr_ohm),
                               c.measured_ripple_rms, c.measured_supply_current) for c in THESIS_FILTER_CASES]
        return [FilterCase("custom", LCFilter(self.inductance_uh * MICRO, capacitance, self.capacitor_esr_ohm),
                           float("nan"), float("nan"))]


TEST_WORDS = ("LABEL", "T_SINK_C", "T_CASE_C", "T_AMB_C", "HEAT_W")


ABSOLUTE_ZERO_C = -273.15   # °C: the lowest a temperature can be


@dataclass(frozen=True)
class HeatsinkSettings(Settings):
    """The design case of Eq. 13 (defaults: §2.4's) and the sink tests to reduce (default: Table 3's)."""

    heat_w: float = setting(heatsink.DESIGN_HEAT_W, "W", "heat to remove (§2.4)", metavar="W")
    junction_max_c: float = setting(heatsink.JUNCTION_MAX_C, "°C", "junction limit, above the ambient (Eq. 13)",
                                    low=ABSOLUTE_ZERO_C, metavar="C")
    case_max_c: float = setting(heatsink.CASE_MAX_C, "°C", "case limit, above the ambient (§2.4)", low=ABSOLUTE_ZERO_C,
                                metavar="C")
    ambient_c: float = setting(heatsink.DESIGN_AMBIENT_C, "°C", "design ambient (Eq. 13)", low=ABSOLUTE_ZERO_C, metavar="C")
    r_jc_c_per_w: float = setting(heatsink.SA60_R_JC, "°C/W", "junction-to-case resistance (SA60 datasheet)",
                                  low_open=False, metavar="C/W")
    r_cs_c_per_w: float = setting(heatsink.MEASURED_R_CS, "°C/W", "case-to-sink resistance (measured, §2.4)",
                                  low_open=False, metavar="C/W")
    # Each test is one text of its five words, shell-quoted so that a label may hold spaces (a repeated
    # five-word option; in a settings file, a list of such texts).
    test: tuple[str, ...] | None = setting(None, "", "a sink test to reduce: its label, sink, case and ambient "
                                           "temperatures in °C and heat in W (default: the two rows of Table 3)",
                                           optional=True, repeat=True, nargs=5, metavar=TEST_WORDS)
    reading_resolution_c: float = setting(1.0, "°C", "resolution of the temperature readings (Table 3 reads whole "
                                          "degrees)", low_open=False, metavar="C")
    csv: Path | None = _csv_file("write the test-reduction table as CSV to this file")

    def check(self, name: Namer) -> None:
        for option in ("junction_max_c", "case_max_c"):
            limit = getattr(self, option)
            if not limit > self.ambient_c:
                raise InputError(f"{name.of(option)} must be above {name.of('ambient_c')} ({self.ambient_c:g} °C); "
                                 f"got {limit:g} °C")
        for text in self.test or ():
            try:
                reading = _reading(text)
            except InputError as exc:
                raise InputError(f"{name.of('test')} {exc}") from None
            try:
                heatsink.reduce_sink_test(sink_temperature=reading.sink_temperature,
                                          case_temperature=reading.case_temperature, ambient=reading.ambient,
                                          heat=reading.heat, reading_resolution=self.reading_resolution_c)
            except InputError as exc:
                raise InputError(f"{name.of('test')} {reading.label}: {exc}") from None

    def readings(self) -> list[heatsink.SinkTestReading]:
        """The tests to reduce: the given ones, or Table 3."""
        return list(heatsink.TABLE_3) if self.test is None else [_reading(text) for text in self.test]


def _reading(text: str) -> heatsink.SinkTestReading:
    """One test's words, ``LABEL T_SINK_C T_CASE_C T_AMB_C HEAT_W``, as a reading (no Table 3 values)."""
    try:
        words = shlex.split(text)
    except ValueError as exc:
        raise InputError(f"{text!r}: {exc}") from None
    if len(words) != len(TEST_WORDS):
        raise InputError(f"{text!r}: give {' '.join(TEST_WORDS)}")
    label, *values = words
    numbers = []
    for word, value in zip(TEST_WORDS[1:], values):
        try:
            number = float(value)
        except ValueError:
            raise InputError(f"{label} {word} must be a number; got {value!r}") from None
        if not math.isfinite(number):
            raise InputError(f"{label} {word} must be a finite number; got {number}")
        numbers.append(number)
    return heatsink.SinkTestReading(label, *numbers, float("nan"), float("nan"))


# ---- results -------------------------------------------------------------------------------------------------

@dataclass
class DriveTable(Result):
    """A drive calculation's table: printed under its title and notes, written as CSV where ``csv`` names a file."""

    table: list[dict]
    csv: Path | None

    def rows(self) -> list[dict]:
        return self.table

    def write(self, out: Path | None) -> list[Path]:
        if self.csv is None:
            return []
        write_csv(self.csv, self.rows(), self.columns)
        return [self.csv]


@dataclass
class PwmResult(DriveTable):
    """Bridge voltage and bare-motor current against duty for both modulations (§2.4, Fig. 17)."""

    supply_v: float
    carrier_hz: float
    motor: MotorLoad
    bridge_resistance_ohm: float

    columns: ClassVar[tuple[str, ...]] = (
        "duty", "leg A anti-phase (%)", "mean (V)", "RMS unipolar (V)", "RMS anti-phase (V)",
        "ripple unipolar (mA RMS)", "ripple anti-phase (mA RMS)", "motor I unipolar (A RMS)",
        "motor I anti-phase (A RMS)", "motor P unipolar (W)", "motor P anti-phase (W)")

    def to_json(self) -> dict:
        return {"supply_v": self.supply_v, "carrier_hz": self.carrier_hz, "motor_inductance_h": self.motor.inductance,
                "motor_resistance_ohm": self.motor.resistance, "bridge_resistance_ohm": self.bridge_resistance_ohm,
                "rows": self.rows()}

    def report(self) -> str:
        title = (f"H-bridge at {self.supply_v:g} V, {self.carrier_hz / KILO:g} kHz into the bare motor at stall "
                 f"({self.motor.inductance / MICRO:g} µH, {self.motor.resistance:g} ohm; bridge "
                 f"{self.bridge_resistance_ohm:g} ohm), thesis §2.4")
        return (format_table(self.rows(), self.columns, title=title) + "\n"
                "thesis Fig. 17 (SA60, anti-phase, d = 0, bare motor): 1.0 A RMS, 14.2 W measured; the gap to the "
                "model is the motor's much lower impedance at 100 kHz (see `rhex drive filter`)")


def drive_pwm(params: None, settings: PwmSettings = PwmSettings(), *, seed: int = 0,
              progress: Progress | None = None) -> PwmResult:
    """Each duty's mean and RMS bridge voltage (both modulations) and the bare motor's steady state at stall."""
    supply, carrier, motor, bridge = settings.supply_v, settings.carrier_hz, settings.motor(), settings.bridge_resistance_ohm
    rows = []
    for duty in settings.duty:
        states = {m: drive_steady_state(m, duty=duty, supply_voltage=supply, carrier_frequency=carrier, motor=motor,
                                        source_resistance=bridge) for m in Modulation}
        uni, lap = states[Modulation.UNIPOLAR], states[Modulation.LOCKED_ANTIPHASE]
        rows.append({
            "duty": duty,
            "leg A anti-phase (%)": 100.0 * leg_duties(Modulation.LOCKED_ANTIPHASE, duty=duty)[0],
            "mean (V)": average_voltage(duty=duty, supply_voltage=supply),
            "RMS unipolar (V)": rms_voltage(Modulation.UNIPOLAR, duty=duty, supply_voltage=supply),
            "RMS anti-phase (V)": rms_voltage(Modulation.LOCKED_ANTIPHASE, duty=duty, supply_voltage=supply),
            "ripple unipolar (mA RMS)": uni.motor_ripple_rms / MILLI,
            "ripple anti-phase (mA RMS)": lap.motor_ripple_rms / MILLI,
            "motor I unipolar (A RMS)": uni.motor_current_rms,
            "motor I anti-phase (A RMS)": lap.motor_current_rms,
            "motor P unipolar (W)": uni.motor_power,
            "motor P anti-phase (W)": lap.motor_power,
        })
    return PwmResult(rows, settings.csv, supply, carrier, motor, bridge)


@dataclass
class FilterResult(DriveTable):
    """Ripple current and zero-torque power per filter, beside Eq. 11, Eq. 12 and Table 2."""

    settings: FilterSettings
    motor_corner_hz: float

    columns: ClassVar[tuple[str, ...]] = (
        "filter", "L (uH)", "C (uF)", "LC corner (Hz)", "ripple (mA RMS)", "ripple (mA p-p)", "motor I (A RMS)",
        "motor P (W)", "bridge P (W)", "supply P (W)", "supply I (mA)", "Table 2 ripple (mA RMS)",
        "Table 2 supply (mA)")

    def to_json(self) -> dict:
        s, motor = self.settings, self.settings.motor()
        return {"modulation": s.modulation, "supply_v": s.supply_v, "carrier_hz": s.carrier_hz, "duty": s.duty,
                "motor_inductance_h": motor.inductance, "motor_resistance_ohm": motor.resistance,
                "bridge_resistance_ohm": s.bridge_resistance_ohm, "capacitor_esr_ohm": s.capacitor_esr_ohm,
                "motor_corner_hz": self.motor_corner_hz, "thesis_motor_corner_hz": EQ11_MOTOR_CORNER_HZ,
                "thesis_lc_corner_hz": EQ12_LC_CORNER_HZ, "rows": self.rows()}

    def report(self) -> str:
        s, motor = self.settings, self.settings.motor()
        title = (f"{s.modulation} bridge, {s.supply_v:g} V, {s.carrier_hz / KILO:g} kHz, duty {s.duty:g}; motor "
                 f"{motor.inductance / MICRO:g} µH, {motor.resistance:g} ohm; bridge {s.bridge_resistance_ohm:g} ohm; "
                 f"capacitor ESR {s.capacitor_esr_ohm:g} ohm")
        notes = [
            f"motor L/R corner (Eq. 11): {self.motor_corner_hz:.0f} Hz (thesis {EQ11_MOTOR_CORNER_HZ:.0f} Hz); "
            f"Miller LC corner (Eq. 12): thesis {EQ12_LC_CORNER_HZ:.0f} Hz",
            "supply I is the model's loss current only; the measured draw also holds the SA60's own supply current.",
            f"Table 2: 24.0 V, d = 0 (50 % leg duty); bare motor per Fig. 17: 1.0 A RMS, {FIGURE_17_MOTOR_POWER_W} W.",
            "The model's Miller row is best because it uses the 25 µH datasheet value; measured, it is worse than "
            "10 µH (inductance at 100 kHz far below datasheet, §2.4).",
        ]
        return format_table(self.rows(), self.columns, title=title) + "\n" + "\n".join(notes)


def drive_filter(params: None, settings: FilterSettings = FilterSettings(), *, seed: int = 0,
                 progress: Progress | None = None) -> FilterResult:
    """The periodic steady state of bridge, filter and motor for each of Table 2's filters, or one custom one."""
    motor, modulation, cases = settings.motor(), Modulation(settings.modulation), settings.cases()
    rows = []
    for case in cases:
        state = drive_steady_state(modulation, duty=settings.duty, supply_voltage=settings.supply_v,
                                   carrier_frequency=settings.carrier_hz, motor=motor, lc_filter=case.lc_filter,
                                   source_resistance=settings.bridge_resistance_ohm)
        lc = case.lc_filter
        rows.append({
            "filter": case.label,
            "L (uH)": None if lc is None else lc.inductance / MICRO,
            "C (uF)": None if lc is None else lc.capacitance / MICRO,
            "LC corner (Hz)": None if lc is None else lc_corner_frequency(lc),
            "ripple (mA RMS)": state.motor_ripple_rms / MILLI,
            "ripple (mA p-p)": state.motor_ripple_peak_to_peak / MILLI,
            "motor I (A RMS)": state.motor_current_rms,
            "motor P (W)": state.motor_power,
            "bridge P (W)": state.bridge_power,
            "supply P (W)": state.supply_power,
            "supply I (mA)": state.supply_power / settings.supply_v / MILLI,
            "Table 2 ripple (mA RMS)": case.measured_ripple_rms / MILLI,
            "Table 2 supply (mA)": case.measured_supply_current / MILLI,
        })
    return FilterResult(rows, settings.csv, settings, motor_corner_frequency(motor))


@dataclass
class HeatsinkResult(DriveTable):
    """Both rules of Eq. 13 for the design case, and the reduced sink tests (Table 3); the CSV holds the tests."""

    settings: HeatsinkSettings
    need: heatsink.SinkRequirement

    columns: ClassVar[tuple[str, ...]] = (
        "test", "T_sink (C)", "T_case (C)", "T_amb (C)", "Q (W)", "R_cs (C/W)", "R_sink (C/W)", "+/- (C/W)",
        "Table 3 R_cs (C/W)", "Table 3 R_sink (C/W)", "max heat at design limits (W)")
    design_columns: ClassVar[tuple[str, ...]] = ("rule", "R_sink max (C/W)", "cooling needed")

    def design_rows(self) -> list[dict]:
        s, need = self.settings, self.need
        rows = [{"rule": f"junction {s.junction_max_c:g} C (Eq. 13)", "R_sink max (C/W)": need.junction_rule},
                {"rule": f"case {s.case_max_c:g} C", "R_sink max (C/W)": need.case_rule},
                {"rule": f"binding: {need.binding_rule}", "R_sink max (C/W)": need.required}]
        return [{**row, "cooling needed": heatsink.cooling_needed(row["R_sink max (C/W)"])} for row in rows]

    def to_json(self) -> dict:
        s, need = self.settings, self.need
        return {
            "design": {"heat_w": s.heat_w, "junction_max_c": s.junction_max_c, "case_max_c": s.case_max_c,
                       "ambient_c": s.ambient_c, "r_jc_c_per_w": s.r_jc_c_per_w, "r_cs_c_per_w": s.r_cs_c_per_w,
                       "junction_rule_c_per_w": need.junction_rule, "case_rule_c_per_w": need.case_rule,
                       "required_c_per_w": need.required, "binding_rule": need.binding_rule,
                       "cooling_needed": heatsink.cooling_needed(need.required)},
            "tests": self.rows(),
        }

    def report(self) -> str:
        s = self.settings
        design_title = (f"Required sink resistance for Q = {s.heat_w:g} W, ambient {s.ambient_c:g} C, R_jc "
                        f"{s.r_jc_c_per_w:g}, R_cs {s.r_cs_c_per_w:g} C/W (thesis §2.4 target: 0.34 C/W at 80 W, "
                        "R_cs 0.22)")
        test_title = ("Sink tests reduced: R_sink = (T_sink - T_amb)/Q, R_cs = (T_case - T_sink)/Q (Table 3); max "
                      "heat uses the design limits above with the test's R_cs and R_sink")
        return (format_table(self.design_rows(), self.design_columns, title=design_title) + "\n\n"
                + format_table(self.rows(), self.columns, title=test_title))


def drive_heatsink(params: None, settings: HeatsinkSettings = HeatsinkSettings(), *, seed: int = 0,
                   progress: Progress | None = None) -> HeatsinkResult:
    """The sink resistance both rules of Eq. 13 allow, and each test's R_cs, R_sink and the heat it would carry."""
    s = settings
    limits = {"junction_max": s.junction_max_c, "case_max": s.case_max_c, "ambient": s.ambient_c,
              "r_jc": s.r_jc_c_per_w}
    need = heatsink.size_heat_sink(heat=s.heat_w, r_cs=s.r_cs_c_per_w, **limits)
    rows = []
    for reading in s.readings():
        test = heatsink.reduce_sink_test(sink_temperature=reading.sink_temperature,
                                         case_temperature=reading.case_temperature, ambient=reading.ambient,
                                         heat=reading.heat, reading_resolution=s.reading_resolution_c)
        rows.append({
            "test": reading.label, "T_sink (C)": reading.sink_temperature, "T_case (C)": reading.case_temperature,
            "T_amb (C)": reading.ambient, "Q (W)": reading.heat, "R_cs (C/W)": test.r_cs,
            "R_sink (C/W)": test.r_sink, "+/- (C/W)": test.uncertainty, "Table 3 R_cs (C/W)": reading.table_r_cs,
            "Table 3 R_sink (C/W)": reading.table_r_sink,
            "max heat at design limits (W)": heatsink.max_heat(r_sink=test.r_sink, r_cs=test.r_cs, **limits),
        })
    return HeatsinkResult(rows, s.csv, s, need)


_DRIVE = {"robot": False, "seed": False, "out": ""}

PWM = register(Experiment(
    name="drive pwm",
    description="Mean and RMS H-bridge output for unipolar and locked anti-phase modulation against duty, and the "
                "resulting current ripple and dissipation in the bare motor at stall (§2.4).",
    settings=PwmSettings, run=drive_pwm, **_DRIVE))
FILTER = register(Experiment(
    name="drive filter",
    description="Periodic steady state of bridge, LC filter and motor: ripple current, motor and supply power, next "
                "to the thesis's measurements (§2.4, Eq. 11, Eq. 12, Table 2). Without --inductance-uh the four "
                "Table 2 cases are computed.",
    settings=FilterSettings, run=drive_filter, **_DRIVE))
HEATSINK = register(Experiment(
    name="drive heatsink",
    description="Required sink thermal resistance by the junction rule (Eq. 13) and the case rule, and R_cs, R_sink "
                "from sink tests (§2.4, Table 3). Defaults: the thesis design case and Table 3.",
    settings=HeatsinkSettings, run=drive_heatsink, **_DRIVE))
