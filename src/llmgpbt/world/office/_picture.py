"""The office world's top view (the environment image of the LLM prompt)."""

from __future__ import annotations

from .._pictures import figure_png, pyplot
from ._geometry import CUBE_GOAL, CUBE_SPAWNS, PICK_POSES, PLACE_POSE, RANDOM_POSES, SPAWN

__all__ = ["office_top_view"]


def _tables_and_poses(ax) -> None:
    from matplotlib.patches import Rectangle

    for k, (x, y, _z) in enumerate(list(CUBE_SPAWNS) + [CUBE_GOAL]):
        ax.add_patch(Rectangle((x - 0.4, y - 0.4), 0.8, 0.8, facecolor="#c8a97e", edgecolor="#6b4f2a"))
        ax.text(x, y + 0.55, "place table" if k == 3 else f"pick table {k}", ha="center", fontsize=8)
    for k, (x, y) in enumerate(PICK_POSES):
        ax.plot(x, y, "rx", ms=9, mew=2)
        ax.text(x + 0.25, y - 0.35, f"pick pose {k}", fontsize=7, color="red")
    ax.plot(*PLACE_POSE, "rx", ms=9, mew=2)
    ax.text(PLACE_POSE[0] - 0.2, PLACE_POSE[1] - 0.5, "place pose", fontsize=7, color="red", ha="right")
    for i, (x, y) in enumerate(RANDOM_POSES):
        ax.plot(x, y, ".", color="#999")
        ax.text(x + 0.15, y + 0.15, f"w{i + 1}", fontsize=6, color="#777")
    ax.plot(*SPAWN, marker="^", color="#1f77b4", ms=12)
    ax.text(SPAWN[0] + 0.3, SPAWN[1], "robot", fontsize=8, color="#1f77b4")


def office_top_view(scenario: int) -> bytes:
    """PNG bytes of the office seen from above, with the cubes of ``scenario``."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 8), dpi=100)
    _tables_and_poses(ax)
    cubes = CUBE_SPAWNS[:1] if scenario == 1 else CUBE_SPAWNS
    if scenario == 2:
        ax.text(0.0, 8.3, "the cube is on one of the pick tables (unknown which)", ha="center", fontsize=8)
        for (x, y, _z) in cubes:
            ax.plot(x, y, "s", color="#2ca02c", ms=6, alpha=0.45)
    else:
        for (x, y, _z) in cubes:
            ax.plot(x, y, "s", color="#2ca02c", ms=7)
    ax.plot(CUBE_GOAL[0], CUBE_GOAL[1], "*", color="#d62728", ms=12)
    ax.set_xlim(-5.5, 5.5)
    ax.set_ylim(-13, 9)
    ax.set_aspect("equal")
    ax.grid(alpha=0.25)
    ax.set_title(f"office world, scenario {scenario}: top view (m)", fontsize=10)
    fig.tight_layout()
    return figure_png(fig)
