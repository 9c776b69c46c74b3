"""A study's figures (PNG): its convergence, and the speed-versus-specific-resistance front of its feasible trials."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rhex.plotting import pyplot, save_figure


def convergence(trials: list[dict], path: Path, objective: str) -> None:
    """Each finished trial's objective (feasible as dots, infeasible as crosses at the penalty) and the best so far."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.0, 4.0))
    number = np.array([t["number"] for t in trials])
    value = np.array([t["objective"] for t in trials], dtype=float)
    ok = np.array([bool(t.get("feasible")) for t in trials])
    if ok.any():
        ax.plot(number[ok], value[ok], "o", ms=4, label="feasible trial")
        best = np.minimum.accumulate(np.where(ok, value, np.inf))
        shown = np.isfinite(best)
        ax.step(number[shown], best[shown], where="post", color="k", label="best so far")
    ax.set_xlabel("trial")
    ax.set_ylabel({"efficiency": "specific resistance", "speed": "- speed (m/s)",
                   "robustness": "- worst-case success rate"}[objective])
    ax.set_title(f"Convergence ({objective}): {int(ok.sum())} of {len(trials)} trials feasible")
    if ok.any():
        ax.legend(loc="upper right")
    save_figure(fig, path)


def pareto(trials: list[dict], path: Path, *, table6: dict, table7: dict) -> None:
    """Speed against specific resistance of every trial that succeeded on all its seeds, its Pareto front (faster
    and cheaper), and the thesis's Table 6 point and this model's Table 7 reproduction."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.0, 4.5))
    good = [t for t in trials if t.get("successes") == t.get("runs") and t.get("speed_mps") is not None]
    if good:
        v = np.array([t["speed_mps"] for t in good])
        e = np.array([t["specific_resistance"] for t in good])
        ax.plot(v, e, "o", ms=4, alpha=0.6, label="trials succeeding on every seed")
        order = np.argsort(-v)
        front, lowest = [], np.inf
        for i in order:                       # from the fastest down: each cheaper than every faster one
            if e[i] < lowest:
                front.append(i)
                lowest = e[i]
        ax.plot(v[front], e[front], "-o", color="C1", ms=7, mfc="none", label="Pareto front")
    ax.plot([table6["speed_mps"]], [table6["specific_resistance"]], "s", color="k", ms=8, label="Table 6 (thesis)")
    ax.plot([table7["speed_mps"]], [table7["specific_resistance"]], "^", color="C3", ms=8,
            label="Table 7 reproduced (speed trials)")
    ax.set_xlabel("mean speed (m/s)")
    ax.set_ylabel("specific resistance")
    ax.set_title("Speed and specific resistance of the trials")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    save_figure(fig, path)
