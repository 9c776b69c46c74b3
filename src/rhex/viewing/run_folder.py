"""A run's folder as ``rhex simulate``, ``pronk`` and ``walk`` write it: ``run.json`` (what ran: the robot's
parameters, the model, the experiment and its settings, the log file's name) and the log it names
(:func:`rhex.simulation.log_file.read_log_table`), read back for viewing."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rhex.errors import InputError
from rhex.model.kinds import ModelKind, model_kind
from rhex.params import RobotParams
from rhex.simulation.log_file import read_log_table

RUN_FILE = "run.json"


@dataclass
class RunFolder:
    """A run's record (``run.json``) and its log's columns (SI, named with their unit)."""

    path: Path
    record: dict[str, Any]
    log_file: Path
    columns: dict[str, np.ndarray]

    @property
    def experiment(self) -> str:
        return str(self.record.get("experiment") or "run")

    @property
    def kind(self) -> ModelKind:
        return model_kind(self.record["model"])

    @property
    def params(self) -> RobotParams:
        return RobotParams.from_dict(self.record["params"])

    @property
    def time(self) -> np.ndarray:
        return self.columns["time_s"]

    @property
    def duration(self) -> float:
        """The simulated time, s (the log file may keep only every K-th row: its last row is earlier)."""
        return float(self.record.get("simulated_time_s") or self.time[-1])

    def contact(self) -> np.ndarray:
        """(rows, model legs) bool: each toe on the ground (the log's true contact)."""
        return np.column_stack([self.columns[f"{leg}_contact"] > 0 for leg in self.kind.leg_names])


def is_run_folder(path: Path) -> bool:
    return (Path(path) / RUN_FILE).is_file()


def read_run(path: Path) -> RunFolder:
    """The run in folder ``path`` (RUN_DIR), or InputError saying why it is not one."""
    path = Path(path)
    if not path.exists():
        raise InputError(f"RUN_DIR {path} does not exist; give a run's folder (rhex simulate, pronk or walk --out)")
    if not path.is_dir():
        raise InputError(f"RUN_DIR {path} is a file; give a run's folder (rhex simulate, pronk or walk --out)")
    if not is_run_folder(path):
        raise InputError(f"RUN_DIR {path} has no {RUN_FILE}: not a run's folder (rhex simulate, pronk and walk write "
                         f"{RUN_FILE} and the log beside it)")
    try:
        record = json.loads((path / RUN_FILE).read_text(encoding="utf-8"))
        log_name, kind = record["log"]["file"], record["model"]
        RobotParams.from_dict(record["params"])
        model_kind(kind)
    except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError) as exc:
        raise InputError(f"RUN_DIR {path}: its {RUN_FILE} cannot be read as a run's record ({exc})") from None
    log_file = path / Path(log_name).name
    if not log_file.is_file():
        raise InputError(f"RUN_DIR {path}: {RUN_FILE} names the log {log_file.name}, which is not there")
    try:
        columns = read_log_table(log_file)
    except InputError:
        raise
    except Exception as exc:     # pyarrow's and numpy's parse errors have no common base
        raise InputError(f"RUN_DIR {path}: the log {log_file.name} cannot be read ({exc})") from None
    if "time_s" not in columns or len(columns["time_s"]) == 0:
        raise InputError(f"RUN_DIR {path}: the log {log_file.name} has no rows")
    return RunFolder(path, record, log_file, columns)
