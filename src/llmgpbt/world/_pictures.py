"""Drawing helpers for worlds' pictures (matplotlib, headless): each world draws itself."""

from __future__ import annotations

import io
from typing import Any

from ..bt import SkillCatalogue

__all__ = ["figure_png", "pyplot", "skills_picture"]


def pyplot() -> Any:
    """``matplotlib.pyplot`` on a non-interactive backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def figure_png(fig: Any) -> bytes:
    """The figure as PNG bytes; the figure is closed."""
    buf = io.BytesIO()
    try:
        fig.savefig(buf, format="png")
    finally:
        pyplot().close(fig)
    return buf.getvalue()


def skills_picture(name: str, catalogue: SkillCatalogue) -> bytes:
    """The generic picture of a world that draws nothing of its own: its skills, one per line."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, max(2.5, 0.28 * len(catalogue) + 1.2)), dpi=100)
    ax.axis("off")
    ax.set_title(f"world {name}: skills", fontsize=11)
    for i, s in enumerate(catalogue):
        y = 1 - (i + 1) / (len(catalogue) + 1)
        ax.text(0.01, y, ("(C) " if s.kind == "condition" else "[A] ") + s.name, fontsize=9, family="monospace",
                transform=ax.transAxes)
        ax.text(0.42, y, s.description[:60], fontsize=8, transform=ax.transAxes)
    return figure_png(fig)
