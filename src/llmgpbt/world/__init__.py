"""Worlds (simulators) trees are evaluated in: the protocol, the registry, the office world."""

from ._protocol import EpisodeResult, Run, World
from ._registry import make_world, register_world, world_names

__all__ = ["EpisodeResult", "Run", "World", "make_world", "register_world", "world_names"]
