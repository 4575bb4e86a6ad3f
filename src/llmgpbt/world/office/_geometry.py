"""Numbers of the office benchmark: poses, cube positions, speed (docs/office-world.md).

The build reads the tables of this module without importing the package
(setup.py writes them into the C engine's header ``_tables.h``): keep them
literals, or built from literals of this module.
"""

from __future__ import annotations

from dataclasses import dataclass

SPAWN = (2.40, -11.0)
PICK_POSES = ((-1.148, -6.1), (-2.32, -10.52), (-0.54, -0.545))
PLACE_POSE = (2.6009, -1.7615)
INITIAL_ESTIMATE = (-0.03343, -0.0321)
CUBE_SPAWNS = (
    (-1.13053, -6.65365, 0.8625),
    (-2.32, -11.07, 0.865),
    (-1.086, -0.545, 0.866),
)
CUBE_GOAL = (3.1509, -1.7615, 0.8625)
RANDOM_POSES = ((-2.0, -9.0), (-4.0, -9.0), (2.0, 7.0), (-4.0, 0.0), (-3.0, -5.0), (3.0, -10.0), (-4.0, -12.0), (-3.0, -2.0), (4.0, 1.0))
ORIGIN = (0.0, 0.0)
SPEED = 0.3
SAFE_EXTRA_PATH = 15.0
PICK_REACH = 0.8

#: move skill name -> (target pose, safe)
MOVES: dict[str, tuple[tuple[float, float], bool]] = {
    "move_pick0": (PICK_POSES[0], False),
    "move_pick1": (PICK_POSES[1], False),
    "move_pick2": (PICK_POSES[2], False),
    "move_place": (PLACE_POSE, False),
    "move_pick_s": (PICK_POSES[0], True),
    "move_place_s": (PLACE_POSE, True),
    **{f"move_rand_{i + 1}": (p, False) for i, p in enumerate(RANDOM_POSES)},
    "move_spawn": (SPAWN, False),
    "move_origin": (ORIGIN, False),
}

#: arm skill name -> arm configuration
ARM_SKILLS = {"tuck": "Tucked", "stretch": "Stretched", "all_up": "Up", "all_down": "Down"}


@dataclass(frozen=True)
class FailureProfile:
    """Failure probabilities of the skills (the paper's Table 3 columns)."""

    p_loc: float = 0.0
    p_pick: float = 0.0
    p_place: float = 0.0
    p_drop: float = 0.0
    p_lost: float = 0.0

    @property
    def deterministic(self) -> bool:
        """No failure can happen: every failure draw is skipped."""
        return not any((self.p_loc, self.p_pick, self.p_place, self.p_drop, self.p_lost))

    def as_tuple(self) -> tuple[float, float, float, float, float]:
        return (self.p_loc, self.p_pick, self.p_place, self.p_drop, self.p_lost)


PROFILES = {
    "deterministic": FailureProfile(),
    "stochastic-1": FailureProfile(p_drop=0.05, p_lost=0.1),
    "stochastic-2": FailureProfile(p_loc=0.2, p_pick=0.2, p_place=0.1, p_drop=0.05, p_lost=0.1),
    "stochastic-3": FailureProfile(p_loc=0.3, p_pick=0.4, p_place=0.2, p_drop=0.1, p_lost=0.2),
}
