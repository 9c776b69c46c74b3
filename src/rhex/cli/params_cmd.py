"""``rhex params show``: the parameter set with units, allowed ranges and thesis sources."""

from __future__ import annotations

import argparse

from rhex.cli.common import add_legs_option, add_param_options, params_from_args
from rhex.cli.output import dumps_json, format_table
from rhex.params import describe


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("params", help="show the robot's parameters", description="The robot's parameter set.")
    sub = parser.add_subparsers(dest="params_command", metavar="SUBCOMMAND", required=True)
    show = sub.add_parser("show", help="print every parameter with its value, unit, allowed range and source",
                          description="Print every parameter (after the --legs set and any --params/--set overrides) with unit, "
                                      "allowed range and source.")
    add_legs_option(show, default="radial")
    add_param_options(show)
    show.add_argument("--json", action="store_true", help="print {group: {name: value}} as JSON")
    show.set_defaults(func=run_show)


def run_show(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    if args.json:
        print(dumps_json(params.to_dict()))
        return 0
    values = params.to_dict()
    rows = []
    for row in describe():
        group, name = row["key"].split(".")
        rows.append({**row, "value": values[group][name]})
    print(format_table(rows, ["key", "value", "unit", "allowed", "doc"], title="RHex parameters (SI units)"))
    return 0
