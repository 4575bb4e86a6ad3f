"""The method composed: LLM candidates, fitness filter, a search seeded with them (``plan``).

``search(method, ...)`` is the one dispatch of the search methods (``refine``,
``paper``); ``reevaluate`` re-evaluates a tree seeded exactly as
``llmgpbt evaluate --seed S --episodes N`` (``evaluation_rng``).
"""

from ._candidates import filter_evaluator, propose_trees, task_text
from ._evolve_world import WorldFitness
from ._plan import (
                    FILL_POLICIES,
                    CandidateCounts,
                    PlanConfig,
                    PlanResult,
                    SeedComparison,
                    compare_with_random,
                    fill_population,
                    plan,
)
from ._reevaluate import (
                    DETERMINISTIC_EPISODES,
                    STOCHASTIC_EPISODES,
                    Reevaluation,
                    evaluate_seeded,
                    evaluation_rng,
                    looks_stochastic,
                    reevaluate,
)
from ._run_folder import OUTPUTS, RunFolder, setting_differences
from ._search import METHODS, check_method, method_params, search

__all__ = ["DETERMINISTIC_EPISODES", "FILL_POLICIES", "METHODS", "OUTPUTS", "STOCHASTIC_EPISODES", "CandidateCounts",
           "PlanConfig", "PlanResult", "Reevaluation", "RunFolder", "SeedComparison", "WorldFitness",
           "check_method", "compare_with_random", "evaluate_seeded", "evaluation_rng", "fill_population",
           "filter_evaluator", "looks_stochastic", "method_params", "plan", "propose_trees", "reevaluate", "search",
           "setting_differences", "task_text"]
