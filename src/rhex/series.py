"""Runs of True in a boolean time series (a toe on the ground, a robot in the air), as row intervals."""

from __future__ import annotations

import numpy as np


def intervals(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, stop) index pairs of the runs of True in a boolean series (stop exclusive)."""
    edges = np.flatnonzero(np.diff(np.r_[0, np.asarray(mask).astype(np.int8), 0]))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist()))


def merge_gaps(mask: np.ndarray, min_gap: int) -> list[tuple[int, int]]:
    """(start, stop) runs of True with the gaps between them shorter than ``min_gap`` rows merged
    (contact flicker, a toe chattering on the floor)."""
    merged: list[tuple[int, int]] = []
    for a, b in intervals(mask):
        if merged and a - merged[-1][1] < min_gap:
            merged[-1] = (merged[-1][0], b)
        else:
            merged.append((a, b))
    return merged
