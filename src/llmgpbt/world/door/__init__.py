"""The door world: a second example world (not pick-and-place), written with SkillWorld."""

from ._world import DOOR_PROFILES, DOOR_WEIGHTS, PLACES, SKILL_SETS, DoorWorld

__all__ = ["DOOR_PROFILES", "DOOR_WEIGHTS", "DoorWorld", "PLACES", "SKILL_SETS"]
