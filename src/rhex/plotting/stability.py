"""The stability analysis's figures (PNG): multipliers on the unit circle, basin slices, hops to failure."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from rhex.plotting import pyplot, save_figure

# how each section coordinate is shown: a factor from SI and the unit
SHOWN = {"height": (100.0, "cm"), "forward_speed": (1.0, "m/s"), "lateral_speed": (1.0, "m/s"),
         "roll": (math.degrees(1.0), "deg"), "pitch": (math.degrees(1.0), "deg"),
         "roll_rate": (math.degrees(1.0), "deg/s"), "pitch_rate": (math.degrees(1.0), "deg/s"),
         "yaw_rate": (math.degrees(1.0), "deg/s")}


def unit_circle(multipliers: list[dict], second: list[dict], path: Path, title: str) -> None:
    """PNG: the Floquet multipliers in the complex plane with the unit circle (filled: the fit at steps h; hollow:
    at 2h, the convergence check), each listed with its direction under the axes."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.0, 7.0))
    angle = np.linspace(0.0, 2.0 * math.pi, 361)
    ax.plot(np.cos(angle), np.sin(angle), color="0.5", lw=1.0, label="|lambda| = 1")
    for i, m in enumerate(multipliers):
        ax.plot(m["re"], m["im"], "o", color=f"C{i % 10}",
                label=f"{m['re']:+.2f}{m['im']:+.2f}i: |lambda| {m['abs']:.2f}, {m['direction']}")
    ax.plot([m["re"] for m in second], [m["im"] for m in second], "o", mfc="none", color="k", label="the fit at 2h")
    reach = max([1.2] + [1.1 * m["abs"] for m in multipliers + second])
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-reach, reach)
    ax.set_aspect("equal")
    ax.axhline(0.0, color="0.85", lw=0.8)
    ax.axvline(0.0, color="0.85", lw=0.8)
    ax.set_xlabel("Re lambda")
    ax.set_ylabel("Im lambda")
    ax.set_title(title, fontsize=9)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, frameon=False, fontsize=8)
    save_figure(fig, path)


def basin_slices(basin: dict, path: Path) -> None:
    """PNG: each slice's grid of kicks from the fixed point: success, failure, infeasible (a toe in the ground)."""
    plt = pyplot()
    slices = basin["slices"]
    fig, axes = plt.subplots(1, len(slices), figsize=(5.0 * len(slices), 4.8), squeeze=False)
    for ax, entry in zip(axes[0], slices):
        fx, ux = SHOWN[entry["x"]]
        fy, uy = SHOWN[entry["y"]]
        for kind, colour, marker in (("success", "C2", "o"), ("failure", "C3", "x"), ("infeasible", "0.6", ".")):
            chosen = [p for p in entry["points"] if _kind(p) == kind]
            ax.scatter([p["dx"] * fx for p in chosen], [p["dy"] * fy for p in chosen], c=colour, marker=marker,
                       label=kind)
        ax.plot(0.0, 0.0, "k+", ms=14, label="fixed point")
        ax.set_xlabel(f"{entry['x']} kick ({ux})")
        ax.set_ylabel(f"{entry['y']} kick ({uy})")
        shown = "-" if entry["fraction"] is None else f"{entry['fraction']:.2f}"
        ax.set_title(f"basin fraction {shown}", fontsize=10)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=4, frameon=False, fontsize=8)
    save_figure(fig, path)


def _kind(point: dict) -> str:
    return "infeasible" if not point["feasible"] else "success" if point["success"] else "failure"


def hops_figure(rows: list[dict], path: Path) -> None:
    """PNG: mean hops to failure per rough ground (runs that pronked to the end counted at the end)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    labels = [f"{r['rough_cm']:g} cm" for r in rows]
    ax.bar(labels, [r["mean"] for r in rows], color="C0")
    for i, r in enumerate(rows):
        ax.annotate(f"{r['censored']}/{r['runs']} to the end", (i, r["mean"]), textcoords="offset points",
                    xytext=(0, 3), ha="center", fontsize=8)
    ax.set_xlabel("rough ground, RMS height")
    ax.set_ylabel("mean hops to failure")
    ax.set_title("Hops to failure on rough ground", fontsize=10)
    save_figure(fig, path)
