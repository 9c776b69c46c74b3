"""Write a run to its folder: ``timeseries.csv`` and ``run.json`` (parameters, versions, status, summary)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rhex import files
from rhex.jsonable import dumps_json
from rhex.params import RobotParams
from rhex.simulation.log import RunLog
from rhex.simulation.provenance import run_record


def write_run(out: Path, log: RunLog, params: RobotParams, *, seed: int, summary: dict[str, Any] | None,
              **extra: Any) -> None:
    """Write the log and its record, each atomically; an incomplete log is kept and marked ``"complete": false``
    (``summary`` None: not computed, e.g. for a run interrupted by Ctrl-C)."""
    out.mkdir(parents=True, exist_ok=True)
    log.write_csv(out / "timeseries.csv")
    record = run_record(params, seed=seed, model=log.robot.kind.name, **extra)
    record.update({
        "complete": log.complete,
        "failure": None if log.complete else {"time_s": log.failure.time, "cause": log.failure.cause},
        "simulated_time_s": log.duration,
        "summary": summary,
    })
    files.write_text(out / "run.json", dumps_json(record) + "\n")
