"""One command-line driver for every registered experiment (:mod:`rhex.experiments.contract`).

A command's options come from its settings' fields: ``--name-with-dashes`` (or the field's ``flag``),
the value in the field's edge unit (degrees, cm; SI otherwise), its range and source in the help, and
one ``--GROUP KEY=VALUE`` option per nested group (e.g. ``--gait front.touchdown_angle=20``). The driver
adds the options every command shares (``--params``/``--set``/``--terrain``/``--legs`` for a robot, ``--seed``,
``--workers`` for a batched experiment, ``--out``, ``--video`` for one that runs one simulation, ``--settings``,
``--json``), checks all input before anything runs, prepares the output folder, shows progress, writes the
result's files and figures, prints its table or JSON, and returns the exit status
(:data:`rhex.experiments.contract.EXIT_CODES`). A field whose ``flag`` has no dashes is the command's positional
argument (``rhex video RUN_DIR``). A file a command writes into a folder rhex wrote joins that folder's manifest.

The list of commands comes from the registry's table (:data:`rhex.experiments.contract.MODULES`): only the
command given is imported and has its parser built, so ``rhex --help`` starts fast.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import os
import shlex
import sys
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

from rhex import files
from rhex.cli.output import OutputFolder, check_output_file, output_path
from rhex.errors import InputError, RunInterrupted
from rhex.experiments import contract
from rhex.experiments.contract import EXIT_CODES, Experiment
from rhex.jsonable import dumps_json
from rhex.model.terrain import parse_terrain
from rhex.params import LEG_SETS, load_params
from rhex.settings import EDGES, Namer, Settings, allowed, element_kind, kind_of, option, parse_text

if sys.platform.startswith("linux"):
    # MuJoCo reads MUJOCO_GL once, when first imported (by the command's module, after this): its offscreen
    # renderer (rhex video, --video) needs EGL where there is no display.
    os.environ.setdefault("MUJOCO_GL", "egl")


class Commands(argparse._SubParsersAction):
    """argparse's sub-commands, each one's parser made on first use (when the command line names it, or the
    parser is looked up in ``choices``), so that listing the commands with their help lines imports nothing."""

    class _Parsers(Mapping):
        """Command name -> parser, made on first access by the function given for it."""

        def __init__(self) -> None:
            self.makers: dict[str, Callable[[], argparse.ArgumentParser]] = {}
            self._made: dict[str, argparse.ArgumentParser] = {}

        def __getitem__(self, name: str) -> argparse.ArgumentParser:
            if name not in self._made:
                self._made[name] = self.makers[name]()
            return self._made[name]

        def __contains__(self, name: object) -> bool:
            return name in self.makers

        def __iter__(self) -> Iterator[str]:
            return iter(self.makers)

        def __len__(self) -> int:
            return len(self.makers)

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._name_parser_map = self.choices = self._Parsers()

    def add_lazy(self, name: str, help: str, make: Callable[..., argparse.ArgumentParser]) -> None:
        """Command ``name``, listed with ``help``; ``make(new_parser)`` returns its parser, made by
        ``new_parser(**ArgumentParser options)`` (which sets its class and ``prog``)."""
        self._choices_actions.append(self._ChoicesPseudoAction(name, (), help))
        new_parser = functools.partial(self._parser_class, prog=f"{self._prog_prefix} {name}")
        self._name_parser_map.makers[name] = lambda: make(new_parser)


def add_commands(parser: argparse.ArgumentParser) -> None:
    """The COMMAND argument: a command per registered experiment, a two-word name a command of a group
    (``drive pwm``); a command's module is imported, and its parser built, only when it is used."""
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True, action=Commands)
    groups: dict[str, list[str]] = {}
    for name in contract.names():
        group, _, sub = name.partition(" ")
        if not sub:
            commands.add_lazy(name, contract.help_line(name), functools.partial(_command_parser, name))
        elif group in groups:
            groups[group].append(name)
        else:                        # the group's list grows as the loop meets its other commands
            groups[group] = [name]
            commands.add_lazy(group, contract.GROUPS.get(group, ""), functools.partial(_group_parser, group, groups[group]))


def _group_parser(group: str, names: list[str], new_parser: Callable[..., argparse.ArgumentParser]
                  ) -> argparse.ArgumentParser:
    """The parser of a group of commands (``rhex drive``): its COMMAND argument, one per two-word name."""
    about = contract.GROUPS.get(group, "")
    parser = new_parser(description=about or None)
    commands = parser.add_subparsers(dest=f"{group}_command", metavar="COMMAND", required=True, action=Commands)
    for name in names:
        commands.add_lazy(name.partition(" ")[2], contract.help_line(name), functools.partial(_command_parser, name))
    return parser


def _command_parser(name: str, new_parser: Callable[..., argparse.ArgumentParser]) -> argparse.ArgumentParser:
    """The parser of one experiment's command: its settings' options and the shared ones."""
    experiment = contract.load(name)
    laid_out = "\n" in experiment.description or bool(experiment.epilog)      # keep its line breaks
    parser = new_parser(description=experiment.description, epilog=experiment.epilog or None,
                        formatter_class=argparse.RawDescriptionHelpFormatter if laid_out else argparse.HelpFormatter)
    defaults = experiment.settings()
    shared = {"json", "settings_file", "command_line", "func", "command_prog"} | {dest for dest, used in (
        ("params", experiment.robot), ("sets", experiment.robot), ("terrain", experiment.robot),
        ("legs", experiment.legs is not None),
        ("seed", experiment.seed), ("workers", experiment.batched), ("out", bool(experiment.out)),
        ("video", experiment.partial_log)) if used}
    for f in dataclasses.fields(defaults):
        if f.metadata.get("cli", True):
            if _dest(f) in shared:
                raise ValueError(f"experiment {experiment.name}: setting {f.name} would shadow a shared option")
            _add_field(parser, f, getattr(defaults, f.name))
    if experiment.robot:
        parser.add_argument("--params", type=Path, metavar="FILE", help="TOML file of parameter overrides ([leg] stiffness = 2000)")
        parser.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                            help="override one parameter, e.g. --set leg.stiffness=2000 (repeatable; see 'rhex params show')")
        parser.add_argument("--terrain", metavar="TERRAIN",
                            help="the ground ahead: flat, slope:DEG, step:HEIGHT_CM@X_M or rough:RMS_CM[:SEED] "
                                 "(default flat: the thesis's floors); the same as --set ground.terrain=TERRAIN")
        if experiment.legs is not None:
            parser.add_argument("--legs", choices=list(LEG_SETS), default=experiment.legs,
                                help=f"leg set: four-bar (RHex's pronking legs, ch. 6) or radial (Table 9 as read) "
                                     f"(default {experiment.legs}); --params and --set apply on top")
    if experiment.seed:
        parser.add_argument("--seed", type=_seed, default=0,
                            help="random seed for sensor noise and trial variations (default 0)")
    if experiment.batched:
        parser.add_argument("--workers", type=_workers, metavar="N",
                            help=f"threads that run the simulations' batches (default: the CPUs this process may use, "
                                 f"here {usable_cpus()}); the results do not depend on it")
    if experiment.out:
        parser.add_argument("--out", type=output_path, default=Path(experiment.out), metavar="DIR",
                            help=f"output folder for logs, tables and figures (default {experiment.out}); a new or empty "
                                 f"folder, or one rhex wrote, whose earlier files are replaced")
    if experiment.partial_log:
        parser.add_argument("--video", action="store_true",
                            help="also render the run's log as video.mp4 beside it (what 'rhex video' draws)")
    parser.add_argument("--settings", dest="settings_file", type=Path, metavar="FILE",
                        help="TOML file of this command's settings, SI units (the names and values its JSON file records "
                             "under run.settings); options given on the command line apply on top")
    parser.add_argument("--json", action="store_true", help="print the result as JSON instead of a table")
    parser.set_defaults(func=lambda args: run_command(experiment, args), command_prog=parser.prog)
    return parser


def usable_cpus() -> int:
    """The CPUs this process may run on: ``--workers``'s default."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def _seed(text: str) -> int:
    """argparse ``type`` of ``--seed``: a whole number, 0 or more."""
    try:
        seed = int(text)
    except ValueError:
        seed = -1
    if seed < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not a seed; allowed: a whole number, 0 or more")
    return seed


def _workers(text: str) -> int:
    """argparse ``type`` of ``--workers``: a whole number, 1 or more."""
    try:
        workers = int(text)
    except ValueError:
        workers = 0
    if workers < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number of threads, 1 or more")
    return workers


def _add_field(parser: argparse.ArgumentParser, f: dataclasses.Field, default: Any) -> None:
    m, flag = f.metadata, option(f)
    edge = EDGES.get(m.get("edge") or "")
    unit = edge.unit if edge else m["unit"]
    if isinstance(default, Settings):
        keys = ", ".join(row["key"] for row in type(default).describe())
        parser.add_argument(flag, dest=_dest(f), action="append", default=[], metavar=m.get("metavar") or "KEY=VALUE",
                            help=f"{m['doc']}: set one value, KEY one of {keys} (repeatable)")
        return
    kind = kind_of(f)
    if not flag.startswith("-"):         # a flag without dashes: the command's positional argument (rhex video RUN_DIR)
        parser.add_argument(flag, type=_parser_type(f, kind), metavar=m.get("metavar"), help=m["doc"])
        return
    if kind == "bool":
        parser.add_argument(flag, dest=_dest(f), action="store_true", help=m["doc"])
        return
    element = element_kind(f) if kind.startswith("tuple") else kind
    shown = _to_cli(f, default)
    unit_text = f" {unit}" if unit and unit != "1" and m["choices"] is None else ""   # "1": dimensionless
    if default is None:
        help_text = m["doc"] + (f" ({unit.strip()})" if unit_text else "")
    else:
        text = " ".join(map(_g, shown)) if isinstance(shown, list) else _g(shown)
        help_text = f"{m['doc']} (default {text}{unit_text})"
    if m.get("sep"):
        help_text += f"; {m['sep']!r}-separated"
    if m.get("repeat"):
        help_text += "; repeat the option for more than one"
    parser.add_argument(flag, dest=_dest(f), default=_Default.mark(shown), nargs=m.get("nargs"),
                        choices=None if m.get("sep") else m["choices"],
                        action="append" if m.get("repeat") else "store",
                        type=None if m.get("sep") else _parser_type(f, element),
                        metavar=m.get("metavar") or (None if m["choices"] else _metavar(element, unit)),
                        required=m.get("required", False), help=help_text)


class _Default:
    """An option's default, marked so that a value given on the command line, even one equal to the
    default, is told apart from it (and applies over ``--settings FILE``); argparse keeps a non-string
    default, and a string one through ``type=None``, as the object given."""

    class Float(float):
        pass

    class Int(int):
        pass

    class Str(str):
        pass

    class List(list):
        def __copy__(self) -> list:        # argparse's "append" copies the default first: a given value is not it
            return list(self)

    @classmethod
    def mark(cls, value: Any) -> Any:
        for kind, marked in ((bool, None), (int, cls.Int), (float, cls.Float), (str, cls.Str), (list, cls.List)):
            if isinstance(value, kind):
                return value if marked is None else marked(value)
        return value

    @classmethod
    def given(cls, value: Any, default: Any) -> bool:
        if isinstance(value, (cls.Float, cls.Int, cls.Str, cls.List)):
            return False
        return value != default if isinstance(value, bool) or value is None else True


def _dest(f: dataclasses.Field) -> str:
    return f.metadata.get("dest") or f.name


def _to_cli(f: dataclasses.Field, value: Any) -> Any:
    """An SI value as the command line shows it: in the edge unit, a tuple as a list or a separated string."""
    if value is None:
        return None
    edge = EDGES.get(f.metadata.get("edge") or "")
    if isinstance(value, tuple):
        shown = [_edge_default(edge, v) if edge else v for v in value]
        sep = f.metadata.get("sep")
        return sep.join(map(_g, shown)) if sep else shown
    return _edge_default(edge, value) if edge and not isinstance(value, (str, Path)) else value


def _from_cli(f: dataclasses.Field, given: Any) -> Any:
    """What the command line gave, in SI: edge units converted, a separated string split and parsed."""
    if given is None:
        return None
    edge = EDGES.get(f.metadata.get("edge") or "")
    if kind_of(f).startswith("tuple"):
        if f.metadata.get("repeat") and f.metadata.get("nargs"):     # each repetition's words: one text value
            return tuple(shlex.join(words) for words in given)
        if f.metadata.get("sep"):
            items = [t.strip() for t in given.split(f.metadata["sep"])]
            if not all(items):
                raise InputError(f"{option(f)} {given!r}: give {f.metadata['sep']!r}-separated values, none empty")
            return tuple(parse_text(option(f), f, t, kind=element_kind(f), none=False) for t in items)
        return tuple(edge.to_si(v) if edge else v for v in given)
    return edge.to_si(given) if edge else given


def _edge_default(edge, value: float) -> float:
    """A default in edge units for the help and argparse: rounded (0.5 deg, not 0.49999999999999994) where
    the rounded value converts back to the same SI value, else exact."""
    rounded = float(f"{edge.from_si(value):.12g}")
    return rounded if edge.to_si(rounded) == value else edge.from_si(value)


def _g(value: Any) -> str:
    return format(value, "g") if isinstance(value, float) else str(value)


_METAVARS = {"s": "S", "m": "M", "cm": "CM", "deg": "DEG", "deg/s": "DEG/S", "Hz": "HZ", "V": "V"}


def _metavar(kind: str, unit: str) -> str:
    """The placeholder of an option's value in the help: FILE, its unit (S, DEG, ...), INT or X."""
    if kind == "Path":
        return "FILE"
    return _METAVARS.get(unit, "INT" if kind == "int" else "X")


def _parser_type(f: dataclasses.Field, kind: str):
    optional = f.metadata.get("optional")
    if kind == "Path":
        path = output_path if f.metadata.get("output") else Path
        return (lambda text: None if text.strip().lower() == "none" else path(text)) if optional else path
    if kind == "str":
        return None                        # argparse keeps the text (and a marked default) as it is

    def number(text: str) -> float | int | None:
        if optional and text.strip().lower() == "none":
            return None
        try:
            return int(text) if kind == "int" else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a {'whole number' if kind == 'int' else 'number'} "
                                             f"({allowed(f, cli=True)})") from None
    number.__name__ = kind
    return number


def settings_from_args(experiment: Experiment, args: argparse.Namespace) -> Settings:
    """The settings: the defaults, then ``--settings FILE``, then the options given on the command line."""
    defaults = experiment.settings()
    base = defaults if args.settings_file is None else experiment.settings.from_toml(args.settings_file)
    changes: dict[str, Any] = {}
    for f in dataclasses.fields(defaults):
        if not f.metadata.get("cli", True):
            continue
        given, default = getattr(args, _dest(f)), getattr(defaults, f.name)
        if isinstance(default, Settings):
            for item in given:
                key, sep, text = item.partition("=")
                changes.update(_group_change(f, default, key.strip(), sep, text.strip()))
            continue
        if _Default.given(given, _to_cli(f, default)):     # given on the command line: to SI
            changes[f.name] = _from_cli(f, given)
    return base.with_changes(changes, cli=True) if changes else _validated(base)


def _validated(settings: Settings) -> Settings:
    settings.validate(cli=True)
    return settings


def _group_change(f: dataclasses.Field, group: Settings, key: str, sep: str, text: str) -> dict[str, Any]:
    """One ``--GROUP KEY=VALUE``: the dotted key inside the group and its value in SI."""
    flag = option(f)
    keys = {row["key"] for row in type(group).describe()}
    if not sep or key not in keys:
        raise InputError(f"{flag} {key}{sep}{text}: expected KEY=VALUE with KEY one of {', '.join(sorted(keys))}")
    owner: Any = group
    *path, leaf = key.split(".")
    for part in path:
        owner = getattr(owner, part)
    sub = next(x for x in dataclasses.fields(owner) if x.name == leaf)
    return {f"{f.name}.{key}": parse_text(f"{flag} {key}", sub, text)}


def run_command(experiment: Experiment, args: argparse.Namespace) -> int:
    """Check every input, run, write, print; the exit status."""
    legs = args.legs if experiment.legs is not None else "radial"
    sets = getattr(args, "sets", [])
    if getattr(args, "terrain", None) is not None:
        parse_terrain(args.terrain, "--terrain")                 # its message names the option given
        sets = [*sets, f"ground.terrain={args.terrain}"]
    params = load_params(args.params, sets, legs) if experiment.robot else None
    settings = settings_from_args(experiment, args)
    seed = getattr(args, "seed", 0)
    if params is not None:
        settings.check_robot(params, Namer(type(settings), cli=True))
    out = OutputFolder(args.out) if experiment.out else None
    for f in dataclasses.fields(settings):
        value = getattr(settings, f.name)
        if f.metadata.get("output") and value is not None:
            check_output_file(option(f), value)
    if out is not None:
        out.start()
    record = {"command": [str(a) for a in getattr(args, "command_line", sys.argv)], "experiment": experiment.name,
              "settings": settings.to_dict(), **({"legs": legs} if experiment.legs is not None else {})}
    batch = {"workers": args.workers or usable_cpus()} if experiment.batched else {}
    written: list[Path] = []                 # every file this run writes, removed again if it fails
    stop_watching = files.watch_writes(written.append)
    try:
        with _Progress(experiment) as progress:
            try:
                result = experiment.run(params, settings, seed=seed, progress=progress, **batch)
            except RunInterrupted as exc:
                if out is not None and experiment.partial_log:
                    from rhex.simulation.provenance import run_record
                    from rhex.simulation.record import write_run

                    write_run(out.path, exc.log, run_record(params, seed=seed, **record), summary=None)
                    exc.add_note(f"the partial log in {out.path} is marked incomplete")
                raise
        if out is not None:
            from rhex.simulation.provenance import run_record     # here: only commands that write need it

            result.provenance = run_record(params, seed=seed, **record) if params is not None else None
            result.write(out.path)
            result.figures(out.path)
            video = _video(out.path) if getattr(args, "video", False) else None
        else:
            _join_manifests([*result.write(None), *result.figures(None)])
            video = None
    except Exception:
        for path in written:
            path.unlink(missing_ok=True)
        if out is not None:
            out.discard()
        raise
    finally:
        stop_watching()
    print(dumps_json(result.to_json() if video is None else {**result.to_json(), "video": video.to_json()})
          if args.json else result.report())
    if video is not None and not args.json:
        print(video.report())
    status, why = result.status()
    if status:
        print(f"rhex: {why}", file=sys.stderr)
    assert status in EXIT_CODES, status
    return status


def _video(folder: Path):
    """``--video``: the run's video beside its log (:func:`rhex.viewing.video.write_video`), with its progress bar."""
    from rhex.viewing.video import write_video

    with _Progress(contract.load("video")) as progress:
        return write_video(folder, progress=progress)


def _join_manifests(paths: list[Path]) -> None:
    """A file written into a folder rhex wrote (one with a manifest, e.g. ``rhex video``'s video.mp4 in a run's
    folder) joins that folder's manifest, so that the next run into the folder removes it with the rest."""
    for path in paths:
        manifest = Path(path).parent / OutputFolder.MANIFEST
        try:
            listed = json.loads(manifest.read_text(encoding="utf-8"))
            names = listed["files"]
        except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError):
            continue
        if isinstance(names, list) and Path(path).name not in names:
            files.write_text(manifest, json.dumps({**listed, "files": [*names, Path(path).name]}, indent=2) + "\n")


class _Progress:
    """A progress bar on stderr, shown only on a terminal (stdout stays clean for --json); made on first use."""

    def __init__(self, experiment: Experiment):
        self.unit, self.desc, self.bar = experiment.progress, experiment.name, None

    def __enter__(self) -> "_Progress":
        return self

    def __call__(self, done: float, total: float) -> None:
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=self.desc, unit=self.unit, file=sys.stderr, disable=None, leave=False,
                            bar_format="{l_bar}{bar}| {n:.4g}/{total:.4g} {unit} [{elapsed}<{remaining}]")
        self.bar.update(done - self.bar.n)

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.close()

