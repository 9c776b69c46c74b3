"""A run log on disk: :meth:`rhex.simulation.log.RunLog.columns` written as Parquet or CSV, and read back.

* Parquet (the default): every column at its own type, floats as float64 to the bit (BYTE_STREAM_SPLIT
  encoding, no dictionary), states and contacts as integers (dictionary encoded), zstd compressed.
* CSV: a header of the column names, then one row per logged row, every value to 9 significant digits.

``log_every=K`` keeps rows 0, K, 2K, ... in the file only; analyses and summaries use every row of the log.
Each file is written atomically (:mod:`rhex.files`): a failed write leaves no file. pyarrow is imported
only when a Parquet file is written or read.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rhex import files
from rhex.errors import InputError
from rhex.settings import setting

if TYPE_CHECKING:
    from rhex.simulation.log import RunLog

FORMATS = ("parquet", "csv")   # a log file's format; its file name ends in "." + the format
ZSTD_LEVEL = 9                 # chosen: 3 % smaller than Arrow's default level 1, in 0.3 s for a 60 s pronk


def format_setting() -> Any:
    """The ``format`` field of an experiment's settings: the file format of its logs."""
    return setting("parquet", "", "file format of the log: parquet (compact, every value exact) or csv "
                                  "(text, 9 significant digits)", choices=FORMATS)


def log_every_setting() -> Any:
    """The ``log_every`` field of an experiment's settings: the rows its log files keep."""
    return setting(10, "", "keep every K-th row of the 1 kHz log in its file (10: a row per 10 ms, so a 60 s "
                           "pronk's file stays under 5 MB; 1: every row, the full record at §3.6's 1000 samples/s); "
                           "the summary uses every row; at most 1000, a row a second", low=1, low_open=False, high=1000,
                   metavar="K")


def file_name(stem: str, format: str) -> str:
    """The name of a log file in ``format``: ``stem.parquet`` or ``stem.csv``."""
    if format not in FORMATS:
        raise ValueError(f"log format {format!r}; known: {', '.join(FORMATS)}")
    return f"{stem}.{format}"


def write_log(path: Path, log: RunLog, *, log_every: int = 1) -> None:
    """Write ``log.columns()``, rows 0, K, 2K, ... (K = ``log_every``), in the format ``path``'s suffix names."""
    if log_every < 1:
        raise ValueError(f"log_every must be 1 or more, got {log_every!r}")
    writer = {"parquet": _write_parquet, "csv": _write_csv}[_format(path)]
    writer(Path(path), {name: column[::log_every] for name, column in log.columns().items()})


def read_log_table(path: Path) -> dict[str, np.ndarray]:
    """A log file's columns by name, in file order (the format by ``path``'s suffix). Parquet gives each column
    as written (float64, int64); CSV, being text, gives float64 columns to its 9 significant digits."""
    return {"parquet": _read_parquet, "csv": _read_csv}[_format(path)](Path(path))


def _format(path: Path) -> str:
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix not in FORMATS:
        raise InputError(f"{path}: not a log file; a log file's name ends in {' or '.join('.' + f for f in FORMATS)}")
    return suffix


def _write_parquet(path: Path, columns: dict[str, np.ndarray]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table({name: pa.array(column) for name, column in columns.items()})
    floats = [name for name, column in columns.items() if column.dtype.kind == "f"]
    with files.atomic_open(path, "wb") as f:
        pq.write_table(table, f, compression="zstd", compression_level=ZSTD_LEVEL,
                       use_dictionary=[name for name in columns if name not in floats],
                       column_encoding=dict.fromkeys(floats, "BYTE_STREAM_SPLIT"))


def _write_csv(path: Path, columns: dict[str, np.ndarray]) -> None:
    with files.atomic_open(path, "w") as f:
        np.savetxt(f, np.column_stack(list(columns.values())), delimiter=",", header=",".join(columns), comments="",
                   fmt="%.9g")


def _read_parquet(path: Path) -> dict[str, np.ndarray]:
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    return {name: table.column(name).to_numpy().copy() for name in table.column_names}    # writable, as CSV's


def _read_csv(path: Path) -> dict[str, np.ndarray]:
    lines = path.read_text().splitlines()
    names = lines[0].split(",")
    table = np.loadtxt(lines[1:], delimiter=",", ndmin=2) if len(lines) > 1 else np.zeros((0, len(names)))
    return {name: np.ascontiguousarray(table[:, i]) for i, name in enumerate(names)}
