"""§2.3's current-estimate figures (PNG; like Fig. 8-12)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from rhex.plotting import pyplot, save_figure
from rhex.sensing.current_sensor import HallCurrentSensor, HallSensorSpec

if TYPE_CHECKING:
    from rhex.experiments.current_validation import RunAnalysis

FIGURE_WINDOW = 1.0      # s of leg 1 on the time plots (chosen: a few strides, like Fig. 8-11)


def write_figures(analyses: dict[str, RunAnalysis], out: Path, seed: int) -> list[Path]:
    """Fig. 8-11 per run and Fig. 12 for the sensor into the folder ``out``; returns the files written."""
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for a in analyses.values():
        for suffix, draw in (("currents", _currents_figure), ("error_vs_current", _error_figure),
                             ("corrected", _corrected_figure)):
            paths.append(out / f"{a.name}_{suffix}.png")
            draw(a, paths[-1])
    paths.append(out / "sensor_noise.png")
    _sensor_figure(paths[-1], np.random.default_rng([seed, len(analyses)]))
    return paths


def _window(a: RunAnalysis) -> slice:
    return slice(0, int(np.searchsorted(a.time, a.time[0] + FIGURE_WINDOW))) if a.time.size else slice(0, 0)


def _currents_figure(a: RunAnalysis, path: Path) -> None:
    """Fig. 8/9: leg 1's measured current and Eq. 10's estimate against time."""
    plt = pyplot()
    k = _window(a)
    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(a.time[k], a.true[k, 0], color="0.7", lw=2.5, label="plant (true mean)")
    ax.plot(a.time[k], a.measured[k, 0], lw=0.8, label="Hall sensor (measured)")
    ax.plot(a.time[k], a.estimate[k, 0], lw=1.0, label="Eq. 10 estimate")
    s = a.summary
    ax.set_title(f"{a.name}, leg 1: RMS error {s['rms_error_a']:.2f} A = {s['rms_error_pct_fs']:.1f} % FS "
                 f"(all legs; thesis {s['thesis']['rms_error_pct_fs']} %), cf. Fig. {8 if a.name == 'walking' else 9}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("motor current (A)")
    ax.legend(fontsize="small")
    save_figure(fig, path)


def _error_figure(a: RunAnalysis, path: Path) -> None:
    """Error against measured current, all legs, with the fitted line."""
    plt = pyplot()
    s = a.summary
    m, error = a.measured.ravel(), (a.estimate - a.measured).ravel()
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.plot(m, error, ".", ms=1.5, alpha=0.3, rasterized=True)
    if m.size > 1:
        line = np.array([m.min(), m.max()])
        intercept = float(np.mean(error) - s["error_current_slope"] * np.mean(m))
        ax.plot(line, intercept + s["error_current_slope"] * line, "k-",
                label=f"slope {s['error_current_slope']:.3f} A/A, r = {s['error_current_correlation']:.2f}")
        ax.legend(fontsize="small")
    ax.axhline(0.0, color="0.5", lw=0.5)
    ax.set_xlabel("measured current (A)")
    ax.set_ylabel("estimate - measured (A)")
    ax.set_title(f"{a.name}: error against current (§2.3)")
    save_figure(fig, path)


def _corrected_figure(a: RunAnalysis, path: Path) -> None:
    """Fig. 10/11: measured against estimate with the fitted coefficient, and leg 1 before and after correction."""
    plt = pyplot()
    s = a.summary
    coef = s["regression_coefficient"]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.5), gridspec_kw={"width_ratios": [1, 1.6]})
    e, m = a.estimate.ravel(), a.measured.ravel()
    ax1.plot(e, m, ".", ms=1.5, alpha=0.3, rasterized=True)
    if e.size:
        line = np.array([e.min(), e.max()])
        ax1.plot(line, line, "k--", lw=0.8, label="measured = estimate")
        ax1.plot(line, coef * line, "r-", lw=1.0, label=f"measured = {coef:.3f} x estimate")
        ax1.legend(fontsize="small")
    ax1.set_xlabel("Eq. 10 estimate (A)")
    ax1.set_ylabel("measured (A)")
    k = _window(a)
    ax2.plot(a.time[k], a.measured[k, 0], lw=0.8, label="measured")
    ax2.plot(a.time[k], coef * a.estimate[k, 0], lw=1.0, label=f"{coef:.3f} x estimate")
    ax2.set_xlabel("time (s)")
    ax2.set_ylabel("leg 1 motor current (A)")
    ax2.legend(fontsize="small")
    fig.suptitle(f"{a.name}: RMS error {s['rms_error_pct_fs']:.1f} % FS before, {s['rms_error_corrected_pct_fs']:.1f} % "
                 f"after correction (thesis {s['thesis']['rms_error_pct_fs']} / "
                 f"{s['thesis']['rms_error_corrected_pct_fs']} %), cf. Fig. {10 if a.name == 'walking' else 11}")
    save_figure(fig, path)


def _sensor_figure(path: Path, rng: np.random.Generator, spec: HallSensorSpec = HallSensorSpec()) -> None:
    """Fig. 12: one second of the sensor measuring a constant 5.0 A."""
    plt = pyplot()
    t = np.arange(1000) * 1e-3
    reading = HallCurrentSensor(spec, rng=rng).measure(np.full(t.size, spec.reference_current))
    noise = np.sqrt(np.mean(np.square(reading - spec.reference_current)))
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(t, reading, lw=0.6, label="sensor reading")
    ax.axhline(spec.reference_current, color="k", lw=1.0, label=f"{spec.reference_current:.1f} A source")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("measured current (A)")
    ax.set_title(f"Hall sensor at a constant {spec.reference_current:.1f} A: {noise:.3f} A RMS "
                 f"(thesis up to {spec.noise_at_reference} A, Fig. 12)")
    ax.legend(fontsize="small")
    save_figure(fig, path)
