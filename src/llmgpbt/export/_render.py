"""Pictures: a tree (SVG by hand, PNG with matplotlib); a world's top view is drawn by the world.

Node shapes as in the behaviour-tree literature: a box with ``→`` for a
sequence, ``?`` for a fallback, ``⇉z`` for a parallel, an ellipse for a
condition, a rectangle for an action.  The layout is a simple tidy tree:
leaves side by side in order, a parent centred over its children.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from typing import Any, Sequence as Seq
from xml.sax.saxutils import escape

from .._errors import ConfigError
from ..bt import Action, Condition, Fallback, Node, Sequence

__all__ = ["render_tree_svg", "render_tree_png", "render_world_png", "tree_layout"]

_CHAR_W = 7.2  # px per character at 12 px font
_LEAF_H = 28
_CTRL = 30
_GAP_X = 14
_GAP_Y = 46
_COLOURS = {"action": "#dff0d8", "condition": "#fcf8e3", "control": "#d9edf7"}


@dataclass
class _Box:
    node: Node
    kind: str  # action | condition | control
    label: str
    w: float
    h: float
    x: float = 0.0  # centre
    y: float = 0.0  # top
    parent: int = -1


def _label(n: Node) -> tuple[str, str]:
    if isinstance(n, Action):
        return "action", n.name
    if isinstance(n, Condition):
        return "condition", n.name
    if isinstance(n, Sequence):
        return "control", "→"
    if isinstance(n, Fallback):
        return "control", "?"
    return "control", f"⇉{n.threshold}"


def tree_layout(tree: "Node | str | Seq[str]") -> tuple[list[_Box], float, float]:
    """Boxes (prefix order, with parent index), total width and height in px."""
    from ._btcpp import as_node

    boxes: list[_Box] = []

    def place(n: Node, depth: int, left: float, parent: int) -> float:
        kind, label = _label(n)
        if kind == "control":
            w, h = _CTRL + (8 if len(label) > 1 else 0), _CTRL
        else:
            w, h = len(label) * _CHAR_W + (26 if kind == "condition" else 16), _LEAF_H
        i = len(boxes)
        boxes.append(_Box(n, kind, label, w, h, y=10 + depth * (_CTRL + _GAP_Y), parent=parent))
        if kind != "control":
            boxes[i].x = left + w / 2
            return left + w
        x = left
        first = None
        for c in n.children:  # type: ignore[union-attr]
            j = len(boxes)
            first = j if first is None else first
            x = place(c, depth + 1, x, i) + _GAP_X
        x -= _GAP_X
        kids = [b for b in boxes[first:] if b.parent == i]
        centre = (kids[0].x + kids[-1].x) / 2
        if centre - w / 2 < left:  # parent wider than its children: shift the subtree
            shift = left + w / 2 - centre
            for b in boxes[first:]:
                b.x += shift
            centre += shift
            x += shift
        boxes[i].x = centre
        return max(x, centre + w / 2)

    width = place(as_node(tree), 0, 10, -1) + 10
    height = max(b.y + b.h for b in boxes) + 10
    return boxes, width, height


def render_tree_svg(tree: "Node | str | Seq[str]") -> str:
    """The tree as a standalone SVG document (no external tools)."""
    boxes, width, height = tree_layout(tree)
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0f}" height="{height:.0f}" '
           f'viewBox="0 0 {width:.0f} {height:.0f}" font-family="Helvetica, Arial, sans-serif" font-size="12">',
           '<rect width="100%" height="100%" fill="white"/>']
    for b in boxes:
        if b.parent >= 0:
            p = boxes[b.parent]
            out.append(f'<line x1="{p.x:.1f}" y1="{p.y + p.h:.1f}" x2="{b.x:.1f}" y2="{b.y:.1f}" stroke="#555"/>')
    for b in boxes:
        fill = _COLOURS[b.kind]
        x0 = b.x - b.w / 2
        if b.kind == "condition":
            out.append(f'<ellipse class="condition" cx="{b.x:.1f}" cy="{b.y + b.h / 2:.1f}" rx="{b.w / 2:.1f}" '
                       f'ry="{b.h / 2:.1f}" fill="{fill}" stroke="#8a6d3b"/>')
        elif b.kind == "action":
            out.append(f'<rect class="action" x="{x0:.1f}" y="{b.y:.1f}" width="{b.w:.1f}" height="{b.h:.1f}" '
                       f'fill="{fill}" stroke="#3c763d"/>')
        else:
            out.append(f'<rect class="control" x="{x0:.1f}" y="{b.y:.1f}" width="{b.w:.1f}" height="{b.h:.1f}" '
                       f'fill="{fill}" stroke="#31708f" stroke-width="1.5"/>')
        size = ' font-size="16" font-weight="bold"' if b.kind == "control" else ""
        out.append(f'<text x="{b.x:.1f}" y="{b.y + b.h / 2:.1f}" text-anchor="middle" dominant-baseline="central"'
                   f'{size}>{escape(b.label)}</text>')
    out.append("</svg>")
    return "\n".join(out) + "\n"


def _figure_png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    import matplotlib.pyplot as plt

    plt.close(fig)
    return buf.getvalue()


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def render_tree_png(tree: "Node | str | Seq[str]", dpi: int = 100) -> bytes:
    """The tree as PNG bytes (matplotlib, same layout as the SVG)."""
    from matplotlib.patches import Ellipse, Rectangle

    plt = _plt()
    boxes, width, height = tree_layout(tree)
    fig = plt.figure(figsize=(width / 100, height / 100), dpi=dpi)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, width)
    ax.set_ylim(height, 0)
    ax.axis("off")
    for b in boxes:
        if b.parent >= 0:
            p = boxes[b.parent]
            ax.plot([p.x, b.x], [p.y + p.h, b.y], color="#555", lw=0.8, zorder=1)
    for b in boxes:
        fill = _COLOURS[b.kind]
        if b.kind == "condition":
            ax.add_patch(Ellipse((b.x, b.y + b.h / 2), b.w, b.h, facecolor=fill, edgecolor="#8a6d3b", zorder=2))
        else:
            ax.add_patch(Rectangle((b.x - b.w / 2, b.y), b.w, b.h, facecolor=fill, zorder=2,
                                   edgecolor="#31708f" if b.kind == "control" else "#3c763d"))
        ax.text(b.x, b.y + b.h / 2, b.label, ha="center", va="center", zorder=3,
                fontsize=12 if b.kind == "control" else 8.5, fontweight="bold" if b.kind == "control" else "normal")
    return _figure_png(fig)


# -- worlds ----------------------------------------------------------------------

def render_world_png(world: Any) -> bytes:
    """A top-view picture of ``world`` as PNG bytes (the environment image of the LLM prompt).

    Every world draws itself (``World.render_top_view``; the default lists its skills).
    """
    data = world.render_top_view()
    if not isinstance(data, (bytes, bytearray)) or bytes(data[:8]) != b"\x89PNG\r\n\x1a\n":
        raise ConfigError(f"world {world.name!r}: render_top_view() must return PNG bytes, "
                          f"not {type(data).__name__}")
    return bytes(data)
