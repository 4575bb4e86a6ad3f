"""The experiments' figure: mean best fitness of each arm against episodes, the whole run and a zoom."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Sequence

import numpy as np

from .._io import atomic_write
from ._stats import Curve, mean_curve

__all__ = ["plot_arms"]


def plot_arms(path: Path, title: str, arms: Sequence[tuple[str, Sequence[Curve]]], threshold: float, *,
              log: bool = False, thresholds: Sequence[float] = ()) -> None:
    """Mean best fitness against episodes with an IQR band: the whole run, and a zoom near the optimum.

    ``log``: episodes on a log axis (the runs of a refinement search are
    orders of magnitude shorter than the paper's); ``thresholds``: further
    horizontal reference lines.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 7), dpi=120)
    FigureCanvasAgg(fig)
    full, zoom = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [1, 1.3]})
    lows = []
    for label, curves in arms:
        grid, mean, low, high = mean_curve(curves, log=log)
        for ax in (full, zoom):
            (line,) = ax.plot(grid, mean, label=f"{label} (n={len(curves)})")
            ax.fill_between(grid, low, high, color=line.get_color(), alpha=0.2, linewidth=0)
        lows.append(float(np.nanmin(mean)))
    for ax in (full, zoom):
        ax.axhline(threshold, color="grey", linestyle=":", linewidth=1, label=f"threshold {threshold}")
        for t in thresholds:
            ax.axhline(t, color="grey", linestyle="--", linewidth=0.8, label=f"threshold {t}")
        ax.grid(alpha=0.3)
        if log:
            ax.set_xscale("log")
    # the whole run, but not the -1000s of the first random trees; then the last few fitness points
    top = max([threshold, *thresholds])
    full.set_ylim(max(min(lows) - 10, -1000), top + 0.15 * (abs(top) + 10))
    zoom.set_ylim(threshold - max(10.0, 0.6 * abs(threshold)), top + max(1.0, 0.05 * abs(top)))
    full.set_title(title)
    full.set_ylabel("best fitness")
    zoom.set_ylabel("best fitness (near the optimum)")
    scale = "log scale, " if log else ""
    zoom.set_xlabel(f"episodes ({scale}simulations, filter included); mean over runs, band: IQR")
    zoom.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    atomic_write(path, buf.getvalue())
