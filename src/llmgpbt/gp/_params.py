"""GP parameters: the paper's Table 1 plus the benchmark's further settings (docs/specs.md, "GP parameters")."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, Mapping

from .._errors import ConfigError
from ._options import params_from_dict

__all__ = ["GPParams", "fraction_count"]


def fraction_count(fraction: float, population: int) -> int:
    """``fraction`` of ``population`` rounded to the nearest whole number (halves up)."""
    return int(math.floor(fraction * population + 0.5 + 1e-9))


@dataclass(frozen=True)
class GPParams:
    """Every setting of the GP; defaults are the paper's Table 1 and the benchmark's script.

    ``mutation_parents`` is ``"intended"`` (tournament among the individuals
    not chosen for crossover) or ``"published"`` (the benchmark code's
    indexing slip: the first ``mutation`` fraction of the population list,
    whatever their fitness).
    """

    population: int = 30
    generations: int = 8000
    crossover: float = 0.4
    mutation: float = 0.6
    elitism: float = 0.1
    p_change: float = 0.3
    p_add: float = 0.4
    p_delete: float = 0.3
    initial_nodes: int = 4
    crossover_rounds: int = 2
    mutation_offspring: int = 4
    attempts: int = 100
    episodes_per_tree: int = 1
    target: float | None = None
    patience: int | None = None
    mutation_parents: str = "intended"

    def __post_init__(self) -> None:
        problems = self._type_problems()
        if not problems:  # ranges only make sense once the types are right
            problems = self._range_problems() + self._rule_problems()
        if problems:
            raise ConfigError("GP parameters: " + "; ".join(problems))

    def _type_problems(self) -> list[str]:
        problems = []
        for name in ("population", "generations", "initial_nodes", "crossover_rounds", "mutation_offspring",
                     "attempts", "episodes_per_tree"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                problems.append(f"{name} must be a whole number, not {value!r}")
        for name in ("crossover", "mutation", "elitism", "p_change", "p_add", "p_delete"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 <= float(value) <= 1.0:
                problems.append(f"{name} is a fraction and must be within [0, 1], not {value!r}")
        return problems

    def _range_problems(self) -> list[str]:
        problems = []
        if self.population < 2:
            problems.append(f"population must be at least 2, not {self.population}")
        if self.generations < 0:
            problems.append(f"generations must be 0 or more, not {self.generations}")
        if self.initial_nodes < 1:
            problems.append(f"initial_nodes must be at least 1, not {self.initial_nodes}")
        for name in ("crossover_rounds", "mutation_offspring"):
            if getattr(self, name) < 0:
                problems.append(f"{name} must be 0 or more, not {getattr(self, name)}")
        for name in ("attempts", "episodes_per_tree"):
            if getattr(self, name) < 1:
                problems.append(f"{name} must be at least 1, not {getattr(self, name)}")
        if self.target is not None and (isinstance(self.target, bool) or not isinstance(self.target, (int, float))
                                        or math.isnan(self.target)):
            problems.append(f"target must be a number, not {self.target!r}")
        if self.patience is not None and (isinstance(self.patience, bool) or not isinstance(self.patience, int)
                                          or self.patience < 1):
            problems.append(f"patience must be a whole number of generations >= 1, not {self.patience!r}")
        return problems

    def _rule_problems(self) -> list[str]:
        problems = []
        total = self.p_change + self.p_add + self.p_delete
        if abs(total - 1.0) > 1e-9:
            problems.append(f"p_change + p_add + p_delete must be 1, not {total:g}")
        if self.mutation_parents not in ("intended", "published"):
            problems.append(f"mutation_parents must be 'intended' or 'published', not {self.mutation_parents!r}")
        elif self.mutation_parents == "intended" and self.crossover + self.mutation > 1.0 + 1e-9:
            problems.append("crossover + mutation must not exceed 1: mutation parents are chosen among the "
                            "individuals not chosen for crossover")
        if fraction_count(self.elitism, self.population) >= self.population:
            problems.append("elitism must leave at least one place to tournament selection")
        return problems

    @property
    def n_crossover(self) -> int:
        return fraction_count(self.crossover, self.population)

    @property
    def n_mutation(self) -> int:
        return fraction_count(self.mutation, self.population)

    @property
    def n_elite(self) -> int:
        return fraction_count(self.elitism, self.population)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "GPParams":
        return params_from_dict(cls, data, "GP parameters")
