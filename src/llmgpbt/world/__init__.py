"""Worlds (simulators) trees are evaluated in: the protocol, the registry, the office world."""

from ._protocol import EpisodeResult, Run, World
from ._registry import WorldCheckError, check_world, make_world, register_world, world_names, world_summary
from ._skillworld import SkillWorld
from ._yaml import load_catalogue

__all__ = ["EpisodeResult", "Run", "SkillWorld", "World", "WorldCheckError", "check_world", "load_catalogue",
           "make_world", "register_world", "world_names", "world_summary"]
