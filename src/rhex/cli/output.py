"""The output folder a run writes into (:class:`OutputFolder`) and the output options' argparse type."""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path, PurePosixPath

from rhex import __version__, files
from rhex.errors import InputError

__all__ = ["OutputFolder", "output_path", "check_output_file"]


def output_path(text: str) -> Path:
    """argparse ``type`` of an output option (``--out``, ``--csv``): a path, not the empty string (which
    would mean the current folder)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("is empty; give a folder or file name")
    return Path(text)


def check_output_file(option: str, path: Path) -> None:
    """An output file may exist (it is replaced) but must not be a folder, and its folder must be writable
    (or creatable)."""
    if path.is_dir():
        raise InputError(f"{option} {path} is a folder; give a file name")
    _check_creatable(option, path.parent, path)


def _check_creatable(option: str, folder: Path, given: Path) -> None:
    """``folder`` exists and can be written, or its nearest existing ancestor is a folder that can be."""
    try:
        folder = folder.resolve()
        while not folder.exists():
            folder = folder.parent
    except OSError as exc:               # e.g. a name too long
        raise InputError(f"{option} {given}: {exc.strerror}") from None
    if not folder.is_dir() or not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"{option} {given}: cannot write under {folder}")


class OutputFolder:
    """The folder a run writes into (``--out DIR``), which afterwards holds only that run's files.

    rhex never deletes a file it did not write: a folder rhex wrote carries a manifest (:attr:`MANIFEST`)
    listing the files of the run that wrote it. Making the object checks the folder, before anything runs, and
    refuses (:class:`rhex.errors.InputError`) a file, a folder that cannot be written, and a non-empty folder
    without a manifest; :meth:`start`, once every input check has passed, removes the files the manifest lists
    (and the manifest) and records, from then on, every file written under the folder through
    :mod:`rhex.files`, updating the manifest as each is written (so an interrupted run's folder can be reused
    too). Used as a context manager it starts on entry and stops recording on exit.
    """

    MANIFEST = ".rhex-outputs.json"
    _recording: OutputFolder | None = None

    def __init__(self, path: Path, option: str = "--out"):
        self.path = Path(path)
        self.option = option
        self.written: list[str] = []
        self._stop_watching = None
        self._check()

    def __truediv__(self, name: str) -> Path:
        return self.path / name

    def __enter__(self) -> OutputFolder:
        return self.start()

    def __exit__(self, *exc_info: object) -> None:
        self.stop()

    def start(self) -> OutputFolder:
        """Clear the earlier run's files, make the folder and record what this run writes into it."""
        earlier = self._check()
        for name in earlier:
            self._remove(self.path / name, name)
        self._remove(self.path / self.MANIFEST, self.MANIFEST)
        self._made = [p for p in (self.path, *self.path.parents) if not p.exists()]     # the folders this run makes
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"{self.option} {self.path}: cannot make the folder ({exc.strerror})") from None
        if OutputFolder._recording is not None:
            OutputFolder._recording.stop()
        self._root = self.path.resolve()
        self.written = []
        self._stop_watching = files.watch_writes(self._wrote)
        OutputFolder._recording = self
        return self

    def stop(self) -> None:
        """Stop recording (the manifest already lists every file written)."""
        if self._stop_watching is not None:
            self._stop_watching()
            self._stop_watching = None
        if OutputFolder._recording is self:
            OutputFolder._recording = None

    def discard(self) -> None:
        """Remove what this run wrote, its manifest and the folders it made, left empty: a run that failed
        leaves nothing half-written."""
        self.stop()
        for name in [*self.written, self.MANIFEST]:
            (self.path / name).unlink(missing_ok=True)
        for folder in getattr(self, "_made", []):
            try:
                folder.rmdir()
            except OSError:                  # not empty: something else wrote there meanwhile
                break

    @classmethod
    def stop_recording(cls) -> None:
        """Stop whichever folder is recording (the command line calls this when a command ends)."""
        if cls._recording is not None:
            cls._recording.stop()

    def _refuse(self, why: str) -> InputError:
        return InputError(f"{self.option} {self.path} {why}; allowed: a new or empty folder, or one rhex wrote "
                          f"(it has {self.MANIFEST})")

    def _check(self) -> list[str]:
        """Refuse a folder this run may not write into; return the files the earlier run there wrote."""
        path = self.path
        try:
            exists = path.exists()
        except OSError as exc:               # e.g. a name too long
            raise InputError(f"{self.option} {path}: {exc.strerror}") from None
        if not exists:
            if path.is_symlink():
                raise InputError(f"{self.option} {path} is a broken link; give a folder")
            _check_creatable(self.option, path, path)
            return []
        if not path.is_dir():
            raise InputError(f"{self.option} {path} is a file; give a folder")
        if not os.access(path, os.W_OK | os.X_OK):
            raise InputError(f"{self.option} {path}: the folder cannot be written; give a folder you can write")
        try:
            entries = os.listdir(path)
        except OSError as exc:
            raise InputError(f"{self.option} {path}: the folder cannot be read ({exc.strerror})") from None
        if not entries:
            return []
        if self.MANIFEST not in entries:
            raise self._refuse("holds files rhex did not write")
        try:
            names = json.loads((path / self.MANIFEST).read_text(encoding="utf-8"))["files"]
        except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError):
            raise self._refuse(f"has a {self.MANIFEST} that cannot be read") from None
        if not (isinstance(names, list) and all(isinstance(n, str) and self._safe(n) for n in names)):
            raise self._refuse(f"has a {self.MANIFEST} that lists files outside it")
        return names

    def _safe(self, name: str) -> bool:
        """A manifest entry names a file inside the folder: relative, no ``..``, not the manifest itself."""
        parts = PurePosixPath(name).parts
        return (bool(parts) and not PurePosixPath(name).is_absolute() and ".." not in parts and "\\" not in name
                and name != self.MANIFEST)

    def _remove(self, file: Path, name: str) -> None:
        """Remove one of the earlier run's files (only ever inside the folder, e.g. not through a link)."""
        try:
            if not file.parent.resolve().is_relative_to(self.path.resolve()):
                return
            if file.is_symlink() or file.is_file():
                file.unlink()
        except FileNotFoundError:
            pass
        except OSError as exc:
            raise InputError(f"{self.option} {self.path}: cannot remove the earlier run's {name} "
                             f"({exc.strerror})") from None

    def _wrote(self, file: Path) -> None:
        """A file is about to take its final name: if it is in this folder, add it to the manifest."""
        try:
            name = (file.parent.resolve() / file.name).relative_to(self._root).as_posix()
        except ValueError:
            return
        if name == self.MANIFEST or name in self.written:
            return
        self.written.append(name)
        manifest = {"written_by": f"rhex {__version__}",
                    "note": "rhex removes these files when a run writes into this folder again",
                    "files": self.written}
        files.write_text(self._root / self.MANIFEST, json.dumps(manifest, indent=2) + "\n")
