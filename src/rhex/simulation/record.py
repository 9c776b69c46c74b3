"""Write a run to its folder: the log (``timeseries.parquet`` or ``timeseries.csv``) and ``run.json`` (what ran,
versions, status, the log file, summary)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rhex import files
from rhex.jsonable import dumps_json
from rhex.simulation.log import RunLog
from rhex.simulation.log_file import file_name, write_log


def write_run(out: Path, log: RunLog, record: dict[str, Any], *, summary: dict[str, Any] | None) -> Path:
    """Write the log and ``run.json``: ``record`` (what ran: :func:`rhex.simulation.provenance.run_record`), the
    model, whether the log is complete, the log file and the summary; each file atomically; return the log
    file's path. The log's ``format`` and ``log_every`` are those of the settings ``record`` holds (the
    defaults, ``parquet`` and 1, where it names none). An incomplete log is kept and marked
    ``"complete": false`` (``summary`` None: not computed, e.g. for a run interrupted by Ctrl-C)."""
    settings = record.get("settings") or {}
    log_format, log_every = settings.get("format", "parquet"), settings.get("log_every", 1)
    path = out / file_name("timeseries", log_format)
    out.mkdir(parents=True, exist_ok=True)
    write_log(path, log, log_every=log_every)
    record = {**record, "model": log.robot.kind.name}
    record.update({
        "complete": log.complete,
        "failure": None if log.complete else {"time_s": log.failure.time, "cause": log.failure.cause},
        "simulated_time_s": log.duration,
        "log": {"file": path.name, "format": log_format, "log_every": log_every,
                "rows": len(range(0, log.n, log_every))},
        "summary": summary,
    })
    files.write_text(out / "run.json", dumps_json(record) + "\n")
    return path
