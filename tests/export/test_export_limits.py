"""Exporters and importers within the tree limits: deep trees round-trip or are refused, never RecursionError."""

import json

import pytest

from llmgpbt import ConfigError, TreeValidationError
from llmgpbt.bt import MAX_DEPTH, depth, from_tokens, parse
from llmgpbt.export import from_btcpp_xml, from_json, to_btcpp_xml, to_dot, to_json

DEEPEST = parse("s( f( " * 99 + "localise" + " )" * 198)  # depth 199


def test_deepest_tree_round_trips_through_xml_and_json():
    assert depth(DEEPEST) == MAX_DEPTH - 1
    assert from_btcpp_xml(to_btcpp_xml(DEEPEST)) == DEEPEST
    assert from_json(to_json(DEEPEST)) == DEEPEST
    assert to_dot(DEEPEST).count("->") == MAX_DEPTH - 2


def test_too_deep_tree_value_is_refused_before_exporting():
    levels = 3000
    node = from_tokens(["s(", "f("] * (levels // 2) + ["a"] + [")"] * levels)
    for export in (to_btcpp_xml, to_json, to_dot):
        with pytest.raises(TreeValidationError, match=f"limit of {MAX_DEPTH} levels"):
            export(node)


def test_pytrees_source_depth_limit():
    pytest.importorskip("py_trees")
    from llmgpbt.export import to_pytrees_source
    from llmgpbt.export._pytrees import MAX_SOURCE_DEPTH

    ok = parse("s( f( " * ((MAX_SOURCE_DEPTH - 1) // 2) + "a" + " )" * ((MAX_SOURCE_DEPTH - 1) // 2 * 2))
    compile(to_pytrees_source(ok), "<generated>", "exec")
    with pytest.raises(ConfigError, match="py_trees source nests one call per level"):
        to_pytrees_source(DEEPEST)


def test_json_depth_and_size_limits():
    nested = {"type": "action", "name": "a"}
    for _ in range(MAX_DEPTH + 5):
        nested = {"type": "sequence", "children": [nested]}
    with pytest.raises(ConfigError, match="deeper than the limit"):
        from_json(json.dumps(nested))
    with pytest.raises(ConfigError, match="nested deeper than the limit|deeper than the limit"):
        from_json("[" * 100_000 + "]" * 100_000)
    with pytest.raises(ConfigError, match="the limit is"):
        from_json(" " * 3_000_000)
