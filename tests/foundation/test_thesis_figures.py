"""Figures that redraw a thesis figure name it in their title, draw the thesis's numbers beside ours, show a window
where the gait's features are visible, and keep their legends off the data (issue 18, item 5)."""

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.transforms import Bbox

from rhex.control.tripod import STATES, TripodGait
from rhex.estimation.calibration import AxisResiduals
from rhex.experiments import attitude_trials, energetics, gyro_tools, walking
from rhex.experiments.current_validation import THESIS, RunAnalysis
from rhex.experiments.pitch_drop import PitchDropSettings, pitch_drop
from rhex.params import RobotParams
from rhex.plotting import attitude, current, gait, gyro, pitch, pyplot
from rhex.plotting import energetics as energetics_plot
from rhex.plotting import walking as walking_plot

DEG = math.pi / 180


@pytest.fixture()
def drawn(monkeypatch):
    """Figures the given plotting modules would have saved, laid out as ``save_figure`` lays them out and drawn."""
    figures = {}

    def capture(fig, path, **_):
        fig.tight_layout()
        fig.canvas.draw()
        figures[Path(path).name] = fig

    def patch(*modules):
        for module in modules:
            monkeypatch.setattr(module, "save_figure", capture)
        return figures

    yield patch
    for fig in figures.values():
        pyplot().close(fig)


def title(fig) -> str:
    return " ".join([fig._suptitle.get_text() if fig._suptitle else ""] + [ax.get_title() for ax in fig.axes])


def labelled(fig, start: str):
    """The artists (lines, collections) of ``fig`` whose label starts with ``start``."""
    return [a for ax in fig.axes for a in (*ax.lines, *ax.collections, *ax.patches, *ax.containers)
            if str(a.get_label()).startswith(start)]


def assert_legends_off_the_data(fig):
    """Every legend is drawn and none overlaps an axes that holds data."""
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None] + list(fig.legends)
    assert legends, "no legend"
    data_axes = [ax for ax in fig.axes if ax.axison and (ax.lines or ax.collections)]
    for legend in legends:
        box = legend.get_window_extent()
        for ax in data_axes:
            inside = Bbox.intersection(box, ax.get_window_extent())
            assert inside is None or inside.width < 1 or inside.height < 1, (legend.texts[0].get_text(), ax.get_title())


def y_of(artist) -> float:
    return float(np.ravel(artist.get_ydata())[0])


def test_current_figures_redraw_fig_8_to_12_with_section_2_3s_numbers(drawn, tmp_path):
    figures = drawn(current)
    rng = np.random.default_rng(0)
    runs = {}
    for name in ("walking", "pronking"):
        time = np.arange(0, 2.0, 1e-3)
        true = np.sin(2 * np.pi * 3 * time)[:, None] * np.linspace(1, 5, 6)
        measured = true + rng.normal(0, 0.3, true.shape)
        estimate = 1.1 * measured
        summary = {"rms_error_a": 0.4, "rms_error_pct_fs": 4.0, "regression_coefficient": 0.9,
                   "rms_error_corrected_pct_fs": 3.0, "error_current_slope": 0.1, "error_current_correlation": 0.5,
                   "thesis": THESIS[name]}
        runs[name] = RunAnalysis(name, summary, time, true, measured, estimate)
    current.write_figures(runs, tmp_path, seed=0)
    for name, (figure, corrected) in {"walking": ("Fig. 8", "Fig. 10"), "pronking": ("Fig. 9", "Fig. 11")}.items():
        fig = figures[f"{name}_currents.png"]
        assert f"{figure} (redrawn)" in title(fig)
        thesis_rms, = labelled(fig, "§2.3: RMS error")
        assert y_of(thesis_rms) == pytest.approx(THESIS[name]["rms_error_a"])
        shown = fig.axes[0].lines[0].get_xdata()
        assert shown[-1] - shown[0] == pytest.approx(current.FIGURE_WINDOW, abs=2e-3)    # strides, not slivers
        assert_legends_off_the_data(fig)
        fig = figures[f"{name}_corrected.png"]
        assert f"{corrected} (redrawn)" in title(fig)
        assert len(labelled(fig, "§2.3: a = 0.8-0.82")) == 1
        assert_legends_off_the_data(fig)
    fig = figures["sensor_noise.png"]
    assert "Fig. 12 (redrawn)" in title(fig)
    assert y_of(labelled(fig, "§2.3: up to 0.32 A RMS")[0]) == pytest.approx(5.0 + 0.32)
    assert_legends_off_the_data(fig)


def test_energetics_redraws_fig_44_beside_table_6(drawn, tmp_path):
    figures = drawn(energetics_plot)
    points = [{"gait": "walk", "speed_mps": 0.3, "specific_resistance": 3.0, "failure": ""},
              {"gait": "pronk", "speed_mps": 0.8, "specific_resistance": 2.2, "failure": "flip"}]
    result = SimpleNamespace(points=points, surface="linoleum")
    energetics.Energetics.figures(result, tmp_path)
    fig = figures["energetics.png"]
    assert "Fig. 44 (redrawn)" in title(fig)
    table6, = labelled(fig, "Table 6 pronk")
    star = table6.lines[0]
    assert (float(star.get_xdata()[0]), y_of(star)) == pytest.approx((0.97, 1.85))
    assert y_of(labelled(fig, "§4.8")[0]) == 2.0 and float(labelled(fig, "§1.4")[0].get_xdata()[0]) == 0.7
    assert_legends_off_the_data(fig)


def test_walk_redraws_fig_3_over_two_clock_cycles_of_steady_walking(drawn, tmp_path):
    figures = drawn(walking_plot, gait)
    run = walking.walk(RobotParams(), walking.WalkSettings(duration=2.6))
    run.figures(tmp_path)
    fig = figures["leg_angles.png"]
    assert "Fig. 3 (redrawn)" in title(fig)
    clock_start = run.log.time[np.flatnonzero(run.log.leg_state[: run.log.n, 0] == STATES.index("walk"))[0]]
    measured, = labelled(fig, "leg 1 (tripod 1-3-5), measured")
    desired, = labelled(fig, "tripod 1-3-5, desired")
    t = measured.get_xdata()
    assert t[0] == pytest.approx(clock_start + walking.SETTLE_S, abs=1e-3)
    assert t[-1] - t[0] == pytest.approx(walking.FIG3_CYCLES * run.settings.period, abs=2e-3)
    # the measured leg follows the clock it is drawn beside (away from the wrap at +-180 deg)
    error = np.asarray(measured.get_ydata()) - np.asarray(desired.get_ydata())
    assert np.nanmedian(np.abs(error)) < 5.0
    assert_legends_off_the_data(fig)


def test_tripod_clock_draws_the_buehler_clock_of_each_tripod(drawn, tmp_path):
    figures = drawn(walking_plot)
    gait_ = TripodGait()
    n, period, start = 3000, 1e-3, 0.5
    time = np.arange(n) * period
    walking_rows = time >= start
    hip = np.zeros((n, 6))
    for leg, phase0 in ((0, 1.0), (3, 0.5)):
        hip[walking_rows, leg] = gait_.angle(phase0 + (time[walking_rows] - start) / gait_.period)
    log = SimpleNamespace(n=n, period=period, time=time, hip_angle=hip,
                          leg_state=np.where(walking_rows, 2, 0)[:, None].repeat(6, axis=1))
    walking_plot.tripod_clock(log, tmp_path / "clock.png", gait=gait_, walking_state=2, settle=1.0, cycles=2)
    fig = figures["clock.png"]
    for tripod, leg in (("1-3-5", 1), ("4-6-2", 4)):
        measured, = labelled(fig, f"leg {leg} (tripod {tripod}), measured")
        desired, = labelled(fig, f"tripod {tripod}, desired")
        np.testing.assert_allclose(measured.get_ydata(), desired.get_ydata(), atol=1e-6)
    stance, = labelled(fig, "commanded stance sweep")
    assert stance.get_height() == pytest.approx(math.degrees(gait_.sweep))
    assert stance.get_y() == pytest.approx(math.degrees(gait_.offset - gait_.sweep / 2))
    assert_legends_off_the_data(fig)


def test_pitch_drops_name_the_figure_of_each_thesis_command(drawn, tmp_path):
    figures = drawn(pitch)
    result = pitch_drop(RobotParams(), PitchDropSettings(method="kinematic"))
    result.figures(tmp_path)
    # this package's moment is nose-down positive, the thesis's nose-up: its +100 N*m (Fig. 53) is -100 here
    for name, figure in (("moment_-100Nm.png", "Fig. 53"), ("moment_+100Nm.png", "Fig. 54"),
                         ("moment_+0Nm.png", "Fig. 55")):
        assert title(figures[name]).startswith(f"{figure} (redrawn)"), title(figures[name])
        assert_legends_off_the_data(figures[name])
    assert "cf. Fig. 53-55" in title(figures["pitch_drop_all.png"])
    assert_legends_off_the_data(figures["pitch_drop_all.png"])


def test_attitude_error_growth_marks_table_5(drawn, tmp_path):
    figures = drawn(attitude)
    time = np.arange(1, 601, dtype=float)
    errors = np.full((time.size, 4), 1.0 * DEG)
    curves = {"vg941-3d": {"long": {"time_s": time, **{v: errors for v in attitude_trials.VARIANTS}}}}
    result = SimpleNamespace(curves=curves, settings=SimpleNamespace(controller="pronk-room", duration_long=600.0))
    attitude_trials.AttitudeTrials.figures(result, tmp_path)
    fig = figures["error_growth.png"]
    assert "cf. Table 5" in title(fig)
    pitch_axes, yaw_axes = fig.axes[0], fig.axes[1]
    marks = {(ax.get_title().split("|")[1], float(line.get_xdata()[0]), y_of(line))
             for ax in (pitch_axes, yaw_axes) for line in ax.lines if str(line.get_label()).startswith("Table 5")}
    assert marks == {("pitch error", 60.0, 1.3), ("pitch error", 600.0, 3.1),
                     ("yaw error", 60.0, 2.9), ("yaw error", 600.0, 3.1)}
    assert_legends_off_the_data(fig)


def test_gyro_calibration_redraws_fig_34_for_the_vg941_only(drawn, tmp_path):
    figures = drawn(gyro)
    rate = np.linspace(-450, 450, 2000) * DEG
    before, after = 0.1 * rate ** 3 / rate.max() ** 2, 0.001 * np.sin(rate)
    residuals = [AxisResiduals(axis, rate, before, after) for axis in range(3)]
    for slug in ("vg941-3d", "enc-03j"):
        result = SimpleNamespace(figure=tmp_path / f"{slug}.png", residuals=residuals, unit_seed=0,
                                 spec=gyro_tools.gyro_preset(slug))
        gyro_tools.CalibrationResult.figures(result, None)
    fig = figures["vg941-3d.png"]
    assert title(fig).startswith("Fig. 34 (redrawn)")
    marks = labelled(fig, "§3.6: > 40 °/s")
    assert len(marks) == 3                                             # on each axis's uncompensated panel
    assert list(np.abs(marks[0].get_ydata())) == [40.0] * 4 and list(np.abs(marks[0].get_xdata())) == [400.0] * 4
    assert_legends_off_the_data(fig)
    fig = figures["enc-03j.png"]
    assert title(fig).startswith("cf. Fig. 34") and not labelled(fig, "§3.6")
