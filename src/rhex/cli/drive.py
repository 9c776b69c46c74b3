"""``rhex drive``: motor-drive design tools of thesis §2.4 (PWM, LC filter, heat sink).

Options carry their units in their names (``--supply-v``, ``--inductance-uh``);
defaults reproduce the thesis's cases. Out-of-range input raises
:class:`rhex.errors.InputError` naming the option, before anything is written.
"""

from __future__ import annotations

import argparse
from typing import Any

from rhex.cli.output import check_output_file, dumps_json, format_table, output_path, write_csv
from rhex.errors import InputError
from rhex.hardware import heatsink
from rhex.hardware._checks import require_finite, require_in_range, require_non_negative, require_positive
from rhex.hardware.lc_filter import (
    BRIDGE_RESISTANCE_OHM,
    FIGURE_17_MOTOR_POWER_W,
    FILTER_CAPACITANCE_F,
    MOTOR_INDUCTANCE_H,
    MOTOR_RESISTANCE_OHM,
    THESIS_FILTER_CASES,
    FilterCase,
    LCFilter,
    MotorLoad,
    drive_steady_state,
    lc_corner_frequency,
    motor_corner_frequency,
)
from rhex.hardware.pwm import (
    CARRIER_FREQUENCY_HZ,
    TEST_SUPPLY_VOLTAGE_V,
    Modulation,
    average_voltage,
    leg_duties,
    rms_voltage,
)

EQ11_MOTOR_CORNER_HZ = 1724.0  # §2.4, Eq. 11
EQ12_LC_CORNER_HZ = 6786.0  # §2.4, Eq. 12
PWM_DUTIES = (-1.0, -0.75, -0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0)

MICRO = 1e-6
KILO = 1e3
MILLI = 1e-3


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``drive`` with its ``pwm``, ``filter`` and ``heatsink`` subcommands."""
    drive = subparsers.add_parser(
        "drive",
        help="motor-drive design: PWM modulation, LC output filter, heat sink (thesis §2.4)",
        description="Motor-drive design tools after thesis §2.4 (Motor Drive Redesign).",
    )
    commands = drive.add_subparsers(dest="drive_command", metavar="SUBCOMMAND", required=True)

    pwm = commands.add_parser(
        "pwm",
        help="mean/RMS bridge voltage and bare-motor ripple vs duty, unipolar and locked anti-phase",
        description=(
            "Mean and RMS H-bridge output for unipolar and locked anti-phase modulation against duty, "
            "and the resulting current ripple and dissipation in the bare motor at stall (§2.4)."
        ),
    )
    _add_supply_options(pwm)
    pwm.add_argument(
        "--duty",
        type=float,
        nargs="+",
        default=list(PWM_DUTIES),
        metavar="D",
        help="signed duty commands in [-1, 1] (default: -1 to 1 in steps of 0.25)",
    )
    _add_motor_options(pwm)
    _add_output_options(pwm)
    pwm.set_defaults(func=run_pwm)

    lc = commands.add_parser(
        "filter",
        help="motor ripple current and zero-torque power with and without LC filters (Eq. 11, 12, Table 2)",
        description=(
            "Periodic steady state of bridge, LC filter and motor: ripple current, motor and supply power, "
            "next to the thesis's measurements (§2.4, Eq. 11, Eq. 12, Table 2). Without --inductance-uh the "
            "four Table 2 cases are computed."
        ),
    )
    _add_supply_options(lc)
    lc.add_argument(
        "--duty", type=float, default=0.0, metavar="D", help="signed duty in [-1, 1] (default 0: zero torque, Table 2)"
    )
    lc.add_argument(
        "--modulation",
        choices=[m.value for m in Modulation],
        default=Modulation.LOCKED_ANTIPHASE.value,
        help="bridge modulation (default: locked-antiphase, the SA60's mode, §2.4)",
    )
    lc.add_argument(
        "--inductance-uh",
        type=float,
        default=None,
        help="filter inductance in µH for a single custom filter, > 0 (default: the Table 2 cases)",
    )
    lc.add_argument(
        "--capacitance-uf",
        type=float,
        default=FILTER_CAPACITANCE_F / MICRO,
        help="filter capacitance in µF for every filtered case, > 0 (default 22, Eq. 12)",
    )
    lc.add_argument(
        "--capacitor-esr-ohm",
        type=float,
        default=0.0,
        help="filter capacitor series resistance in ohm, >= 0 (default 0)",
    )
    _add_motor_options(lc)
    _add_output_options(lc)
    lc.set_defaults(func=run_filter)

    sink = commands.add_parser(
        "heatsink",
        help="required heat-sink resistance (Eq. 13) and reduction of sink tests (Table 3)",
        description=(
            "Required sink thermal resistance by the junction rule (Eq. 13) and the case rule, and "
            "R_cs, R_sink from sink tests (§2.4, Table 3). Defaults: the thesis design case and Table 3."
        ),
    )
    sink.add_argument(
        "--heat-w", type=float, default=heatsink.DESIGN_HEAT_W, help="heat to remove in W, > 0 (default 80, §2.4)"
    )
    sink.add_argument(
        "--junction-max-c",
        type=float,
        default=heatsink.JUNCTION_MAX_C,
        help="junction limit in °C, above ambient (default 150, Eq. 13)",
    )
    sink.add_argument(
        "--case-max-c",
        type=float,
        default=heatsink.CASE_MAX_C,
        help="case limit in °C, above ambient (default 85, §2.4)",
    )
    sink.add_argument(
        "--ambient-c", type=float, default=heatsink.DESIGN_AMBIENT_C, help="design ambient in °C (default 40, Eq. 13)"
    )
    sink.add_argument(
        "--r-jc-c-per-w",
        type=float,
        default=heatsink.SA60_R_JC,
        help="junction-to-case resistance in °C/W, >= 0 (default 1.6, SA60)",
    )
    sink.add_argument(
        "--r-cs-c-per-w",
        type=float,
        default=heatsink.MEASURED_R_CS,
        help="case-to-sink resistance in °C/W, >= 0 (default 0.22, measured, §2.4)",
    )
    sink.add_argument(
        "--test",
        nargs=5,
        action="append",
        metavar=("LABEL", "T_SINK_C", "T_CASE_C", "T_AMB_C", "HEAT_W"),
        help="a sink test to reduce: sink, case and ambient temperatures in °C and heat in W; repeatable "
        "(default: the two rows of Table 3)",
    )
    sink.add_argument(
        "--reading-resolution-c",
        type=float,
        default=1.0,
        help="resolution of the temperature readings in °C, >= 0 (default 1, Table 3 reads whole degrees)",
    )
    _add_output_options(sink, csv_help="write the test-reduction table as CSV to this file")
    sink.set_defaults(func=run_heatsink)


def _add_supply_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--supply-v", type=float, default=TEST_SUPPLY_VOLTAGE_V, help="bridge supply in V, > 0 (default 24.0, §2.4)"
    )
    parser.add_argument(
        "--carrier-khz",
        type=float,
        default=CARRIER_FREQUENCY_HZ / KILO,
        help="PWM carrier frequency in kHz, > 0 (default 100, §2.4)",
    )


def _add_motor_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--motor-inductance-uh",
        type=float,
        default=MOTOR_INDUCTANCE_H / MICRO,
        help="motor winding inductance in µH, > 0 (default 120, Eq. 11)",
    )
    parser.add_argument(
        "--motor-resistance-ohm",
        type=float,
        default=MOTOR_RESISTANCE_OHM,
        help="motor winding resistance in ohm, > 0 (default 1.3, Eq. 11)",
    )
    parser.add_argument(
        "--bridge-resistance-ohm",
        type=float,
        default=BRIDGE_RESISTANCE_OHM,
        help="bridge (MOSFET) series resistance in ohm, >= 0 (default 0.45, Table 1)",
    )


def _add_output_options(parser: argparse.ArgumentParser, csv_help: str = "write the table as CSV to this file") -> None:
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument("--csv", type=output_path, default=None, metavar="PATH", help=csv_help)


def _supply(args: argparse.Namespace) -> tuple[float, float]:
    """Validated supply (V) and carrier (Hz)."""
    supply = require_positive("--supply-v", args.supply_v, "V")
    carrier = require_positive("--carrier-khz", args.carrier_khz, "kHz") * KILO
    return supply, carrier


def _motor(args: argparse.Namespace) -> tuple[MotorLoad, float]:
    """Validated motor load and bridge resistance (ohm)."""
    inductance = require_positive("--motor-inductance-uh", args.motor_inductance_uh, "µH") * MICRO
    resistance = require_positive("--motor-resistance-ohm", args.motor_resistance_ohm, "ohm")
    bridge = require_non_negative("--bridge-resistance-ohm", args.bridge_resistance_ohm, "ohm")
    return MotorLoad(inductance=inductance, resistance=resistance), bridge


def _check_csv(args: argparse.Namespace) -> None:
    if args.csv is not None:
        check_output_file("--csv", args.csv)


def _emit(
    args: argparse.Namespace,
    payload: dict[str, Any],
    tables: list[str],
    csv_rows: list[dict[str, Any]],
    columns: list[str],
) -> int:
    """Write the CSV if asked, then print JSON or the plain tables."""
    if args.csv is not None:
        write_csv(args.csv, csv_rows, columns)
    print(dumps_json(payload) if args.json else "\n\n".join(tables))
    return 0


PWM_COLUMNS = [
    "duty",
    "leg A anti-phase (%)",
    "mean (V)",
    "RMS unipolar (V)",
    "RMS anti-phase (V)",
    "ripple unipolar (mA RMS)",
    "ripple anti-phase (mA RMS)",
    "motor I unipolar (A RMS)",
    "motor I anti-phase (A RMS)",
    "motor P unipolar (W)",
    "motor P anti-phase (W)",
]


def run_pwm(args: argparse.Namespace) -> int:
    """Table of bridge voltage and bare-motor current against duty for both topologies."""
    _check_csv(args)
    supply, carrier = _supply(args)
    duties = [require_in_range("--duty", d, -1.0, 1.0) for d in args.duty]
    motor, bridge = _motor(args)
    rows = []
    for duty in duties:
        states = {
            m: drive_steady_state(
                m, duty=duty, supply_voltage=supply, carrier_frequency=carrier, motor=motor, source_resistance=bridge
            )
            for m in Modulation
        }
        uni, lap = states[Modulation.UNIPOLAR], states[Modulation.LOCKED_ANTIPHASE]
        rows.append(
            {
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
            }
        )
    title = (
        f"H-bridge at {supply:g} V, {carrier / KILO:g} kHz into the bare motor at stall "
        f"({motor.inductance / MICRO:g} µH, {motor.resistance:g} ohm; bridge {bridge:g} ohm), thesis §2.4"
    )
    note = (
        "thesis Fig. 17 (SA60, anti-phase, d = 0, bare motor): 1.0 A RMS, 14.2 W measured; the gap to the model "
        "is the motor's much lower impedance at 100 kHz (see `rhex drive filter`)"
    )
    payload = {
        "supply_v": supply,
        "carrier_hz": carrier,
        "motor_inductance_h": motor.inductance,
        "motor_resistance_ohm": motor.resistance,
        "bridge_resistance_ohm": bridge,
        "rows": rows,
    }
    return _emit(args, payload, [format_table(rows, PWM_COLUMNS, title=title) + "\n" + note], rows, PWM_COLUMNS)


FILTER_COLUMNS = [
    "filter",
    "L (uH)",
    "C (uF)",
    "LC corner (Hz)",
    "ripple (mA RMS)",
    "ripple (mA p-p)",
    "motor I (A RMS)",
    "motor P (W)",
    "bridge P (W)",
    "supply P (W)",
    "supply I (mA)",
    "Table 2 ripple (mA RMS)",
    "Table 2 supply (mA)",
]


def run_filter(args: argparse.Namespace) -> int:
    """Ripple current and zero-torque power for the Table 2 filters or one custom filter."""
    _check_csv(args)
    supply, carrier = _supply(args)
    duty = require_in_range("--duty", args.duty, -1.0, 1.0)
    motor, bridge = _motor(args)
    capacitance = require_positive("--capacitance-uf", args.capacitance_uf, "µF") * MICRO
    esr = require_non_negative("--capacitor-esr-ohm", args.capacitor_esr_ohm, "ohm")
    if args.inductance_uh is None:
        cases = [
            FilterCase(
                c.label,
                None if c.lc_filter is None else LCFilter(c.lc_filter.inductance, capacitance, esr),
                c.measured_ripple_rms,
                c.measured_supply_current,
            )
            for c in THESIS_FILTER_CASES
        ]
    else:
        inductance = require_positive("--inductance-uh", args.inductance_uh, "µH") * MICRO
        cases = [FilterCase("custom", LCFilter(inductance, capacitance, esr), float("nan"), float("nan"))]
    modulation = Modulation(args.modulation)
    rows = []
    for case in cases:
        state = drive_steady_state(
            modulation,
            duty=duty,
            supply_voltage=supply,
            carrier_frequency=carrier,
            motor=motor,
            lc_filter=case.lc_filter,
            source_resistance=bridge,
        )
        lc = case.lc_filter
        rows.append(
            {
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
                "supply I (mA)": state.supply_power / supply / MILLI,
                "Table 2 ripple (mA RMS)": case.measured_ripple_rms / MILLI,
                "Table 2 supply (mA)": case.measured_supply_current / MILLI,
            }
        )
    corner = motor_corner_frequency(motor)
    title = (
        f"{modulation.value} bridge, {supply:g} V, {carrier / KILO:g} kHz, duty {duty:g}; motor "
        f"{motor.inductance / MICRO:g} µH, {motor.resistance:g} ohm; bridge {bridge:g} ohm; capacitor ESR {esr:g} ohm"
    )
    notes = "\n".join(
        [
            f"motor L/R corner (Eq. 11): {corner:.0f} Hz (thesis {EQ11_MOTOR_CORNER_HZ:.0f} Hz); "
            f"Miller LC corner (Eq. 12): thesis {EQ12_LC_CORNER_HZ:.0f} Hz",
            "supply I is the model's loss current only; the measured draw also holds the SA60's own supply current.",
            f"Table 2: 24.0 V, d = 0 (50 % leg duty); bare motor per Fig. 17: 1.0 A RMS, {FIGURE_17_MOTOR_POWER_W} W.",
            "The model's Miller row is best because it uses the 25 µH datasheet value; measured, it is worse than "
            "10 µH (inductance at 100 kHz far below datasheet, §2.4).",
        ]
    )
    payload = {
        "modulation": modulation.value,
        "supply_v": supply,
        "carrier_hz": carrier,
        "duty": duty,
        "motor_inductance_h": motor.inductance,
        "motor_resistance_ohm": motor.resistance,
        "bridge_resistance_ohm": bridge,
        "capacitor_esr_ohm": esr,
        "motor_corner_hz": corner,
        "thesis_motor_corner_hz": EQ11_MOTOR_CORNER_HZ,
        "thesis_lc_corner_hz": EQ12_LC_CORNER_HZ,
        "rows": rows,
    }
    return _emit(args, payload, [format_table(rows, FILTER_COLUMNS, title=title) + "\n" + notes], rows, FILTER_COLUMNS)


DESIGN_COLUMNS = ["rule", "R_sink max (C/W)", "cooling needed"]
TEST_COLUMNS = [
    "test",
    "T_sink (C)",
    "T_case (C)",
    "T_amb (C)",
    "Q (W)",
    "R_cs (C/W)",
    "R_sink (C/W)",
    "+/- (C/W)",
    "Table 3 R_cs (C/W)",
    "Table 3 R_sink (C/W)",
    "max heat at design limits (W)",
]


def _sink_tests(args: argparse.Namespace) -> list[heatsink.SinkTestReading]:
    """The readings of --test, or Table 3."""
    if args.test is None:
        return list(heatsink.TABLE_3)
    readings = []
    for label, *values in args.test:
        numbers = []
        for name, text in zip(("T_SINK_C", "T_CASE_C", "T_AMB_C", "HEAT_W"), values):
            try:
                number = float(text)
            except ValueError:
                raise InputError(f"--test {label} {name} must be a number; got {text!r}") from None
            numbers.append(require_finite(f"--test {label} {name}", number))
        readings.append(heatsink.SinkTestReading(label, *numbers, float("nan"), float("nan")))
    return readings


def run_heatsink(args: argparse.Namespace) -> int:
    """Required sink resistance by both rules of Eq. 13, and reduced sink tests."""
    _check_csv(args)
    heat = require_positive("--heat-w", args.heat_w, "W")
    ambient = require_finite("--ambient-c", args.ambient_c)
    for option, limit in (("--junction-max-c", args.junction_max_c), ("--case-max-c", args.case_max_c)):
        if not require_finite(option, limit) > ambient:
            raise InputError(f"{option} must be above --ambient-c ({ambient:g} °C); got {limit:g} °C")
    r_jc = require_non_negative("--r-jc-c-per-w", args.r_jc_c_per_w, "°C/W")
    r_cs = require_non_negative("--r-cs-c-per-w", args.r_cs_c_per_w, "°C/W")
    resolution = require_non_negative("--reading-resolution-c", args.reading_resolution_c, "°C")
    limits = {"junction_max": args.junction_max_c, "case_max": args.case_max_c, "ambient": ambient, "r_jc": r_jc}

    need = heatsink.size_heat_sink(heat=heat, r_cs=r_cs, **limits)
    design_rows = [
        {"rule": f"junction {args.junction_max_c:g} C (Eq. 13)", "R_sink max (C/W)": need.junction_rule},
        {"rule": f"case {args.case_max_c:g} C", "R_sink max (C/W)": need.case_rule},
        {"rule": f"binding: {need.binding_rule}", "R_sink max (C/W)": need.required},
    ]
    for row in design_rows:
        row["cooling needed"] = heatsink.cooling_needed(row["R_sink max (C/W)"])

    test_rows = []
    for reading in _sink_tests(args):
        try:
            result = heatsink.reduce_sink_test(
                sink_temperature=reading.sink_temperature,
                case_temperature=reading.case_temperature,
                ambient=reading.ambient,
                heat=reading.heat,
                reading_resolution=resolution,
            )
        except InputError as exc:
            raise InputError(f"--test {reading.label}: {exc}") from None
        test_rows.append(
            {
                "test": reading.label,
                "T_sink (C)": reading.sink_temperature,
                "T_case (C)": reading.case_temperature,
                "T_amb (C)": reading.ambient,
                "Q (W)": reading.heat,
                "R_cs (C/W)": result.r_cs,
                "R_sink (C/W)": result.r_sink,
                "+/- (C/W)": result.uncertainty,
                "Table 3 R_cs (C/W)": reading.table_r_cs,
                "Table 3 R_sink (C/W)": reading.table_r_sink,
                "max heat at design limits (W)": heatsink.max_heat(
                    r_sink=result.r_sink, r_cs=result.r_cs, **limits
                ),
            }
        )
    design_title = (
        f"Required sink resistance for Q = {heat:g} W, ambient {ambient:g} C, R_jc {r_jc:g}, R_cs {r_cs:g} C/W "
        "(thesis §2.4 target: 0.34 C/W at 80 W, R_cs 0.22)"
    )
    test_title = (
        "Sink tests reduced: R_sink = (T_sink - T_amb)/Q, R_cs = (T_case - T_sink)/Q (Table 3); max heat uses "
        "the design limits above with the test's R_cs and R_sink"
    )
    payload = {
        "design": {
            "heat_w": heat,
            "junction_max_c": args.junction_max_c,
            "case_max_c": args.case_max_c,
            "ambient_c": ambient,
            "r_jc_c_per_w": r_jc,
            "r_cs_c_per_w": r_cs,
            "junction_rule_c_per_w": need.junction_rule,
            "case_rule_c_per_w": need.case_rule,
            "required_c_per_w": need.required,
            "binding_rule": need.binding_rule,
            "cooling_needed": heatsink.cooling_needed(need.required),
        },
        "tests": test_rows,
    }
    tables = [
        format_table(design_rows, DESIGN_COLUMNS, title=design_title),
        format_table(test_rows, TEST_COLUMNS, title=test_title),
    ]
    return _emit(args, payload, tables, test_rows, TEST_COLUMNS)
