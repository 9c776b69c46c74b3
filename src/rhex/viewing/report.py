"""One self-contained HTML page of an output folder (``rhex report RUN_DIR``): it opens offline.

For a run's folder (``run.json`` and its log: ``rhex simulate``, ``pronk``, ``walk``) the page shows what ran
(the command, model, seed, versions), the summary beside the thesis's numbers where the thesis has them
(:data:`THESIS`: Table 6's speed trials, Table 8's drop test, §4.5's flights, Fig. 41's battery line,
Fig. 45's descent speed after the first touchdown), the run's video (rendered first, as ``rhex video`` does, if the folder has
none), the contact diagram (:func:`rhex.plotting.contact.contact_diagram`) and every PNG figure in the folder,
then the settings and the robot's parameters. Any other folder (an experiment's JSON result and its PNGs)
gets each JSON file's contents as tables and its figures. Images are embedded as base64 data URIs, and so
is the video up to :data:`EMBED_LIMIT` bytes; a larger video is referenced beside the page, and the page says so.
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rhex import files
from rhex.errors import InputError
from rhex.experiments import contract
from rhex.experiments.contract import Experiment, Progress, Result, register
from rhex.experiments.drop_test import TABLE8
from rhex.experiments.energetics import THESIS_PRONK_EPSILON
from rhex.experiments.gait import MIN_FLIGHT
from rhex.experiments.speed_trials import TABLE6
from rhex.experiments.walking import THESIS_SPEED_MPS
from rhex.params import describe as describe_params
from rhex.settings import Namer, Settings, setting
from rhex.viewing.run_folder import RUN_FILE, RunFolder, is_run_folder, read_run

if TYPE_CHECKING:
    from rhex.viewing.video import Video

REPORT_FILE = "report.html"
CONTACT_FIGURE = "contact_diagram.png"      # drawn for a run's folder that does not hold one
EMBED_LIMIT = 20_000_000                    # bytes: a larger video is referenced beside the page, not embedded

# Table 6 as the thesis prints it: 15 of its 20 successful trials, (speed m/s, power W, specific resistance)
TABLE6_ROWS = ((1.0435, 138.3164, 1.6980), (1.1009, 138.3788, 1.6102), (1.0772, 140.1852, 1.6671),
               (1.0327, 136.0177, 1.6873), (1.0327, 144.7217, 1.7953), (0.96356, 137.2807, 1.8251),
               (0.93558, 144.2262, 1.9748), (0.96308, 135.3704, 1.8006), (1.0017, 142.0365, 1.8165),
               (0.86333, 139.3939, 2.0684), (1.0017, 143.4055, 1.8340), (0.88627, 143.0252, 2.0673),
               (0.85631, 145.4501, 2.1760), (0.82078, 140.3951, 2.1912), (1.0327, 131.0635, 1.6258))
TABLE6_RANGE = [(min(column), max(column)) for column in zip(*TABLE6_ROWS)]
EQ20_MS = 83.0                               # Eq. 20's stance time, as the thesis computes it (8.0 kg, 6 x 1900 N/m)
FLIGHT_MS = 100.0                            # §4.5: "flight times (typically ~100 ms)"
FIG41 = {"v0": 25.9, "r": 0.267}             # Fig. 41's battery model V = V0 - I R (V, ohm)
FIG45_MPS = -0.57                            # Fig. 45: stance's "protracted period of constant velocity near -0.57 m/s"


@dataclass(frozen=True)
class Thesis:
    """A number of ours beside the thesis's: ``ours`` reads it from the summary (None: not there); the thesis's
    value, its range where the thesis gives one, the unit and where it is in the thesis."""

    quantity: str
    ours: Callable[[dict[str, Any]], Any]
    value: Any
    unit: str
    source: str
    low: float | None = None
    high: float | None = None


def _at(*keys: str) -> Callable[[dict[str, Any]], Any]:
    """The summary's value under ``keys`` (nested), or None."""
    def get(summary: dict[str, Any]) -> Any:
        value: Any = summary
        for key in keys:
            value = value.get(key) if isinstance(value, dict) else None
        return value
    return get


_SPEED, _POWER, _EPSILON = TABLE6_RANGE
_TABLE6 = "Table 6 (§4.6): the mean of 20 trials; the 15 rows printed span the range"
_GAIT = [
    Thesis("mean speed", _at("speed_mps"), TABLE6["speed_mps"], "m/s", _TABLE6, *_SPEED),
    Thesis("mean electrical power", _at("power_w"), TABLE6["power_w"], "W", _TABLE6, *_POWER),
    Thesis("specific resistance ε", _at("specific_resistance"), TABLE6["specific_resistance"], "",
           _TABLE6 + "; Fig. 44", *_EPSILON),
    Thesis("stance time", _at("stance_time_ms", "mean"), TABLE8["mean"], "ms",
           f"Table 8's drop test ({TABLE8['min']}-{TABLE8['max']} ms); Eq. 20 gives {EQ20_MS:g} ms",
           TABLE8["min"], TABLE8["max"]),
    Thesis("flight time", _at("flight_time_ms", "mean"), FLIGHT_MS, "ms", "§4.5: \"typically ~100 ms\""),
]
THESIS: dict[str, list[Thesis]] = {
    "pronk": [*_GAIT,
              Thesis("vertical speed at touchdown", _at("stance_energy", "touchdown_vertical_speed_mps", "mean"),
                     FIG45_MPS, "m/s", "Fig. 45: the descent after the back toe's early touchdown, a plateau of "
                     "\"constant velocity near -0.57 m/s\" (§4.9): early in the stance, beside the touchdown speed"),
              Thesis("battery line V0 (fit of bus voltage against current)", _at("battery", "v0"), FIG41["v0"], "V",
                     "Fig. 41: V = V0 - I R"),
              Thesis("battery line R", _at("battery", "r"), FIG41["r"], "Ω", "Fig. 41: V = V0 - I R")],
    "speed-trials": [Thesis("successful runs", lambda s: f"{s['successes']} of {s['runs']}" if "runs" in s else None,
                            f"{TABLE6['successes']} of {TABLE6['runs']}", "", "§4.6 / Table 6"),
                     *[Thesis(t.quantity, _at(key, "mean"), t.value, t.unit, t.source, t.low, t.high)
                       for t, key in zip(_GAIT, ("speed_mps", "power_w", "specific_resistance", "stance_time_ms",
                                                 "flight_time_ms"))]],
    "drop-test": [Thesis("stance time, mean", _at("stance_time_ms", "mean"), TABLE8["mean"], "ms", "Table 8",
                         TABLE8["min"], TABLE8["max"]),
                  Thesis("stance time, standard deviation", _at("stance_time_ms", "std"), 3.5, "ms",
                         "Table 8 (\"the standard deviation was 3.5 ms\")"),
                  Thesis("stance time, shortest drop", lambda s: min(_at("stance_time_ms", "per_drop")(s) or [None]),
                         TABLE8["min"], "ms", "Table 8"),
                  Thesis("stance time, longest drop", lambda s: max(_at("stance_time_ms", "per_drop")(s) or [None]),
                         TABLE8["max"], "ms", "Table 8")],
    "walk": [Thesis("mean speed", _at("speed_mps"), THESIS_SPEED_MPS, "m/s",
                    "§1.4: a statically stable walk's top speed, \"approximately 0.7 m/s\"")],
    "walk-sweep": [Thesis("fastest statically stable walk", _at("fastest_statically_stable", "speed_mps"),
                          THESIS_SPEED_MPS, "m/s", "§1.4: \"approximately 0.7 m/s\"")],
    "energetics": [Thesis("lowest pronking specific resistance", _at("lowest_pronking_epsilon"),
                          THESIS_PRONK_EPSILON, "", "Table 6; Fig. 44", *_EPSILON),
                   Thesis("pronking cheaper than walking", _at("pronking_cheaper"), True, "", "Fig. 44, §4.8")],
}
SURFACE_REMARKS = {       # §4.7, what the thesis saw on each floor (it measured nothing there)
    "linoleum": "the speed trials (Table 6: 0.97 m/s)",
    "tile": "\"qualitatively similar to linoleum; long sequences of stable fast hopping\"",
    "carpet": "\"greater ground clearance, less stability and lower speed\"",
    "snow": "\"more or less dragged its legs, occasionally halting\"",
}


@dataclass(frozen=True)
class ReportSettings(Settings):
    """Which folder, where the page goes, and whether to render a run's video first."""

    run_dir: Path | None = setting(None, "", "an output folder of any rhex command (run.json and a log, or an "
                                   "experiment's JSON, and PNG figures)", optional=True, flag="run_dir",
                                   metavar="RUN_DIR")
    out: Path | None = setting(None, "", f"HTML file to write (default RUN_DIR/{REPORT_FILE})", optional=True,
                               output=True, metavar="FILE.html")
    no_video: bool = setting(False, "", "do not render the video of a run's folder that has none (rendering takes "
                                        "about 3 s per simulated second)")

    def check(self, name: Namer) -> None:
        if self.out is not None and self.out.suffix.lower() not in (".html", ".htm"):
            raise InputError(f"{name.of('out')} {self.out}: give a file name ending in .html")

    @property
    def file(self) -> Path:
        """The page: ``out``, or ``report.html`` in the folder."""
        return self.out if self.out is not None else Path(self.run_dir) / REPORT_FILE


@dataclass
class Report(Result):
    """The page (``page``, HTML text) and the video rendered for it, if any; :meth:`write` writes both."""

    settings: ReportSettings
    page: str = field(repr=False)
    heading: str
    comparisons: int
    figures_shown: int
    video_note: str
    video: Video | None = None    # a video rendered for the page, written beside the log

    def to_json(self) -> dict[str, Any]:
        return {"file": str(self.settings.file), "title": self.heading, "thesis_comparisons": self.comparisons,
                "figures": self.figures_shown, "video": self.video_note, "size_bytes": len(self.page.encode())}

    def report(self) -> str:
        r = self.to_json()
        return (f"wrote {r['file']} ({r['size_bytes'] / 1e6:.1f} MB): {r['title']}; {r['thesis_comparisons']} numbers "
                f"beside the thesis's, {r['figures']} figures; video: {r['video']}")

    def write(self, out: Path | None) -> list[Path]:
        written = [] if self.video is None else self.video.write(None)
        self.settings.file.parent.mkdir(parents=True, exist_ok=True)
        files.write_text(self.settings.file, self.page)
        return [*written, self.settings.file]


def report(params: None, settings: ReportSettings, *, seed: int = 0, progress: Progress | None = None) -> Report:
    """Read the folder and build the page (rendering the run's video first if it has none and ``no_video`` is
    not set)."""
    if settings.run_dir is None:
        raise InputError("report needs an output folder (RUN_DIR)")
    folder = Path(settings.run_dir)
    if not folder.is_dir():
        raise InputError(f"RUN_DIR {folder} " + ("does not exist" if not folder.exists() else "is a file")
                         + "; give an output folder of an rhex command")
    page = _Page(settings.file)
    if is_run_folder(folder):
        run = read_run(folder)
        return _run_report(run, settings, page, progress)
    results = sorted(p for p in folder.glob("*.json") if not p.name.startswith("."))    # not rhex's manifest
    figures = sorted(folder.glob("*.png"))
    if not results and not figures:
        raise InputError(f"RUN_DIR {folder} holds no {RUN_FILE}, JSON result or PNG figure: nothing to report")
    comparisons = 0
    for path in results:
        comparisons += _result_section(page, path)
    page.figures(figures)
    title = " and ".join(_experiment_of(_json(p), p) for p in results) or folder.name
    return Report(settings, page.html(f"rhex {title}: {folder.name}"), f"rhex {title}", comparisons,
                  len(figures), "none (not a run's folder)")


def _json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None


def _experiment_of(data: Any, path: Path) -> str:
    """The experiment that wrote a JSON result: its record's name, else the file's (``drop_test`` -> ``drop-test``)."""
    ran = data.get("run") if isinstance(data, dict) else None
    return str(ran["experiment"]) if isinstance(ran, dict) and ran.get("experiment") else path.stem.replace("_", "-")


def _run_report(run: RunFolder, settings: ReportSettings, page: _Page, progress: Progress | None) -> Report:
    from rhex.plotting.contact import contact_diagram
    from rhex.viewing.video import VIDEO_FILE, VideoSettings, video

    record, folder = run.record, run.path
    summary = dict(record.get("summary") or {})
    current, voltage = run.columns.get("battery_current_a"), run.columns.get("bus_voltage_v")
    if current is not None and voltage is not None and np.ptp(current) > 0:
        slope, v0 = np.polyfit(current, voltage, 1)      # Fig. 41's line, fitted to the log's voltage and current
        summary["battery"] = {"v0": float(v0), "r": float(-slope)}
    page.header(record, run)
    comparisons = page.thesis(run.experiment, summary)
    rendered, video_file = None, folder / VIDEO_FILE
    if not video_file.is_file() and not settings.no_video:
        rendered = video(None, VideoSettings(run_dir=folder), progress=progress)
    note = page.video(video_file, rendered.encoded if rendered is not None else None)
    page.table("Summary", _rows(record.get("summary") or {}), note="" if record.get("summary") else
               "no summary: not computed (a run stopped by Ctrl-C has none)")
    figures = sorted(folder.glob("*.png"))
    with tempfile.TemporaryDirectory(prefix="rhex-report-") as scratch:
        contacts = all(f"{leg}_contact" in run.columns for leg in run.kind.leg_names)
        if contacts and not (folder / CONTACT_FIGURE).exists():
            start = (summary.get("startup") or {}).get("end_s")
            drawn = Path(scratch) / CONTACT_FIGURE
            contact_diagram(run.time, run.contact(), run.kind, drawn, min_gap=MIN_FLIGHT, start=start)
            figures.insert(0, drawn)
        page.figures(figures)
    page.settings(run.experiment, record.get("settings") or {})
    page.params(run.params.to_dict())
    page.files(folder)
    title = f"rhex {run.experiment}, {run.kind.name} model"
    return Report(settings, page.html(f"{title}: {folder.name}"), title, comparisons, len(figures), note,
                  video=rendered)


def _result_section(page: _Page, path: Path) -> int:
    """One JSON result's sections: what ran, its numbers beside the thesis's, its contents; the comparisons made."""
    data = _json(path)
    if data is None:
        page.table(path.name, [], note="not valid JSON")
        return 0
    experiment = _experiment_of(data, path)
    ran = data.get("run") if isinstance(data, dict) else None
    body = {k: v for k, v in data.items() if k != "run"} if isinstance(data, dict) else {"items": data}
    if isinstance(ran, dict):
        page.header(ran, None)
    comparisons = page.thesis(experiment, body)
    if experiment == "surfaces" and isinstance(body.get("surfaces"), list):
        page.surfaces(body["surfaces"])
        comparisons += len(body["surfaces"])
    page.table(f"{path.name}: the result", _rows(body))
    if isinstance(ran, dict):
        page.settings(experiment, ran.get("settings") or {})
        if ran.get("params"):
            page.params(ran["params"])
    return comparisons


def _rows(data: Any, prefix: str = "") -> list[tuple[str, Any]]:
    """(key, value) rows of nested JSON: dicts flattened to dotted keys; lists kept (drawn as tables or lists)."""
    if isinstance(data, dict):
        rows: list[tuple[str, Any]] = []
        for key, value in data.items():
            nested = isinstance(value, dict) and value
            rows += _rows(value, f"{prefix}{key}.") if nested else [(prefix + str(key), value)]
        return rows
    return [(prefix.rstrip(".") or "value", data)]


def _number(value: Any) -> str:
    """A value as the page shows it: 4 significant digits, yes/no, a dash for none."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def _data_uri(path: Path, kind: str) -> str:
    return f"data:{kind};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"


class _Page:
    """The page's sections, appended in order, then :meth:`html` puts them in one document."""

    def __init__(self, file: Path):
        self.file = file
        self.parts: list[str] = []

    def header(self, record: dict[str, Any], run: RunFolder | None) -> None:
        versions = record.get("versions") or {}
        rows = [("command", " ".join(map(str, record.get("command") or [])) or "–"),
                ("experiment", record.get("experiment")), ("seed", record.get("seed")),
                ("leg set", record.get("legs")), ("git revision", record.get("git_revision")),
                ("versions", ", ".join(f"{k} {v}" for k, v in versions.items() if k != "platform"))]
        if run is not None:
            failure = record.get("failure") or {}
            rows[2:2] = [("model", run.kind.name), ("simulated time", f"{run.duration:g} s"),
                         ("complete", "yes" if record.get("complete") else
                          f"no: {failure.get('cause', 'stopped')} at t = {_number(failure.get('time_s'))} s")]
        self.table("What ran", [(k, v) for k, v in rows if v is not None])

    def thesis(self, experiment: str, summary: dict[str, Any]) -> int:
        """The summary's numbers beside the thesis's (:data:`THESIS`); how many there were."""
        rows = []
        for t in THESIS.get(experiment, []):
            try:
                ours = t.ours(summary)
            except (KeyError, TypeError, ValueError):
                ours = None
            if ours is None:
                continue
            span = "" if t.low is None else f" ({t.low:.3g} to {t.high:.3g})"
            verdict = "" if t.low is None or not isinstance(ours, (int, float)) else \
                ("within" if t.low <= ours <= t.high else "outside")
            rows.append([t.quantity, f"{_number(ours)} {t.unit}".strip(), f"{_number(t.value)} {t.unit}".strip() + span,
                         verdict, t.source])
        if rows:
            self._grid("Beside the thesis", ["quantity", "this run", "thesis (range)", "in the range", "where"], rows)
        return len(rows)

    def surfaces(self, rows: list[dict[str, Any]]) -> None:
        self._grid("Beside the thesis: the floors of §4.7", ["surface", "successes", "speed", "the thesis saw"],
                   [[r.get("surface"), f"{r.get('successes')} of {r.get('runs')}", f"{_number(r.get('speed_mps'))} m/s",
                     SURFACE_REMARKS.get(str(r.get("surface")), "")] for r in rows])

    def video(self, beside: Path, rendered: Path | None) -> str:
        """The video section: ``rendered`` (a video made for this page) or ``beside`` (the folder's), embedded when
        small enough, else referenced from the page's folder; what was done, in words."""
        source = rendered if rendered is not None else beside
        if not source.is_file():
            self.parts.append("<section><h2>Video</h2><p class=\"note\">No video: render one with "
                              f"<code>rhex video {html.escape(str(beside.parent))}</code>.</p></section>")
            return "none"
        size = source.stat().st_size
        if size <= EMBED_LIMIT:
            src, note = _data_uri(source, "video/mp4"), f"embedded ({size / 1e6:.1f} MB)"
        else:
            src = Path(os.path.relpath(beside, self.file.parent)).as_posix()
            note = (f"{size / 1e6:.0f} MB, over the {EMBED_LIMIT / 1e6:.0f} MB this page embeds: it plays from "
                    f"{src} beside the page")
        self.parts.append(f"""<section><h2>Video</h2>
<video id="video" controls muted playsinline preload="auto" src="{html.escape(src)}"></video>
<p class="note" id="video-note">{html.escape(beside.name)}, {html.escape(note)}: the model seen from the robot's right,
toes green while on the ground.</p>
<script>
(function () {{
  const video = document.getElementById("video"), note = document.getElementById("video-note");
  video.addEventListener("error", function () {{
    note.textContent = "This browser cannot play the video (H.264 MP4): open {html.escape(beside.name)} instead.";
    console.error("report: the video cannot be played");
  }});
}})();
</script></section>""")
        return note

    def figures(self, paths: list[Path]) -> None:
        if not paths:
            return
        items = "\n".join(f"<figure><img alt=\"{html.escape(p.name)}\" src=\"{_data_uri(p, 'image/png')}\">"
                          f"<figcaption>{html.escape(p.name)}</figcaption></figure>" for p in paths)
        self.parts.append(f"<section><h2>Figures</h2>\n{items}</section>")

    def settings(self, experiment: str, values: dict[str, Any]) -> None:
        units: dict[str, str] = {}
        try:
            settings: type[Settings] = contract.load(experiment).settings
            units = {row["key"]: row["unit"] for row in settings.describe()}
        except KeyError:
            pass
        self._grid("Settings (SI units)", ["setting", "value", "unit"],
                   [[k, _cell(v), units.get(k, "")] for k, v in _rows(values)])

    def params(self, values: dict[str, dict[str, Any]]) -> None:
        rows = []
        for row in describe_params():
            group, name = row["key"].split(".")
            value = (values.get(group) or {}).get(name)
            changed = value != row["default"]
            shown = html.escape(_number(value))
            rows.append([html.escape(row["key"]), f"<b>{shown}</b>" if changed else shown, html.escape(row["unit"]),
                         html.escape(row["doc"])])
        self._grid("The robot's parameters (bold: not the default)", ["parameter", "value", "unit", "source"], rows,
                   escaped=True)

    def files(self, folder: Path) -> None:
        names = sorted(p.name for p in folder.iterdir() if p.is_file() and not p.name.startswith("."))
        self.parts.append(f"<section><h2>Files in the folder</h2><p>{html.escape(', '.join(names))}</p></section>")

    def table(self, title: str, rows: list[tuple[str, Any]], note: str = "") -> None:
        self._grid(title, ["", ""], [[k, _cell(v)] for k, v in rows], note=note, head=False)

    def _grid(self, title: str, columns: list[str], rows: list[list[Any]], *, note: str = "", head: bool = True,
              escaped: bool = False) -> None:
        def cell(value: Any) -> str:
            return value if escaped or isinstance(value, _Html) else html.escape(_number(value))

        header = "<tr>" + "".join(f"<th>{html.escape(c)}</th>" for c in columns) + "</tr>" if head else ""
        body = "\n".join("<tr>" + "".join(f"<td>{cell(v)}</td>" for v in row) + "</tr>" for row in rows)
        extra = f"<p class=\"note\">{html.escape(note)}</p>" if note else ""
        self.parts.append(f"<section><h2>{html.escape(title)}</h2>{extra}<div class=\"wide\"><table>{header}\n{body}"
                          f"</table></div></section>")

    def html(self, title: str) -> str:
        return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>
body {{ font: 15px/1.45 system-ui, sans-serif; margin: 2em auto; max-width: 1100px; padding: 0 1em; color: #222; }}
h1 {{ font-size: 1.5em; }} h2 {{ font-size: 1.15em; margin-top: 1.8em; border-bottom: 1px solid #ccc; }}
table {{ border-collapse: collapse; margin: 0.5em 0; }}
td, th {{ border: 1px solid #ddd; padding: 0.2em 0.6em; text-align: left; vertical-align: top; }}
th {{ background: #f3f3f3; }} table table {{ font-size: 0.9em; }}
.wide {{ overflow-x: auto; }} figure {{ margin: 1em 0; }} img, video {{ max-width: 100%; }}
figcaption, .note {{ color: #555; font-size: 0.9em; }}
</style></head>
<body><h1>{html.escape(title)}</h1>
{chr(10).join(self.parts)}
<p class="note">Written by <code>rhex report</code>; thesis: <i>Towards pronking with a hexapod robot</i>.</p>
</body></html>
"""


class _Html(str):
    """Text that is already HTML (a nested table)."""


def _cell(value: Any) -> Any:
    """A table cell: a list of records as a nested table, a list of values as text, else the value."""
    if isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
        keys = list(dict.fromkeys(k for v in value for k in v))
        head = "<tr>" + "".join(f"<th>{html.escape(k)}</th>" for k in keys) + "</tr>"
        body = "".join("<tr>" + "".join(f"<td>{html.escape(_number(_flat(v.get(k))))}</td>" for k in keys) + "</tr>"
                       for v in value)
        return _Html(f"<table>{head}{body}</table>")
    return _flat(value)


def _flat(value: Any) -> Any:
    """A list or dict inside a cell, as one line of text."""
    if isinstance(value, list):
        return ", ".join(_number(_flat(v)) for v in value) or "–"
    if isinstance(value, dict):
        return "; ".join(f"{k} {_number(_flat(v))}" for k, v in value.items()) or "–"
    return value


EXPERIMENT = register(Experiment(
    name="report",
    description=f"Write one self-contained HTML page ({REPORT_FILE} in RUN_DIR, or --out FILE) of an output folder: "
                "what ran, the summary beside the thesis's numbers where it has them (Table 6, Table 8, §4.5, "
                "Fig. 41, Fig. 45, §4.7), the video (rendered first for a run's folder without one, unless "
                "--no-video), the contact diagram and the folder's figures, the settings and the robot's parameters. "
                f"Images and a video up to {EMBED_LIMIT // 1_000_000} MB are embedded; it opens offline.",
    settings=ReportSettings, run=report, robot=False, seed=False, progress="frame"))
