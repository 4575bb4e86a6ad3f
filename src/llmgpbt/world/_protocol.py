"""The world protocol: what the GP, the LLM filter and the CLI need of a world."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Protocol, Sequence, runtime_checkable

import numpy as np

from ..bt import SkillCatalogue

__all__ = ["Run", "EpisodeResult", "World"]


@dataclass(frozen=True)
class Run:
    """One simulation of a tree: the raw terms read at its end."""

    terms: Mapping[str, float]
    completed: bool
    ticks: int


@dataclass(frozen=True)
class EpisodeResult:
    """One episode (one fitness evaluation): one run, or several (office scenario 2)."""

    runs: tuple[Run, ...]

    @property
    def completed(self) -> bool:
        return all(r.completed for r in self.runs)


@runtime_checkable
class World(Protocol):
    """A simulator a behaviour tree can be evaluated in.

    ``run_episode`` must draw all its randomness from ``rng``: the same
    generator state gives the same episode.  ``default_weights`` describes
    the cost (see :class:`llmgpbt.fitness.Weights`).
    """

    name: str
    catalogue: SkillCatalogue
    options: Mapping[str, Any]

    def run_episode(self, tokens: Sequence[str], rng: np.random.Generator) -> EpisodeResult: ...

    def default_weights(self) -> Mapping[str, Any]: ...

