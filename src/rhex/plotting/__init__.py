"""The package's figures (PNG), one module per subject; the only place that imports matplotlib.

Matplotlib is imported, on its file-only Agg backend, when the first figure is
drawn (:func:`pyplot`), so importing an experiment or a command does not load it.
"""

from __future__ import annotations

import functools
from pathlib import Path

from rhex import files


@functools.cache
def pyplot():
    """``matplotlib.pyplot`` on the non-interactive Agg backend (chosen once, on the first call)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: Path, dpi: int = 110) -> None:
    """Lay out, write (PNG, making the folder; atomically, see :mod:`rhex.files`) and close a figure."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.tight_layout()
        with files.atomic_open(path, "wb") as f:
            fig.savefig(f, dpi=dpi, format=path.suffix[1:].lower() or "png")
    finally:
        pyplot().close(fig)


def legend_below(ax, handles=None, labels=None, ncol: int = 4, below: float = 0.18) -> None:
    """The legend ``below`` (of the axes' height) under the axes, off the data and the axis label."""
    args = () if handles is None else (handles, labels)
    ax.legend(*args, loc="upper center", bbox_to_anchor=(0.5, -below), ncol=ncol, fontsize="small", frameon=False)
