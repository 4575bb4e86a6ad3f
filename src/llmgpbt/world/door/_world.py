"""The door world: get into a room through a (maybe locked) door and close it behind you.

A second, deliberately small world that is not pick-and-place: the robot
stands in a corridor; the room's door is closed (scenario 1) or also
locked, with the key on a rack in the corridor (scenario 2).  Stochastic
profiles make driving slip, the key jam and the door stick.  Optimal trees
(deterministic): scenario 1, 7 nodes
``f( task_done? s( go_to_door open_door pass_door close_door ) )``;
scenario 2, 9 nodes ``f( task_done? s( fetch_key go_to_door unlock_door
open_door pass_door close_door ) )``.
"""

from __future__ import annotations

import math
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from ..._errors import ConfigError, UnknownNameError
from .._pictures import figure_png, pyplot
from .._protocol import Reference
from .._skillworld import SkillWorld
from .._yaml import load_catalogue

__all__ = ["DoorWorld", "DOOR_WEIGHTS", "DOOR_PROFILES", "PLACES"]

#: x, y of the places (m)
PLACES: Mapping[str, tuple[float, float]] = MappingProxyType(
    {"start": (0.0, 0.0), "rack": (-3.0, 2.0), "door": (4.0, 0.0), "room": (7.0, 0.0)})
SPEED = 0.5  # m/s

#: failure probabilities: slip (go_to_door), jam (unlock_door), stick (open_door)
DOOR_PROFILES: Mapping[str, Mapping[str, float]] = MappingProxyType({
    "deterministic": MappingProxyType({"p_slip": 0.0, "p_jam": 0.0, "p_stick": 0.0}),
    "stochastic": MappingProxyType({"p_slip": 0.1, "p_jam": 0.2, "p_stick": 0.2}),
    "hard": MappingProxyType({"p_slip": 0.3, "p_jam": 0.4, "p_stick": 0.4}),
})

DOOR_WEIGHTS: Mapping[str, Any] = MappingProxyType({
    "nodes": 0.5,
    "terms": {"goal_dist": (10.0, 2), "door_open": (20.0, 1), "elapsed": (0.1, 1), "failures": (0.0, 1)},
    "incomplete": 300.0,
    "incomplete_rewards": {"in_room": -100.0},
})

_CATALOGUE_FILE = Path(__file__).with_name("catalogue.yaml")
_MINIMAL = {
    1: ["go_to_door", "open_door", "pass_door", "close_door", "task_done?", "in_room?", "at_door?", "door_open?"],
    2: ["go_to_door", "fetch_key", "unlock_door", "open_door", "pass_door", "close_door", "task_done?", "in_room?",
        "at_door?", "door_open?", "door_locked?", "have_key?"],
}
SKILL_SETS = ("minimal", "all")
#: scenario -> (fitness, tree) of the deterministic optimum
_OPTIMA = {
    1: (-5.5, "f( task_done? s( go_to_door open_door pass_door close_door ) )"),
    2: (-8.477132232948902, "f( task_done? s( fetch_key go_to_door unlock_door open_door pass_door close_door ) )"),
}


def _dist(a: tuple[float, float], b: tuple[float, float]) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


class DoorWorld(SkillWorld):
    """Get into a room through a closed (1) or locked (2) door and close it behind you.

    ``DoorWorld(scenario=1|2, profile="deterministic"|"stochastic"|"hard", skills="minimal"|"all")``.
    """

    name = "door"
    robot_description = "a mobile robot with one gripper in a corridor outside a room"

    def __init__(self, scenario: int = 1, profile: str = "deterministic", skills: str = "minimal") -> None:
        try:
            scenario = int(scenario)
        except (TypeError, ValueError):
            scenario = -1
        if scenario not in _MINIMAL:
            raise ConfigError(f"door world: scenario must be 1 (closed door) or 2 (locked door), not {scenario!r}")
        if profile not in DOOR_PROFILES:
            raise UnknownNameError("door failure profile", profile, DOOR_PROFILES)
        if skills not in SKILL_SETS:
            raise UnknownNameError("door skill set", skills, SKILL_SETS)
        full = load_catalogue(_CATALOGUE_FILE)
        self.catalogue = full if skills == "all" else full.subset(_MINIMAL[scenario])
        super().__init__(scenario=scenario, profile=profile, skills=skills)
        self.scenario = scenario
        self.p = dict(DOOR_PROFILES[profile])

    def default_weights(self) -> Mapping[str, Any]:
        return DOOR_WEIGHTS

    @property
    def default_task(self) -> str:
        if self.scenario == 2:
            return "The door of the room is locked. Get into the room and close the door behind you."
        return "Get into the room and close the door behind you."

    def reference(self) -> Reference:
        """The deterministic optimum of the scenario (docs/worlds.md)."""
        best, tree = _OPTIMA[self.scenario]
        return Reference(best, (("optimum", tree),), "the optimal tree of the deterministic profile")

    # -- episode -------------------------------------------------------------
    def reset(self, rng: np.random.Generator) -> None:
        self.pos = "start"
        self.have_key_ = False
        self.locked = self.scenario == 2
        self.open = False
        self.elapsed = 0.0
        self.failures = 0

    def _drive(self, to: str) -> None:
        self.elapsed += _dist(PLACES[self.pos], PLACES[to]) / SPEED
        self.pos = to

    def terms(self) -> dict[str, float]:
        return {"goal_dist": _dist(PLACES[self.pos], PLACES["room"]), "door_open": float(self.open),
                "elapsed": self.elapsed, "failures": float(self.failures), "in_room": float(self.pos == "room")}

    def completed(self) -> bool:
        return self.pos == "room" and not self.open

    # -- actions -------------------------------------------------------------
    def go_to_door(self) -> bool:
        if self.pos == "room":
            return False  # the door is driven to from the corridor
        if self.pos != "door" and self.chance(self.p["p_slip"]):
            self.failures += 1
            self.elapsed += 3.0
            return False
        self._drive("door")
        return True

    def go_to_door_needed(self) -> bool:
        return self.pos in ("start", "rack")

    def fetch_key(self) -> bool:
        if self.pos == "room":
            return False
        self._drive("rack")
        self.elapsed += 2.0
        self.have_key_ = True
        return True

    def fetch_key_needed(self) -> bool:
        return not self.have_key_

    def unlock_door(self) -> bool:
        self.elapsed += 4.0
        if self.pos != "door" or not self.have_key_ or not self.locked:
            return not self.locked and self.pos == "door"
        if self.chance(self.p["p_jam"]):
            self.failures += 1
            return False
        self.locked = False
        return True

    def unlock_door_needed(self) -> bool:
        return self.locked

    def open_door(self) -> bool:
        self.elapsed += 3.0
        if self.open:
            return True
        if self.pos != "door" or self.locked:
            return False
        if self.chance(self.p["p_stick"]):
            self.failures += 1
            return False
        self.open = True
        return True

    def open_door_needed(self) -> bool:
        return not self.open

    def pass_door(self) -> bool:
        if self.pos == "room":
            return True
        if self.pos != "door" or not self.open:
            self.elapsed += 1.0
            return False
        self._drive("room")
        return True

    def pass_door_needed(self) -> bool:
        return self.pos != "room"

    def close_door(self) -> bool:
        self.elapsed += 3.0
        if not self.open:
            return True
        if self.pos not in ("door", "room"):
            return False
        self.open = False
        return True

    def close_door_needed(self) -> bool:
        return self.open

    def go_to_start(self) -> bool:
        if self.pos == "room":
            return False
        self._drive("start")
        return True

    def go_to_start_needed(self) -> bool:
        return self.pos != "start"

    def ring_bell(self) -> bool:
        self.elapsed += 1.0
        return True

    def wait(self) -> bool:
        self.elapsed += 1.0
        return True

    # -- conditions ----------------------------------------------------------
    def task_done(self) -> bool:
        return self.completed()

    def in_room(self) -> bool:
        return self.pos == "room"

    def at_door(self) -> bool:
        return self.pos == "door"

    def door_open(self) -> bool:
        return self.open

    def door_locked(self) -> bool:
        return self.locked

    def have_key(self) -> bool:
        return self.have_key_

    # -- picture -------------------------------------------------------------
    def render_top_view(self) -> bytes:
        from matplotlib.patches import Rectangle

        plt = pyplot()

        fig, ax = plt.subplots(figsize=(7, 3.2), dpi=100)
        ax.add_patch(Rectangle((-4.5, -1.5), 8.5, 4.5, facecolor="#eeeeee", edgecolor="#444"))
        ax.add_patch(Rectangle((4.0, -2.5), 5.0, 5.5, facecolor="#e6f2e6", edgecolor="#444"))
        locked = self.scenario == 2
        ax.plot([4.0, 4.0], [-0.8, 0.8], color="#b22222" if locked else "#8b5a2b", lw=6)
        ax.text(4.1, 1.0, "door (locked)" if locked else "door (closed)", fontsize=8)
        ax.text(-4.3, 2.6, "corridor", fontsize=9)
        ax.text(7.5, 2.6, "room", fontsize=9)
        if locked:
            ax.plot(*PLACES["rack"], "D", color="#daa520", ms=9)
            ax.text(PLACES["rack"][0] + 0.3, PLACES["rack"][1], "key rack", fontsize=8)
        ax.plot(*PLACES["start"], marker="^", color="#1f77b4", ms=12)
        ax.text(0.3, -0.4, "robot", fontsize=8, color="#1f77b4")
        ax.plot(*PLACES["room"], "*", color="#d62728", ms=13)
        ax.text(7.3, -0.4, "goal", fontsize=8, color="#d62728")
        ax.set_xlim(-5, 9.5)
        ax.set_ylim(-3, 3.5)
        ax.set_aspect("equal")
        ax.set_title(f"door world, scenario {self.scenario}: top view (m)", fontsize=10)
        fig.tight_layout()
        return figure_png(fig)
