"""Entry point of the ``rhex`` command line.

Every command is a registered experiment (:mod:`rhex.experiments.contract`), made a command by
:mod:`rhex.cli.driver`. Bad input raises
:class:`rhex.errors.InputError`, and a command line argparse cannot parse
raises its error; either is printed as one line and the command exits with
status 2, having written nothing. Ctrl-C prints one line ``rhex: interrupted ...``
and exits with status 130 (a command that runs one simulation first writes its
partial log, marked incomplete).
"""

from __future__ import annotations

import argparse
import sys

from rhex import __version__
from rhex.cli import driver
from rhex.cli.output import OutputFolder
from rhex.errors import ExperimentFailed, InputError, SimulationDiverged

class _UsageError(Exception):
    """A command line argparse cannot parse (an unknown option, a non-number, a choice not offered)."""


class _Parser(argparse.ArgumentParser):
    """argparse, with its errors raised (main prints them as one line) instead of a usage block and exit."""

    def error(self, message: str):
        raise _UsageError(f"{message}; see '{self.prog} --help'")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="rhex",
        description="Simulate, control and estimate the RHex hexapod (thesis: Towards pronking with a hexapod robot).",
    )
    parser.add_argument("--version", action="version", version=f"rhex {__version__}")
    driver.add_commands(parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    try:
        parser = build_parser()
        args, stray = parser.parse_known_args(argv)
        if stray:                                   # the command's own help says what it takes
            raise _UsageError(f"unrecognized arguments: {' '.join(stray)}; see "
                              f"'{getattr(args, 'command_prog', parser.prog)} --help'")
        args.command_line = ["rhex", *(sys.argv[1:] if argv is None else argv)]   # what run.json records
        return int(args.func(args) or 0)
    except (InputError, _UsageError) as exc:
        print(f"rhex: error: {exc}", file=sys.stderr)
        return 2
    except (SimulationDiverged, ExperimentFailed) as exc:
        print(f"rhex: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # output piped into e.g. `head`
        sys.stderr.close()
        return 0
    except OSError as exc:  # e.g. a file the checks found writable that could not be written after all
        if exc.filename is None:
            raise
        print(f"rhex: error: {exc.filename}: {exc.strerror}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:  # Ctrl-C; the notes say what was kept
        what = str(exc) if str(exc).startswith("interrupted") else " ".join(["interrupted", str(exc)]).strip()
        why = "; ".join([what, *getattr(exc, "__notes__", [])])
        print(f"rhex: {why}", file=sys.stderr)
        return 130
    finally:
        OutputFolder.stop_recording()


if __name__ == "__main__":
    raise SystemExit(main())
