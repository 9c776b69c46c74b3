"""§2.3's current-estimate figures (PNG), Fig. 8-12 redrawn with the thesis's numbers beside ours."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from rhex.plotting import legend_below, pyplot, save_figure
from rhex.sensing.current_sensor import HallCurrentSensor, HallSensorSpec

if TYPE_CHECKING:
    from rhex.experiments.current_validation import RunAnalysis

FIGURE_WINDOW = 1.0      # s of leg 1 on the time plots (chosen: a few strides, like Fig. 8-11)
# §2.3: "Figure 8 and Figure 9" show walking and pronking, "Figure 10 and Figure 11" the same data corrected
# (Fig. 9's caption: "During Pronking"); each run's (uncorrected, corrected) figure
THESIS_FIGURES = {"walking": ("Fig. 8", "Fig. 10"), "pronking": ("Fig. 9", "Fig. 11")}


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


def _reproduces(a: RunAnalysis, corrected: bool) -> str:
    return f"{THESIS_FIGURES[a.name][corrected]} (redrawn)"


def _currents_figure(a: RunAnalysis, path: Path) -> None:
    """Fig. 8/9: leg 1's measured current and Eq. 10's estimate against time, and their difference with the
    RMS error, ours (all legs) and §2.3's."""
    plt = pyplot()
    k = _window(a)
    s, thesis = a.summary, a.summary["thesis"]
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(9, 6), gridspec_kw={"height_ratios": [2, 1]})
    ax1.plot(a.time[k], a.true[k, 0], color="0.7", lw=2.5, label="plant (true mean)")
    ax1.plot(a.time[k], a.measured[k, 0], lw=0.8, label="Hall sensor (measured)")
    ax1.plot(a.time[k], a.estimate[k, 0], lw=1.0, label="Eq. 10 estimate")
    ax1.set_ylabel("leg 1 motor current (A)")
    ax1.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=3, fontsize="small", frameon=False)
    ax2.plot(a.time[k], a.estimate[k, 0] - a.measured[k, 0], color="C2", lw=0.8, label="estimate - measured")
    for sign in (1, -1):
        ax2.axhline(sign * s["rms_error_a"], color="C2", ls=":", lw=1,
                    label=f"our RMS error {s['rms_error_a']:.2f} A (all legs)" if sign > 0 else None)
        ax2.axhline(sign * thesis["rms_error_a"], color="k", ls="--", lw=1,
                    label=f"§2.3: RMS error {thesis['rms_error_a']:g} A = {thesis['rms_error_pct_fs']:g} % FS"
                    if sign > 0 else None)
    ax2.set_ylabel("error (A)")
    ax2.set_xlabel("time (s)")
    legend_below(ax2, ncol=3, below=0.45)
    fig.suptitle(f"{_reproduces(a, False)}: motor model validation, {a.name}; ours: RMS error "
                 f"{s['rms_error_pct_fs']:.1f} % FS (§2.3: {thesis['rms_error_pct_fs']:g} %)")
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
    """Fig. 10/11: measured against estimate with our fitted coefficient and §2.3's range of it, and leg 1
    before and after the correction."""
    plt = pyplot()
    s, thesis = a.summary, a.summary["thesis"]
    coef = s["regression_coefficient"]
    low, high = thesis["regression_coefficient"]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 5), gridspec_kw={"width_ratios": [1, 1.6]})
    e, m = a.estimate.ravel(), a.measured.ravel()
    ax1.plot(e, m, ".", ms=1.5, alpha=0.3, rasterized=True)
    if e.size:
        line = np.array([e.min(), e.max()])
        ax1.plot(line, line, "k:", lw=0.8, label="measured = estimate")
        ax1.fill_between(line, low * line, high * line, color="k", alpha=0.25, lw=0,
                         label=f"§2.3: a = {low:g}-{high:g}")
        ax1.plot(line, coef * line, "r-", lw=1.0, label=f"ours: a = {coef:.3f}")
    ax1.set_xlabel("Eq. 10 estimate (A)")
    ax1.set_ylabel("measured (A)")
    legend_below(ax1, ncol=2, below=0.14)
    k = _window(a)
    ax2.plot(a.time[k], a.measured[k, 0], lw=0.8, label="measured")
    ax2.plot(a.time[k], coef * a.estimate[k, 0], lw=1.0, label=f"{coef:.3f} x estimate")
    ax2.set_xlabel("time (s)")
    ax2.set_ylabel("leg 1 motor current (A)")
    legend_below(ax2, ncol=2, below=0.14)
    fig.suptitle(f"{_reproduces(a, True)}: fit improved by linear regression, {a.name}; ours: RMS error "
                 f"{s['rms_error_pct_fs']:.1f} -> {s['rms_error_corrected_pct_fs']:.1f} % FS (§2.3: "
                 f"{thesis['rms_error_pct_fs']:g} -> {thesis['rms_error_corrected_pct_fs']:g} %)")
    save_figure(fig, path)


def _sensor_figure(path: Path, rng: np.random.Generator, spec: HallSensorSpec = HallSensorSpec()) -> None:
    """Fig. 12: one second of the sensor measuring a constant 5.0 A, with its RMS error and §2.3's."""
    plt = pyplot()
    t = np.arange(1000) * 1e-3
    source = spec.reference_current
    reading = HallCurrentSensor(spec, rng=rng).measure(np.full(t.size, source))
    noise = np.sqrt(np.mean(np.square(reading - source)))
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(t, reading, lw=0.6, label="sensor reading (ours)")
    ax.axhline(source, color="k", lw=1.0, label=f"{source:.1f} A source")
    for sign in (1, -1):
        ax.axhline(source + sign * noise, color="C1", ls=":", lw=1.5,
                   label=f"ours: ±{noise:.3f} A RMS" if sign > 0 else None)
        ax.axhline(source + sign * spec.noise_at_reference, color="k", ls="--", lw=1,
                   label=f"§2.3: up to {spec.noise_at_reference:g} A RMS" if sign > 0 else None)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("measured current (A)")
    ax.set_title(f"Fig. 12 (redrawn): Hall sensor measuring a constant {source:.1f} A source")
    legend_below(ax, ncol=4, below=0.2)
    save_figure(fig, path)
