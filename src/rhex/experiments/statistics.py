"""The summary statistics the experiment tables report: mean, sample standard deviation, RMS."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import ArrayLike, NDArray


def mean_std(values: Iterable[float]) -> dict:
    """``{"mean", "std", "n"}`` of the finite values: the std is the sample one (ddof = 1), 0 for one
    value; NaN for none."""
    x = np.array([v for v in values if np.isfinite(v)], dtype=float)
    if x.size == 0:
        return {"mean": float("nan"), "std": float("nan"), "n": 0}
    return {"mean": float(x.mean()), "std": float(x.std(ddof=1)) if x.size > 1 else 0.0, "n": int(x.size)}


def rms(values: ArrayLike, axis: int | None = None) -> float | NDArray[np.float64]:
    """Root mean square (over ``axis``; all values if None, as a float); NaN for no values."""
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        return float("nan")
    out = np.sqrt(np.mean(np.square(x), axis=axis))
    return float(out) if axis is None else out
