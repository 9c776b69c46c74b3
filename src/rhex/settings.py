"""Settings as data: dataclass fields that carry their unit, allowed range, source and command-line edge.

The robot's parameters (:mod:`rhex.params`), every experiment's settings and the
controllers' settings declare their fields with :func:`setting`; one checker, one
TOML/JSON round trip and one command-line driver (:mod:`rhex.cli.driver`) serve
them all. Values are SI inside; a field may name the unit it is shown in at the
edges (``edge="deg"``, ``"cm"``): the command line reads and the error messages
speak that unit, the dataclass holds SI.

A field out of range, of the wrong type, NaN or unknown raises
:class:`rhex.errors.InputError` naming the field (or its command-line option)
and what is allowed.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from rhex.errors import InputError

S = TypeVar("S", bound="Settings")


@dataclass(frozen=True)
class Edge:
    """A unit shown at the edges (command line, messages) and its conversion to and from SI."""

    unit: str
    to_si: Callable[[float], float]
    from_si: Callable[[float], float]


EDGES = {
    "deg": Edge("deg", math.radians, math.degrees),
    "deg/s": Edge("deg/s", math.radians, math.degrees),
    "cm": Edge("cm", lambda v: v / 100, lambda v: v * 100),
    "mm": Edge("mm", lambda v: v / 1000, lambda v: v * 1000),
    "ms": Edge("ms", lambda v: v / 1000, lambda v: v * 1000),
}


def setting(default: Any = dataclasses.MISSING, unit: str = "", doc: str = "", *, low: float | None = 0.0,
            low_open: bool = True, high: float | None = None, high_open: bool = False,
            choices: tuple[str, ...] | None = None, edge: str | None = None, optional: bool = False,
            flag: str | None = None, dest: str | None = None, metavar: str | tuple[str, ...] | None = None, cli: bool = True,
            required: bool = False, output: bool = False, nargs: int | str | None = None, sep: str | None = None,
            repeat: bool = False, search: tuple[float, float] | None = None,
            default_factory: Callable[[], Any] | None = None) -> Any:
    """A settings field: its SI unit, a one-line doc (with its source), the allowed range (``low``/``high``,
    open or closed; ``choices`` for strings), ``edge`` (the unit shown at the command line), ``optional``
    (None allowed: "not set"), and its command-line option (``flag``, default ``--name-with-dashes``;
    ``dest``: the name argparse keeps the option under, if not the field's; ``cli=False``: settable from code
    and TOML only; ``required``: the command line must give it;
    ``output``: a file the run writes; ``search``: the (low, high) range, SI, an optimiser may search, within the
    allowed range: :mod:`rhex.experiments.optimize`). A tuple field is given as ``nargs`` values after its option, as one
    ``sep``-separated value, or one value per repeated option (``repeat``; with ``nargs`` too, a repetition's
    words are one text element, shell-quoted, which the experiment parses); the range applies to each
    element. A field whose default is a :class:`Settings` (``default_factory``) is a nested group, set on
    the command line as ``--flag KEY=VALUE``."""
    if edge is not None and edge not in EDGES:
        raise ValueError(f"unknown edge unit {edge!r}; known: {', '.join(EDGES)}")
    metadata = {"unit": unit, "doc": doc, "low": low, "low_open": low_open, "high": high, "high_open": high_open,
                "choices": choices, "edge": edge, "optional": optional, "flag": flag, "metavar": metavar, "cli": cli,
                "dest": dest, "required": required, "output": output, "nargs": nargs, "sep": sep, "repeat": repeat,
                "search": search}
    if default_factory is not None:
        return field(default_factory=default_factory, metadata=metadata)
    return field(default=default, metadata=metadata)


class Settings:
    """Base of the settings dataclasses (frozen): one ``validate()``, dict and TOML round trips, a table.

    Subclasses add their cross-field rules in :meth:`check`."""

    def validate(self, *, cli: bool = False, prefix: str = "") -> None:
        """Check every field against its range (nested groups too), then :meth:`check`. ``cli``: name fields
        by their command-line option and show values in their edge units; ``prefix``: a nested group's name."""
        for f, value in _items(self):
            if _is_group(value):
                value.validate(cli=cli, prefix=group_prefix(f, prefix, cli))
            else:
                check_value(label(f, cli=cli, prefix=prefix), f, value, cli=cli)
        self.check(Namer(type(self), cli, prefix))

    def check(self, name: Namer) -> None:
        """Cross-field rules; ``name.of(field)`` and ``name.show(field, value)`` word the message."""

    def check_robot(self, params: Any, name: Namer) -> None:
        """Rules against the robot's parameters (:class:`rhex.params.RobotParams`), e.g. a torque within the
        motors' reach, worded by ``name``; checked, like :meth:`validate`, before anything runs or is written."""

    def to_dict(self) -> dict[str, Any]:
        """The settings as plain data (SI; nested groups as dicts), for JSON and TOML."""
        return {f.name: (v.to_dict() if isinstance(v, Settings) else str(v) if isinstance(v, Path) else v)
                for f, v in _items(self)}

    @classmethod
    def from_dict(cls: type[S], data: dict[str, Any], *, where: str = "") -> S:
        """Settings from plain data (the defaults for keys not given), checked; unknown keys are refused."""
        return cls().with_changes(data, where=where)

    def with_changes(self: S, changes: dict[str, Any], *, where: str = "", cli: bool = False, prefix: str = "") -> S:
        """A copy with ``changes`` applied (nested groups as dicts or dotted keys ``group.name``), checked."""
        values = {f.name: v for f, v in _items(self)}
        fields = {f.name: f for f in dataclasses.fields(self)}
        nested: dict[str, dict[str, Any]] = {}
        for key, value in changes.items():
            head, _, rest = key.partition(".")
            f = fields.get(head)
            if f is None:
                has = f"has: {', '.join(fields)}" if fields else "has none"
                raise InputError(f"{where}unknown setting {prefix + key!r}; {type(self).__name__} {has}")
            if _is_group(values[head]):
                if rest:
                    nested.setdefault(head, {})[rest] = value
                elif isinstance(value, dict):
                    nested.setdefault(head, {}).update(value)
                else:
                    raise InputError(f"{where}{key} is a group of settings; give a table of its values")
            elif rest:
                raise InputError(f"{where}unknown setting {key!r}: {head} has no parts")
            else:
                values[head] = coerce(where + label(f, cli=cli, prefix=prefix), f, value)
        for head, sub in nested.items():
            values[head] = values[head].with_changes(sub, where=where, cli=cli,
                                                     prefix=group_prefix(fields[head], prefix, cli))
        new = dataclasses.replace(self, **values)
        try:
            new.validate(cli=cli, prefix=prefix)
        except InputError as exc:
            if where and not str(exc).startswith(where):
                raise InputError(f"{where}{exc}") from None
            raise
        return new

    @classmethod
    def from_toml(cls: type[S], path: Path) -> S:
        """Settings from a TOML file of the fields to change (nested groups as TOML tables)."""
        return cls.from_dict(read_toml(path, "settings file"), where=f"settings file {path}: ")

    @classmethod
    def describe(cls) -> list[dict[str, Any]]:
        """One row per field (nested groups flattened to dotted keys): key, default, unit, allowed, doc."""
        rows = []
        for f, value in _items(cls()):
            if _is_group(value):
                rows += [{**row, "key": f"{f.name}.{row['key']}"} for row in type(value).describe()]
            else:
                rows.append({"key": f.name, "default": value, "unit": f.metadata["unit"], "allowed": allowed(f),
                             "doc": f.metadata["doc"]})
        return rows


class Namer:
    """Words a cross-field message: a field's name (or option) and a value in its edge unit."""

    def __init__(self, cls: type, cli: bool, prefix: str = ""):
        self.fields = {f.name: f for f in dataclasses.fields(cls)}
        self.cli, self.prefix = cli, prefix

    def of(self, name: str) -> str:
        return label(self.fields[name], cli=self.cli, prefix=self.prefix)

    def show(self, name: str, value: Any) -> str:
        f = self.fields[name]
        return shown(f, value, cli=self.cli)


def read_toml(path: Path, what: str = "file") -> dict[str, Any]:
    """A TOML file's tables, or InputError naming ``what`` (e.g. "parameter file") and why it cannot be read."""
    try:
        return tomllib.loads(Path(path).read_text())
    except FileNotFoundError:
        raise InputError(f"{what} {path} does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{what} {path} is not valid TOML: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{what} {path} cannot be read: {exc}") from None


def option(f: dataclasses.Field) -> str:
    """A field's command-line option."""
    return f.metadata.get("flag") or "--" + f.name.replace("_", "-")


def label(f: dataclasses.Field, *, cli: bool, prefix: str = "") -> str:
    """How a message names a field: its option on the command line (``--height``), else its name; a nested
    group's field after the group's (``--gait front.touchdown_angle``, ``gait.front.touchdown_angle``)."""
    if prefix:
        return prefix + f.name
    return option(f) if cli and f.metadata.get("cli", True) else f.name


def group_prefix(f: dataclasses.Field, prefix: str, cli: bool) -> str:
    """The prefix of a nested group's fields in messages (see :func:`label`)."""
    if prefix:
        return f"{prefix}{f.name}."
    return f"{option(f)} " if cli and f.metadata.get("cli", True) else f"{f.name}."


def kind_of(f: dataclasses.Field) -> str:
    """``"int"``, ``"float"``, ``"str"``, ``"bool"`` (or a group's class name): the field's type, None stripped."""
    kind = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type))
    return kind.replace(" | None", "").replace("None | ", "")


def _items(obj: Any) -> list[tuple[dataclasses.Field, Any]]:
    return [(f, getattr(obj, f.name)) for f in dataclasses.fields(obj)]


def _is_group(value: Any) -> bool:
    return isinstance(value, Settings)


def element_kind(f: dataclasses.Field) -> str:
    """The element type of a tuple field (``tuple[float, ...]`` -> ``"float"``)."""
    inner = kind_of(f)[len("tuple["):-1]
    return inner.split(",")[0].strip()


def edge_of(f: dataclasses.Field, cli: bool) -> Edge | None:
    e = f.metadata.get("edge")
    return EDGES[e] if cli and e else None


def shown(f: dataclasses.Field, value: Any, *, cli: bool) -> str:
    """``value`` as the user sees it: in the field's edge unit on the command line, with its unit."""
    e = edge_of(f, cli)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return repr(value) if isinstance(value, str) else str(value)
    number = e.from_si(value) if e else value
    return f"{number:g} {e.unit if e else _shown_unit(f)}".strip()


def coerce(key: str, f: dataclasses.Field, value: Any, kind: str | None = None) -> Any:
    """``value`` as the field's type (an int for an int field, a float for a float, ...), or InputError."""
    kind = kind or kind_of(f)
    if f.metadata.get("optional") and (value is None or (kind != "str" and isinstance(value, str)
                                                         and value.strip().lower() == "none")):
        return None                                  # a file's "none": TOML has no null
    if kind == "str":
        if not isinstance(value, str):
            raise InputError(f"{key} must be a string ({allowed(f)}), got {value!r}")
        return value
    if kind == "Path":
        if not isinstance(value, (str, Path)):
            raise InputError(f"{key} must be a file name, got {value!r}")
        return Path(value)
    if kind.startswith("tuple"):
        count = None if f.metadata.get("repeat") else f.metadata.get("nargs")     # repeat: nargs per element
        if not isinstance(value, (list, tuple)) or (isinstance(count, int) and len(value) != count):
            raise InputError(f"{key} must be a list of {count or 'one or more'} values, got {value!r}")
        return tuple(coerce(key, f, v, element_kind(f)) for v in value)
    if kind == "bool":
        if not isinstance(value, bool):
            raise InputError(f"{key} must be true or false, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{key} must be a number ({allowed(f)}), got {value!r}")
    if kind == "int":
        if not math.isfinite(value) or float(value) != int(value):
            raise InputError(f"{key} must be a whole number ({allowed(f)}), got {value!r}")
        return int(value)
    return float(value)


def parse_text(key: str, f: dataclasses.Field, text: str, *, kind: str | None = None,
               none: bool = True) -> Any:
    """A value typed on the command line: a number (in the field's edge unit), a string, or ``none`` (for an
    optional field; ``none=False``: not for an element of a list)."""
    kind = kind or kind_of(f)
    if none and f.metadata.get("optional") and text.strip().lower() == "none":
        return None
    if kind == "str":
        return text
    if kind == "bool":
        if text.lower() not in ("true", "false", "yes", "no", "1", "0"):
            raise InputError(f"{key} must be true or false, got {text!r}")
        return text.lower() in ("true", "yes", "1")
    try:
        number = int(text) if kind == "int" else float(text)
    except ValueError:
        raise InputError(f"{key} must be a {'whole number' if kind == 'int' else 'number'} "
                         f"({allowed(f, cli=True, none=none)}), got {text!r}") from None
    e = edge_of(f, True)
    return e.to_si(number) if e else number


# A bound is met to this relative tolerance: a value typed in edge units (degrees, cm) and converted to SI
# may differ from the SI bound in its last bit.
_BOUND_RTOL = 1e-12


def check_value(key: str, f: dataclasses.Field, value: Any, *, cli: bool = False) -> None:
    """Refuse a value outside the field's choices or range (InputError naming ``key`` and what is allowed)."""
    m = f.metadata
    if value is None and m.get("optional"):
        return
    if isinstance(value, tuple):
        for v in value:
            check_value(key, f, v, cli=cli)
        return
    if m["choices"] is not None:
        if value not in m["choices"]:
            raise InputError(f"{key} = {value!r} is not allowed; choose one of: {', '.join(m['choices'])}")
        return
    if isinstance(value, (str, bool, Path)):
        return
    if isinstance(value, float) and not math.isfinite(value):
        raise InputError(f"{key} = {value} is not a finite number; allowed: {allowed(f, cli=cli)}")
    low, high = m["low"], m["high"]
    lo_tol = 0.0 if low is None else _BOUND_RTOL * abs(low)
    hi_tol = 0.0 if high is None else _BOUND_RTOL * abs(high)
    bad_low = low is not None and (value <= low + lo_tol if m["low_open"] else value < low - lo_tol)
    bad_high = high is not None and (value >= high - hi_tol if m["high_open"] else value > high + hi_tol)
    if bad_low or bad_high:
        raise InputError(f"{key} = {shown(f, value, cli=cli)} is out of range; allowed: {allowed(f, cli=cli)}")


def _shown_unit(f: dataclasses.Field) -> str:
    """A field's unit in a message ("" for the dimensionless "1")."""
    return "" if f.metadata["unit"] == "1" else f.metadata["unit"]


def allowed(f: dataclasses.Field, *, cli: bool = False, none: bool = True) -> str:
    """What a field allows, in words: ``number > 0 and <= 1 m``, ``one of a, b``."""
    m = f.metadata
    if m["choices"] is not None:
        return "one of " + ", ".join(m["choices"]) + (", or none" if m.get("optional") else "")
    if kind_of(f) in ("str", "Path", "bool"):
        what = {"str": "text", "Path": "a file name", "bool": "true or false"}[kind_of(f)]
        return what + (", or none" if m.get("optional") else "")
    e = edge_of(f, cli)
    conv = e.from_si if e else (lambda v: v)
    unit = e.unit if e else _shown_unit(f)
    lo = "" if m["low"] is None else f"{'>' if m['low_open'] else '>='} {conv(m['low']):.6g}"
    hi = "" if m["high"] is None else f"{'<' if m['high_open'] else '<='} {conv(m['high']):.6g}"
    rng = " and ".join(s for s in (lo, hi) if s)
    kind = element_kind(f) if kind_of(f).startswith("tuple") else kind_of(f)
    number = "whole number" if kind == "int" else "number"
    text = f"{number} {rng} {unit}".strip() if rng else f"any finite {number}" + (f" ({unit})" if unit else "")
    return text + (", or none" if m.get("optional") and none else "")
