"""gp's random trees are the core's maker; a population that cannot be drawn says what to change."""

import random

import pytest

from llmgpbt import ConfigError
from llmgpbt.bt import random_tokens
from llmgpbt.gp import NodeSet, random_population, random_tree


def test_gp_random_tree_is_the_core_maker():
    nodes = NodeSet(("a", "b", "c"), ("x?",))
    for n in (1, 3, 8):
        assert random_tree(n, nodes, random.Random(n)) == random_tokens(n, nodes, random.Random(n))


def test_too_small_a_tree_space_names_the_options():
    nodes = NodeSet(("a", "b", "c"))
    with pytest.raises(ConfigError) as info:
        random_population(30, 1, nodes, random.Random(0), attempts=2000)
    msg = str(info.value)
    assert "could not draw 30 distinct random trees of 1 nodes from 3 skills" in msg
    assert "--population" in msg and "--initial-nodes" in msg


def test_impossible_tree_size_names_the_option():
    with pytest.raises(ConfigError, match=r"valid random tree of 100000 nodes .*--initial-nodes"):
        random_population(3, 100_000, NodeSet(("a", "b")), random.Random(0))
