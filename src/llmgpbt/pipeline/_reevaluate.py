"""The returned tree on fresh episodes, seeded exactly as ``llmgpbt evaluate --seed S --episodes N`` seeds them.

One seeding rule for both: every tree of an evaluation with seed ``S``
draws its episodes, one after the other, from
``numpy.random.default_rng([S, 0])`` (the trees of one ``--trees`` file are
compared on common random numbers).  A summary's re-evaluated figure
is therefore reproduced, digit for digit, by the ``llmgpbt evaluate``
command it prints.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from .._errors import ConfigError
from ..fitness import Evaluator, FitnessResult, Weights

__all__ = ["DETERMINISTIC_EPISODES", "STOCHASTIC_EPISODES", "Reevaluation", "evaluate_seeded", "evaluation_rng",
           "looks_stochastic",
           "reevaluate"]

#: re-evaluation episodes by default where the world's outcomes do not vary / do vary
DETERMINISTIC_EPISODES = 20
STOCHASTIC_EPISODES = 100
#: a fitness spread over the probe episodes above this fraction of the mean's magnitude means "stochastic"
#: (the deterministic office world's sensor noise gives about 0.1 %, its mildest failure profile about 1 %)
_SPREAD = 0.005


def evaluation_rng(seed: int) -> np.random.Generator:
    """The generator a tree's episodes are drawn from in an evaluation seeded with ``seed``."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2 ** 63:
        raise ConfigError(f"an evaluation seed must be a whole number from 0 to 2**63 - 1, not {seed!r}")
    return np.random.default_rng([seed, 0])


def evaluate_seeded(world: Any, tokens: Sequence[str], *, seed: int, episodes: int,
                    weights: Weights | None = None) -> FitnessResult:
    """Mean fitness of ``tokens`` over ``episodes`` episodes seeded by ``seed``, as ``llmgpbt evaluate`` does."""
    return Evaluator(world, weights, episodes)(tuple(tokens), evaluation_rng(seed))


@dataclass(frozen=True)
class Reevaluation:
    """The returned tree re-evaluated on ``episodes`` fresh episodes (seeded by ``seed``)."""

    episodes: int
    seed: int
    fitness_mean: float
    fitness_std: float
    completed_rate: float
    stochastic: bool

    def to_dict(self) -> dict[str, Any]:
        return {"episodes": self.episodes, "fitness_mean": self.fitness_mean, "fitness_std": self.fitness_std,
                "completed_rate": self.completed_rate, "seed": self.seed}

    @classmethod
    def of(cls, res: FitnessResult, seed: int, stochastic: bool) -> "Reevaluation":
        return cls(res.episodes, seed, res.fitness, res.fitness_std, res.completed_rate, stochastic)


def looks_stochastic(res: FitnessResult) -> bool:
    """Whether the outcomes of a tree's episodes vary beyond sensor noise: sometimes done, sometimes not,
    or a fitness spread above 0.5 % of the mean."""
    if 0.0 < res.completed_rate < 1.0:
        return True
    return res.fitness_std > _SPREAD * max(abs(res.fitness), 1.0)


def reevaluate(world: Any, tokens: Sequence[str], *, seed: int, episodes: int | None = None,
               weights: "Weights | Mapping[str, float] | None" = None) -> Reevaluation:
    """``tokens`` on fresh episodes, as ``llmgpbt evaluate TREE --seed seed --episodes N`` evaluates it.

    ``episodes=None`` asks the world through the tree: the first
    ``DETERMINISTIC_EPISODES`` episodes are the probe; when their outcomes
    vary (:func:`looks_stochastic`) the tree is evaluated on
    ``STOCHASTIC_EPISODES`` episodes instead (from the same seed, so the
    probe's episodes are the first of them).
    """
    if episodes is not None and (isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1):
        raise ConfigError(f"re-evaluation episodes must be a whole number >= 1, not {episodes!r}")
    if weights is not None and not isinstance(weights, Weights):
        weights = Weights.of(world, **weights)
    probe = evaluate_seeded(world, tokens, seed=seed, episodes=episodes or DETERMINISTIC_EPISODES, weights=weights)
    stochastic = looks_stochastic(probe)
    if episodes is None and stochastic:
        return Reevaluation.of(evaluate_seeded(world, tokens, seed=seed, episodes=STOCHASTIC_EPISODES,
                                               weights=weights), seed, True)
    return Reevaluation.of(probe, seed, stochastic)
