"""The method composed: LLM candidates, fitness filter, GP seeded with them (``plan``)."""

from ._candidates import filter_evaluator, propose_trees
from ._evolve_world import WorldFitness
from ._experiment_run import execute_run, task_for
from ._plan import FILL_POLICIES, PlanConfig, PlanResult, fill_population, plan

__all__ = ["FILL_POLICIES", "PlanConfig", "PlanResult", "WorldFitness", "execute_run", "fill_population",
           "filter_evaluator", "plan", "propose_trees", "task_for"]
