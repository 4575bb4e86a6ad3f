"""Use trees where robots run them: BehaviorTree.CPP XML, py_trees, JSON/DOT, pictures."""

from ._btcpp import (
    BtcppXmlError,
    as_node,
    btcpp_id,
    btcpp_nodes_model,
    from_btcpp_xml,
    read_btcpp_xml,
    skill_name_of,
    to_btcpp_xml,
)
from ._btcpp_runtime import BtcppTree, btcpp_available, compare_with_engine, random_tree, run_engine_episode
from ._formats import from_json, from_json_dict, to_dot, to_json, to_json_dict
from ._render import render_tree_png, render_tree_svg, render_world_png

__all__ = [
    "BtcppTree",
    "BtcppXmlError",
    "LeafAction",
    "LeafCondition",
    "PyTreesRunner",
    "ThresholdParallel",
    "as_node",
    "btcpp_available",
    "btcpp_id",
    "btcpp_nodes_model",
    "compare_with_engine",
    "from_btcpp_xml",
    "from_json",
    "from_json_dict",
    "random_tree",
    "read_btcpp_xml",
    "render_tree_png",
    "render_tree_svg",
    "render_world_png",
    "run_engine_episode",
    "skill_name_of",
    "to_btcpp_xml",
    "to_dot",
    "to_json",
    "to_json_dict",
    "to_pytrees",
    "to_pytrees_source",
]

_PYTREES = {"LeafAction", "LeafCondition", "PyTreesRunner", "ThresholdParallel", "to_pytrees", "to_pytrees_source"}


def __getattr__(name: str):  # py_trees is imported only when its export is used
    if name in _PYTREES:
        from . import _pytrees

        return getattr(_pytrees, name)
    raise AttributeError(f"module 'llmgpbt.export' has no attribute {name!r}")
