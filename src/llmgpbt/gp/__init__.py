"""Genetic programming of behaviour trees (docs/specs.md): operators, the engine, records, parallel maps.

The engine knows nothing of worlds or LLMs: it is given trees (token
tuples), an ``evaluate(tokens, seed) -> float`` and a ``map``.
"""

from ._engine import EvaluationCall, GPResult, evolve, tree_seed
from ._operators import (
    is_valid,
    NodeSet,
    cross_subtree,
    crossover,
    crossover_points,
    mutate,
    mutate_add,
    mutate_change,
    mutate_delete,
    random_leaf,
    random_node,
    random_population,
    random_tree,
    repair_closing,
    select_elite,
    select_tournament,
    subtree_end,
)
from ._options import RunOptions
from ._parallel import ProcessPoolMap, RayMap, make_map, serial_map
from ._params import GPParams, fraction_count
from ._records import RECORD_FIELDS, RunFiles
from ._refine import RefineParams, refine
from ._state import differences

__all__ = [
    "EvaluationCall",
    "GPParams",
    "GPResult",
    "NodeSet",
    "ProcessPoolMap",
    "RECORD_FIELDS",
    "RayMap",
    "RefineParams",
    "RunOptions",
    "RunFiles",
    "cross_subtree",
    "crossover",
    "crossover_points",
    "differences",
    "evolve",
    "fraction_count",
    "is_valid",
    "make_map",
    "mutate",
    "mutate_add",
    "mutate_change",
    "mutate_delete",
    "random_leaf",
    "random_node",
    "random_population",
    "random_tree",
    "refine",
    "repair_closing",
    "select_elite",
    "select_tournament",
    "serial_map",
    "subtree_end",
    "tree_seed",
]
