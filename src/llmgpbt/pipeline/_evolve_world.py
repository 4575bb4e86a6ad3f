"""Glue from a world to the GP engine: a picklable ``evaluate(tokens, seed) -> float``.

The GP package never imports worlds; this adapter builds the world (in
each worker process, lazily) and scores one episode with eq. 1 through
:meth:`llmgpbt.fitness.Evaluator.score`.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from ..fitness import Evaluator, Weights
from ..gp import NodeSet
from ..world import make_world

__all__ = ["WorldFitness"]


class WorldFitness:
    """``fitness(tokens, seed) -> float``: one evaluation of ``tokens`` in the world, seeded by ``seed``.

    Built from a world name and its options so it can be pickled to worker
    processes (each builds its own world).
    """

    def __init__(self, world: str, options: Mapping[str, Any] | None = None,
                 weights: Mapping[str, float] | None = None, episodes: int = 1) -> None:
        self.world_name = world
        self.world_options = dict(options or {})
        self.weight_overrides = dict(weights or {})
        self.episodes = episodes
        self._setup()  # errors (unknown world, profile...) now, before any work

    def _setup(self) -> None:
        world = make_world(self.world_name, **self.world_options)
        self.world: Any = world
        self.weights = Weights.of(world, **self.weight_overrides)
        self.evaluator = Evaluator(world, self.weights, self.episodes)
        self._score = self.evaluator.score

    @property
    def nodes(self) -> NodeSet:
        return NodeSet.of(self.world.catalogue)

    def __getstate__(self) -> dict:
        return {"world_name": self.world_name, "world_options": self.world_options,
                "weight_overrides": self.weight_overrides, "episodes": self.episodes}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._setup()

    def __call__(self, tokens: Sequence[str], seed: int) -> float:
        return self._score(tokens, seed)[0]

    def score(self, tokens: Sequence[str], seed: int) -> tuple[float, bool]:
        """(fitness, completed) of the same evaluation."""
        return self._score(tokens, seed)

    def completes(self, tokens: Sequence[str]) -> bool:
        """Whether ``tokens`` does the task (in the episode of seed 0): the refinement search of ``plan``,
        ``llmgpbt evolve`` and the experiments counts as converged only on such a best tree
        (``RunOptions.patience_if``)."""
        return self._score(tokens, 0)[1]
