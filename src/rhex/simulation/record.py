"""Write a run to its folder: ``timeseries.csv`` and ``run.json`` (what ran, versions, status, summary)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rhex import files
from rhex.jsonable import dumps_json
from rhex.simulation.log import RunLog


def write_run(out: Path, log: RunLog, record: dict[str, Any], *, summary: dict[str, Any] | None) -> None:
    """Write the log and ``run.json``: ``record`` (what ran: :func:`rhex.simulation.provenance.run_record`), the
    model, whether the log is complete and the summary; each file atomically. An incomplete log is kept and
    marked ``"complete": false`` (``summary`` None: not computed, e.g. for a run interrupted by Ctrl-C)."""
    out.mkdir(parents=True, exist_ok=True)
    log.write_csv(out / "timeseries.csv")
    record = {**record, "model": log.robot.kind.name}
    record.update({
        "complete": log.complete,
        "failure": None if log.complete else {"time_s": log.failure.time, "cause": log.failure.cause},
        "simulated_time_s": log.duration,
        "summary": summary,
    })
    files.write_text(out / "run.json", dumps_json(record) + "\n")
