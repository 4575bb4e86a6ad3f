"""Worlds (simulators) trees are evaluated in: the interface, the registry, the checker, the built-in worlds.

Everything a world author needs is importable from here (docs/worlds.md).
"""

from ._checker import WorldCheckError, WorldCheckWarning, check_goal_reachable, check_world
from ._declarative import DeclarativeWorld, load_world
from ._protocol import EpisodeResult, Reference, Run, World
from ._registry import make_world, register_world, world_names, world_summary
from ._skillworld import SkillWorld
from ._yaml import catalogue_from_yaml, catalogue_to_yaml, load_catalogue

__all__ = ["DeclarativeWorld", "EpisodeResult", "Reference", "Run", "SkillWorld", "World", "WorldCheckError",
           "WorldCheckWarning", "catalogue_from_yaml", "catalogue_to_yaml", "check_goal_reachable", "check_world",
           "load_catalogue", "load_world", "make_world", "register_world", "world_names", "world_summary"]
