"""Fitness: the paper's equation 1 over a world's episode terms."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Mapping, Sequence

import numpy as np

from .._errors import ConfigError
from ..world import EpisodeResult, World

__all__ = ["Weights", "FitnessResult", "Evaluator", "cost_of_run", "episode_fitness", "score_episode"]


@dataclass(frozen=True)
class Weights:
    """Cost weights: ``cost = nodes*n + sum(w * term**power) [+ incomplete + rewards]``.

    ``terms`` maps a term name to ``(weight, power)``; ``incomplete`` is
    added when the task is not completed, together with ``incomplete_rewards``
    (weight per unit of a term, e.g. -100 per placed cube).
    """

    nodes: float
    terms: Mapping[str, tuple[float, int]]
    incomplete: float = 0.0
    incomplete_rewards: Mapping[str, float] = field(default_factory=dict)

    @classmethod
    def of(cls, world: World, **overrides: float) -> "Weights":
        """The world's default weights, with single term weights replaced (``elapsed=0.2``, ``nodes=1``)."""
        spec = world.default_weights()
        nodes = float(spec["nodes"])
        terms = {k: (float(w), int(p)) for k, (w, p) in spec["terms"].items()}
        incomplete = float(spec.get("incomplete", 0.0))
        rewards = dict(spec.get("incomplete_rewards", {}))
        for key, value in overrides.items():
            if key == "nodes":
                nodes = float(value)
            elif key == "incomplete":
                incomplete = float(value)
            elif key in terms:
                terms[key] = (float(value), terms[key][1])
            elif key in rewards:
                rewards[key] = float(value)
            else:
                known = ["nodes", "incomplete", *terms, *rewards]
                raise ConfigError(f"unknown fitness weight {key!r}; known: {', '.join(known)}")
        return cls(nodes, MappingProxyType(terms), incomplete, MappingProxyType(rewards))

    def to_dict(self) -> dict[str, Any]:
        return {"nodes": self.nodes, "terms": {k: list(v) for k, v in self.terms.items()},
                "incomplete": self.incomplete, "incomplete_rewards": dict(self.incomplete_rewards)}


def cost_of_run(terms: Mapping[str, float], completed: bool, n_nodes: int, w: Weights) -> dict[str, float]:
    """The weighted cost contributions of one run (they sum to the cost)."""
    costs = {"nodes": w.nodes * n_nodes}
    for name, (weight, power) in w.terms.items():
        v = terms[name]
        costs[name] = weight * (v * v if power == 2 else v ** power)
    if not completed:
        costs["incomplete"] = w.incomplete
        for name, reward in w.incomplete_rewards.items():
            costs[name] = reward * terms[name]
    return costs


@dataclass(frozen=True)
class FitnessResult:
    """Fitness of a tree, averaged over ``episodes`` (and over the runs of each)."""

    fitness: float
    completed: bool
    costs: Mapping[str, float]
    terms: Mapping[str, float]
    episodes: int = 1
    fitness_std: float = 0.0
    completed_rate: float = 1.0

    def to_dict(self) -> dict[str, Any]:
        return {"fitness": self.fitness, "completed": self.completed, "completed_rate": self.completed_rate,
                "fitness_std": self.fitness_std, "episodes": self.episodes,
                "costs": dict(self.costs), "terms": dict(self.terms)}


def _mean_dicts(ds: Sequence[Mapping[str, float]]) -> dict[str, float]:
    if len(ds) == 1:  # the common case (one run, one episode): no averaging to do
        return dict(ds[0])
    keys: dict[str, None] = {}
    for d in ds:
        keys.update(dict.fromkeys(d))
    return {k: sum(d.get(k, 0.0) for d in ds) / len(ds) for k in keys}


def _run_cost(terms: Mapping[str, float], completed: bool, n_nodes: int, w: Weights) -> float:
    # the same sum as cost_of_run's contributions, added left to right
    total = w.nodes * n_nodes
    for name, (weight, power) in w.terms.items():
        v = terms[name]
        total += weight * (v * v if power == 2 else v ** power)
    if not completed:
        total += w.incomplete
        for name, reward in w.incomplete_rewards.items():
            total += reward * terms[name]
    return total


def episode_fitness(result: EpisodeResult, n_nodes: int, weights: Weights) -> float:
    """Fitness of one episode: minus the mean cost over its runs (office scenario 2: three)."""
    runs = result.runs
    total = 0.0
    for r in runs:
        total += _run_cost(r.terms, r.completed, n_nodes, weights)
    return -total / len(runs)


def score_episode(result: EpisodeResult, n_nodes: int, weights: Weights) -> tuple[float, bool, dict, dict]:
    """(fitness, completed, mean cost contributions, mean terms) of one episode."""
    costs = _mean_dicts([cost_of_run(r.terms, r.completed, n_nodes, weights) for r in result.runs])
    return (episode_fitness(result, n_nodes, weights), result.completed, costs,
            _mean_dicts([r.terms for r in result.runs]))


class Evaluator:
    """``evaluator(tokens, rng) -> FitnessResult``: simulate and score a tree.

    ``episodes`` > 1 averages that many episodes (for stochastic profiles);
    every simulation is one episode.
    """

    def __init__(self, world: World, weights: Weights | None = None, episodes: int = 1) -> None:
        if episodes < 1:
            raise ConfigError(f"episodes per evaluation must be at least 1, not {episodes}")
        self.world = world
        self.weights = weights or Weights.of(world)
        self.episodes = episodes

    def __call__(self, tokens: Sequence[str], rng: np.random.Generator) -> FitnessResult:
        n_nodes = len(tokens) - tokens.count(")")
        scored = [score_episode(self.world.run_episode(tokens, rng), n_nodes, self.weights) for _ in range(self.episodes)]
        if len(scored) == 1:
            f, done, costs, terms = scored[0]
            return FitnessResult(f, done, costs, terms, 1, 0.0, 1.0 if done else 0.0)
        fits = [s[0] for s in scored]
        mean = sum(fits) / len(fits)
        std = math.sqrt(sum((f - mean) ** 2 for f in fits) / len(fits))
        rate = sum(s[1] for s in scored) / len(scored)
        return FitnessResult(mean, rate == 1.0, _mean_dicts([s[2] for s in scored]),
                             _mean_dicts([s[3] for s in scored]), len(scored), std, rate)

    def score(self, tokens: Sequence[str], seed: int) -> tuple[float, bool]:
        """(fitness, completed) of the episodes seeded by ``seed``: the fast path of the GP and the filter.

        One episode is ``world.run_seeded(tokens, seed)`` (by default equal to
        ``self(tokens, np.random.default_rng(seed))``); several are drawn in turn
        from ``np.random.default_rng(seed)``.
        """
        n_nodes = len(tokens) - tokens.count(")")
        if self.episodes == 1:
            result = self.world.run_seeded(tokens, seed)
            return episode_fitness(result, n_nodes, self.weights), result.completed
        rng = np.random.default_rng(seed)
        total = 0.0
        completed = True
        for _ in range(self.episodes):
            result = self.world.run_episode(tokens, rng)
            total += episode_fitness(result, n_nodes, self.weights)
            completed = completed and result.completed
        return total / self.episodes, completed
