"""The one learning-curve plot: best fitness against episodes, as a PNG (matplotlib, headless).

Used by every writer of run folders (the GP records, ``plan``, the CLI,
the experiments), so a curve looks the same wherever it comes from.
"""

from __future__ import annotations

import io
import os
from typing import Any, Sequence

from ._io import atomic_write

__all__ = ["curve_png", "plot_curve"]

# early random trees score below -700: a y axis from them would flatten everything of interest
_ZOOM_FLOOR = -100.0


def curve_png(episodes: Sequence[float], best: Sequence[float], *, title: str = "", log_x: bool = False,
              marker: float | None = None, marker_label: str = "", xlabel: str = "episodes",
              ylabel: str = "best fitness", label: str = "") -> bytes:
    """Best fitness against episodes as a step curve, as PNG bytes.

    ``episodes``, ``best``: the curve's points.  ``log_x``: episodes on a log
    axis.  ``marker``: an episode count drawn as a vertical dotted line
    labelled ``marker_label`` (e.g. "end of LLM filter").  ``label``: the
    curve's legend entry.  When the curve starts far below -100 and ends
    above it, the y axis shows only the part above about -100.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.0), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    xs = [float(x) for x in episodes]
    ys = [float(y) for y in best]
    if log_x:  # a log axis cannot show episode 0
        xs = [max(x, 1.0) for x in xs]
    ax.step(xs, ys, where="post", lw=1.5, label=label or None)
    if marker is not None:
        ax.axvline(max(float(marker), 1.0) if log_x else float(marker), color="grey", linestyle=":",
                   linewidth=1, label=marker_label or None)
    if log_x:
        ax.set_xscale("log")
    finite = [y for y in ys if y > float("-inf")]
    if finite and min(finite) < _ZOOM_FLOOR < max(finite):
        ax.set_ylim(_ZOOM_FLOOR - 5, max(finite) + 2)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    if title:
        ax.set_title(title)
    if label or (marker is not None and marker_label):
        ax.legend(loc="lower right")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def plot_curve(path: "str | os.PathLike[str]", episodes: Sequence[float], best: Sequence[float],
               **options: Any) -> None:
    """:func:`curve_png` written to ``path`` atomically (same keyword options)."""
    atomic_write(path, curve_png(episodes, best, **options))
