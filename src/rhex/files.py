"""Atomic file writes: every file rhex writes goes through here.

A file is written under a temporary name in its own folder (``.NAME.XXXXXXXX.tmp``), flushed to disk and then
moved onto its final name with :func:`os.replace`, so an interrupted or failed write (an exception, Ctrl-C) never
leaves a partial file under the final name, and removes its temporary file. Whoever keeps track of what a run
wrote (:class:`rhex.cli.output.OutputFolder`) can :func:`watch_writes` to be told of each file just before it
takes its final name.
"""

from __future__ import annotations

import os
import secrets
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

__all__ = ["atomic_open", "write_text", "watch_writes"]

_watchers: list[Callable[[Path], None]] = []


def watch_writes(callback: Callable[[Path], None]) -> Callable[[], None]:
    """Call ``callback(path)`` for every file written from now on, just before it takes its final name;
    returns the function that stops it."""
    _watchers.append(callback)

    def stop() -> None:
        if callback in _watchers:
            _watchers.remove(callback)

    return stop


@contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "w", **kwargs: Any) -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path`` for writing (``mode`` "w" or "wb"; ``kwargs`` as :func:`open`'s);
    when the block ends normally it replaces ``path``, else it is removed and the error goes on."""
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_open writes a whole file: mode 'w' or 'wb', not {mode!r}")
    path = Path(path)
    tmp, fd = _create_temporary(path)
    try:
        try:
            handle = open(fd, mode, **kwargs)
        except BaseException:
            os.close(fd)
            raise
        with handle as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        for watcher in list(_watchers):
            watcher(path)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_open(path, "w", encoding="utf-8") as f:
        f.write(text)


def _create_temporary(path: Path) -> tuple[Path, int]:
    """A new, hidden file beside ``path`` (mode 0666 less the umask, as a plain write would make it)."""
    while True:
        tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
        try:
            return tmp, os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        except OSError as exc:                   # name the file asked for, not the temporary one
            raise OSError(exc.errno, f"cannot write it ({exc.strerror})", str(path)) from None
