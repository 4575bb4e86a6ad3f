"""LLM candidates for a world: prompt -> provider -> validation -> fitness filter."""

from __future__ import annotations

import hashlib
from typing import Any

from .._errors import ConfigError
from ..fitness import Evaluator
from ..gp import tree_seed
from ..llm import FilterResult, Image, Sampling, Threshold, build_prompt, collect_trees, prompt_example

__all__ = ["filter_evaluator", "filter_seed_base", "propose_trees", "task_text"]


def task_text(text: str | None, world: Any) -> str:
    """The task of a run: ``text`` stripped, or the world's own task when ``text`` is None (omitted).

    An empty or blank ``text`` is an error (never silently the default
    task), and so is an omitted task in a world that has none.
    """
    if text is None:
        if not world.default_task:
            raise ConfigError(f"give the TASK: world {world.name!r} has no default task")
        return world.default_task
    if not text.strip():
        raise ConfigError("TASK is empty: give a task, or omit it to use the world's default task")
    return text.strip()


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
                  batch_size: int | None = None, allow_prose: bool = False, episodes: int = 1,
                  seconds: float | None = None, on_answer: Any = None) -> FilterResult:
    """Ask ``provider`` for trees for ``task`` until ``n`` pass the filter, the budget or ``seconds`` are spent.

    ``on_answer(AnswerEvent)`` is told of every answer as it is checked.
    """
    if not isinstance(threshold, Threshold):
        threshold = Threshold.parse(threshold)
    robot = robot or world.robot_description
    p = build_prompt(world.catalogue, task, variant=prompt, image=image, robot=robot,
                     example=prompt_example(provider))
    return collect_trees(provider, p, world.catalogue, filter_evaluator(world, seed, episodes), n,
                         threshold=threshold, budget=budget, batch_size=batch_size, max_attempts=max_attempts,
                         sampling=sampling, seed=seed, allow_prose=allow_prose, episodes_per_evaluation=episodes,
                         seconds=seconds, on_answer=on_answer)
