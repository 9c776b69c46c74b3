"""Pitch figures (PNG; degrees, + nose down): the drop trials of §5.4 (Fig. 53-58) and the pronks of §5.5."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from rhex.plotting import legend_below, pyplot, save_figure

if TYPE_CHECKING:
    from rhex.experiments.pitch_drop import Trial


def _legend(trial: Trial) -> str:
    if trial.method == "kinematic":
        return f"N = {trial.command:+g} N*m (thesis {-trial.command + 0.0:+g})"
    return f"plane {math.degrees(trial.command):+g} deg"


def plot_trial(trial: Trial, path: Path, *, reproduces: str | None = None) -> None:
    """Fig. 53-58: pitch and pitch rate (deg, deg/s; + nose down) against time after touchdown, the stance
    (true contact) shaded, the kinematic method's torque window marked; ``reproduces``: the thesis figure of
    this command, for the title (none: the method's figures are cited)."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5.6))
    _draw(axes, trial, "k", name="ours")
    log = trial.log
    on = log.contact().any(axis=1)
    t = log.time - trial.touchdown
    for ax in axes:
        ax.fill_between(t, 0, 1, where=on, transform=ax.get_xaxis_transform(), color="0.9", lw=0, label="stance")
        if trial.method == "kinematic" and trial.controller.stance_start is not None:
            start = trial.controller.stance_start - trial.touchdown
            ax.axvspan(start, start + trial.controller.window, fill=False, hatch="//", ec="tab:orange", lw=0,
                       label="torque window")
    legend_below(axes[1], ncol=3, below=0.32)
    cited = f"{reproduces} (redrawn)" if reproduces else _cited(trial.method)
    fig.suptitle(f"{cited}: {_method(trial.method)}, {_legend(trial)}")
    save_figure(fig, path)


def plot_overlay(trials: Sequence[Trial], path: Path) -> None:
    """Every command's pitch and pitch rate on one pair of axes, aligned at touchdown (cf. Fig. 53-58)."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5.6))
    for i, trial in enumerate(trials):
        _draw(axes, trial, f"C{i}", name=_legend(trial))
    legend_below(axes[1], ncol=min(len(trials), 3), below=0.32)
    fig.suptitle(f"{_cited(trials[0].method)}: {_method(trials[0].method)}, every command")
    save_figure(fig, path)


def _method(method: str) -> str:
    return "kinematic pitch control" if method == "kinematic" else "touchdown plane control"


def _cited(method: str) -> str:
    """The thesis figures of ``method`` (§5.4): Fig. 53-55 kinematic, Fig. 56-58 touchdown plane."""
    return f"cf. Fig. {'53-55' if method == 'kinematic' else '56-58'}"


def _draw(axes, trial: Trial, colour: str, name: str | None = None) -> None:
    pose = trial.log.body_pose()
    t = trial.log.time - trial.touchdown
    axes[0].plot(t, np.degrees(pose["pitch_rad"]), color=colour, label=name)
    axes[1].plot(t, np.degrees(pose["pitch_rate_radps"]), color=colour, label=name)
    if trial.liftoff is not None:
        for ax in axes:
            ax.axvline(trial.liftoff - trial.touchdown, color=colour, ls=":", lw=0.8)
    axes[0].set_ylabel("pitch (deg, + nose down)")
    axes[1].set_ylabel("pitch rate (deg/s)")
    axes[1].set_xlabel("time after touchdown (s); dotted: liftoff")


def plot_pitch(examples: dict, path: Path, title: str) -> None:
    """Run 1 of each method: true pitch (solid) and the gyro's estimate (dashed) against time, + nose down."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 4))
    for i, (method, (log, ctl)) in enumerate(examples.items()):
        estimate = np.degrees([h[1] for h in ctl.history])
        ax.plot(log.time, np.degrees(log.body_pose()["pitch_rad"]), color=f"C{i}", lw=0.9, label=f"{method}: true")
        ax.plot(log.time, estimate, color=f"C{i}", lw=0.9, ls="--", label=f"{method}: gyro estimate")
        ax.axvline(ctl.start_time, color=f"C{i}", lw=0.6, ls=":")
    ax.set_xlabel("time (s); dotted: pronk start")
    ax.set_ylabel("pitch (deg, + nose down)")
    ax.set_title(title, fontsize="medium")
    ax.legend(fontsize="x-small", ncol=2, loc="best")
    save_figure(fig, path)
