"""The world interface: what the GP, the LLM filter, the CLI and the pictures need of a world.

A world subclasses :class:`World` (or :class:`SkillWorld`, which implements
the episode loop) and gets a documented default for every optional member;
nothing in the package probes a world with ``getattr``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Protocol, Sequence, runtime_checkable

import numpy as np

from ..bt import SkillCatalogue

__all__ = ["EpisodeResult", "Reference", "Run", "World"]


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


@dataclass(frozen=True)
class Reference:
    """How good a result is in a world: what a summary prints next to a fitness.

    ``best_fitness`` is the best fitness known (None when there is none);
    ``trees`` are named reference trees in compact text, e.g.
    ``(("optimum", "f( task_done? ... )"),)``; ``source`` says where the
    figure comes from.
    """

    best_fitness: float | None = None
    trees: tuple[tuple[str, str], ...] = ()
    source: str = ""

    def tree(self, name: str) -> str:
        """The reference tree called ``name`` (KeyError naming the known ones)."""
        for n, text in self.trees:
            if n == name:
                return text
        raise KeyError(f"no reference tree {name!r}; known: {', '.join(n for n, _ in self.trees) or 'none'}")


@runtime_checkable
class World(Protocol):
    """A simulator a behaviour tree can be evaluated in (docs/worlds.md).

    To implement: ``name``, ``catalogue`` (a :class:`llmgpbt.bt.SkillCatalogue`),
    ``options`` (a mapping), ``run_episode(tokens, rng)`` drawing all its
    randomness from ``rng`` (the same generator state gives the same
    episode) and ``default_weights()`` (see :class:`llmgpbt.fitness.Weights`).

    Subclass it to get the defaults of the rest: ``default_task`` None (no
    task of its own), ``robot_description`` None (the prompt says "a robot"),
    ``known_nodes`` the catalogue's names, ``run_seeded`` an episode from
    ``numpy.random.default_rng(seed)``, ``render_top_view`` a picture listing
    the skills, ``reference()`` nothing known.
    """

    name: str
    catalogue: SkillCatalogue
    options: Mapping[str, Any]
    #: the world's own task in plain language, used when the user gives none
    default_task: str | None = None
    #: completes the prompt's "You are the task planner of ..."
    robot_description: str | None = None

    def run_episode(self, tokens: Sequence[str], rng: np.random.Generator) -> EpisodeResult: ...

    def default_weights(self) -> Mapping[str, Any]: ...

    @property
    def known_nodes(self) -> frozenset[str]:
        """Every node this world can simulate (may be wider than the catalogue offered to planners)."""
        return frozenset(self.catalogue.names)

    def run_seeded(self, tokens: Sequence[str], seed: int) -> EpisodeResult:
        """One episode from an integer seed: the fast path of the GP and the filter.

        Default: ``run_episode(tokens, numpy.random.default_rng(seed))``; a world
        may seed its own stream directly (it must stay a pure function of ``seed``).
        """
        return self.run_episode(tokens, np.random.default_rng(seed))

    def render_top_view(self) -> bytes:
        """A PNG picture of the world for the LLM prompt; default: its skills listed."""
        from ._pictures import skills_picture

        return skills_picture(self.name, self.catalogue)

    def reference(self) -> Reference:
        """The best known fitness and reference trees; default: nothing known."""
        return Reference()
