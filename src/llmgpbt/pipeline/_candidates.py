"""LLM candidates for a world: prompt -> provider -> validation -> fitness filter."""

from __future__ import annotations

import hashlib
from typing import Any

from ..fitness import Evaluator
from ..gp import tree_seed
from ..llm import FilterResult, Image, Sampling, Threshold, build_prompt, collect_trees

__all__ = ["filter_evaluator", "propose_trees", "filter_seed_base"]


def filter_seed_base(seed: int) -> int:
    """The seed base of the filter's evaluations, apart from the GP's."""
    return int.from_bytes(hashlib.blake2b(f"filter:{seed}".encode(), digest_size=8).digest(), "little")


def filter_evaluator(world: Any, seed: int, episodes: int = 1):
    """``evaluate(tokens) -> (fitness, completed)``: one stream per distinct tree, so order does not matter."""
    evaluator = Evaluator(world, episodes=episodes)
    base = filter_seed_base(seed)

    def evaluate(tokens):
        return evaluator.score(tuple(tokens), tree_seed(base, tokens))

    return evaluate


def propose_trees(world: Any, task: str, provider: Any, n: int, *, prompt: str = "minimal",
                  image: Image | None = None, robot: str | None = None, threshold: "Threshold | str | None" = None,
                  seed: int = 0, sampling: Sampling = Sampling(), max_attempts: int = 3, budget: int | None = None,
                  batch_size: int | None = None, allow_prose: bool = False, episodes: int = 1) -> FilterResult:
    """Ask ``provider`` for trees for ``task`` until ``n`` pass the filter or the budget is spent."""
    if not isinstance(threshold, Threshold):
        threshold = Threshold.parse(threshold)
    robot = robot or getattr(world, "robot_description", None)
    p = build_prompt(world.catalogue, task, variant=prompt, image=image, robot=robot)
    return collect_trees(provider, p, world.catalogue, filter_evaluator(world, seed, episodes), n,
                         threshold=threshold, budget=budget, batch_size=batch_size, max_attempts=max_attempts,
                         sampling=sampling, seed=seed, allow_prose=allow_prose, episodes_per_evaluation=episodes)
