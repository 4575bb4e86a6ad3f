"""The returned tree of a run re-evaluated on fresh episodes (one rule for every report)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..pipeline import Reevaluation, looks_stochastic

__all__ = ["Reevaluation", "reevaluate", "CHECK_STREAM"]

#: second word of the reports' re-evaluation stream ``(run seed, CHECK_STREAM)``: apart from the run's own
#: and from ``llmgpbt evaluate --seed`` (the published reports were made with it)
CHECK_STREAM = 2024


def reevaluate(result: dict, episodes: int) -> Reevaluation:
    """The run's returned tree on ``episodes`` fresh episodes of the run's world.

    A run's own best fitness is one episode (the benchmark's rule) or a mean
    over few; in a stochastic profile it is the luckiest of many, so the
    reports judge the returned tree again on new episodes.
    """
    spec = result["spec"]
    return _check(spec.get("world", "office"), spec["scenario"], spec["profile"], spec["seed"],
                  result["best_tree"], episodes)


@lru_cache(maxsize=None)  # a run appears in several panels and experiments: check it once
def _check(world_name: str, scenario: int, profile: str, seed: int, tree: str, episodes: int) -> Reevaluation:
    from ..fitness import Evaluator
    from ..world import make_world

    world = make_world(world_name, scenario=scenario, profile=profile)
    res = Evaluator(world, episodes=episodes)(tuple(tree.split()), np.random.default_rng([seed, CHECK_STREAM]))
    return Reevaluation.of(res, seed, looks_stochastic(res))
