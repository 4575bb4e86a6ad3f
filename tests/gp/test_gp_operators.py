"""Property tests of the GP operators (docs/specs.md, "Genetic programming")."""

import random

import pytest
from hypothesis import given, settings, strategies as st

from llmgpbt.bt import is_valid_tokens, validate_tokens
from llmgpbt.gp import (
    NodeSet,
    cross_subtree,
    crossover,
    mutate,
    mutate_add,
    mutate_change,
    mutate_delete,
    random_node,
    random_population,
    random_tree,
    repair_closing,
    select_elite,
    select_tournament,
)

NODES = NodeSet(("localise", "up", "down", "tuck", "move_pick0", "move_place", "pick", "place"),
                ("have_block?", "cube0_placed?", "task_done?"))
OPT = tuple("f( task_done? s( localise up f( have_block? s( tuck move_pick0 ) ) down pick move_place place ) )".split())

seeds = st.integers(0, 2**32 - 1)
sizes = st.integers(1, 12)


@st.composite
def trees(draw):
    rng = random.Random(draw(seeds))
    tree = random_tree(draw(sizes), NODES, rng)
    for _ in range(draw(st.integers(0, 6))):  # grow a little to reach deeper shapes
        tree = mutate(tree, NODES, rng) or tree
    return tree


def n_nodes(tree):
    return sum(1 for t in tree if t != ")")


@settings(max_examples=200, deadline=None)
@given(seeds, sizes)
def test_random_tree_valid_with_n_nodes(seed, n):
    tree = random_tree(n, NODES, random.Random(seed))
    assert isinstance(tree, tuple) and all(isinstance(t, str) for t in tree)
    assert is_valid_tokens(tree, NODES.known)
    assert validate_tokens(tree, NODES.known) == []
    assert n_nodes(tree) == n


def test_random_population_distinct():
    pop = random_population(30, 4, NODES, random.Random(1))
    assert len(set(pop)) == 30 and all(n_nodes(t) == 4 for t in pop)


@settings(max_examples=300, deadline=None)
@given(trees(), seeds, st.data())
def test_mutate_valid_new_and_input_unchanged(tree, seed, data):
    before = tuple(tree)
    reject = {tree}
    child = mutate(tree, NODES, random.Random(seed), (0.3, 0.4, 0.3), reject)
    assert tree == before
    if child is not None:
        assert isinstance(child, tuple)
        assert is_valid_tokens(child, NODES.known)
        assert child != tree and child not in reject


@settings(max_examples=300, deadline=None)
@given(trees(), seeds)
def test_raw_mutations_return_new_tuples(tree, seed):
    rng = random.Random(seed)
    arg = list(tree)
    for out in (mutate_change(arg, NODES, rng), mutate_add(arg, NODES, rng), mutate_delete(arg, rng)):
        assert isinstance(out, tuple) and all(isinstance(t, str) for t in out)
        assert arg == list(tree)
        if out and out[0][-1] == "(":
            assert out.count(")") == sum(1 for t in out if t[-1] == "(")  # the closing repair balanced it


@settings(max_examples=300, deadline=None)
@given(trees(), trees(), seeds)
def test_crossover_valid_and_new(a, b, seed):
    reject = {a, b}
    out = crossover(a, b, NODES, random.Random(seed), reject)
    if out is not None:
        for child in out:
            assert is_valid_tokens(child, NODES.known) and child not in reject
    c1, c2 = cross_subtree(a, b, random.Random(seed))
    assert sorted(c1 + c2) == sorted(a + b)  # a swap: the tokens are conserved


def test_crossover_swaps_subtrees():
    a = tuple("s( a f( b c ) )".split())
    b = tuple("f( x s( y z ) )".split())
    c1, c2 = cross_subtree(a, b, random.Random(0), 2, 2)
    assert c1 == tuple("s( a s( y z ) )".split()) and c2 == tuple("f( x f( b c ) )".split())


@pytest.mark.parametrize("text,index,expected", [
    ("s( localise f( up tuck ) )", 3, "s( localise tuck )"),          # ctrl( leaf ) left: dissolved
    ("s( localise f( up s( a b ) tuck ) c )", 2, "s( localise up a b tuck c )"),  # control removed, children up
    ("s( a b )", 3, "s( a b )"),                                          # `)` removed then repaired
    ("f( s( a b ) )", 3, "a"),                                            # upwards, twice
])
def test_delete_rules(text, index, expected):
    assert mutate_delete(tuple(text.split()), random.Random(0), index) == tuple(expected.split())


def test_add_rules():
    rng = random.Random(0)
    t = tuple("s( localise up tuck )".split())
    assert mutate_add(t, NODES, rng, 4, "move_pick0") == tuple("s( localise up tuck move_pick0 )".split())
    assert mutate_add(t, NODES, rng, 2, "f(") == tuple("s( localise f( up tuck ) )".split())
    same = mutate_add(t, NODES, rng, 2, "s(")  # s( in s(: an f( with a random leaf goes between
    assert same[:3] == ("s(", "localise", "f(") and same[4:] == tuple("s( up tuck ) ) )".split())
    assert mutate_add(tuple("s( a f( b c ) d )".split()), NODES, rng, 4, ")") == tuple("s( a f( b ) c d )".split())


def test_change_rules():
    rng = random.Random(0)
    t = tuple("s( localise f( up tuck ) )".split())
    assert mutate_change(t, NODES, rng, 2, "pick") == tuple("s( localise pick up tuck )".split())
    act = mutate_change(tuple("s( a b )".split()), NODES, rng, 2, "f(")
    assert act[:2] == ("s(", "a") and act[2] == "f(" and act[4:] == ("b", ")", ")")
    cond = mutate_change(tuple("s( x? b )".split()), NODES, rng, 1, "f(")
    assert cond[:3] == ("s(", "f(", "x?") and cond[3] in NODES.actions


def test_repair_closing():
    assert repair_closing(("s(", "a", "f(", "b")) == tuple("s( a f( b ) )".split())
    assert repair_closing(tuple("s( a ) b )".split())) == tuple("s( a b )".split())
    assert repair_closing(("a",)) == ("a",)


def test_random_node_distribution():
    rng = random.Random(0)
    draws = [random_node(NODES, rng) for _ in range(20000)]
    ctrl = sum(d in ("s(", "f(", ")") for d in draws) / len(draws)
    cond = sum(d.endswith("?") for d in draws) / len(draws)
    assert abs(ctrl - 0.5) < 0.02 and abs(cond - 0.15) < 0.02


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1000, 0), min_size=1, max_size=130), st.integers(1, 40), seeds)
def test_tournament_distinct_winners_best_always_in(fit, k, seed):
    win = select_tournament(fit, k, random.Random(seed))
    assert len(win) == min(k, len(fit)) and len(set(win)) == len(win)
    best = max(fit)
    assert best in [fit[i] for i in win]


def test_elite_stable():
    assert select_elite([1.0, 3.0, 3.0, 2.0], 2) == [1, 2]


def test_optimum_tree_is_valid_input():
    assert mutate(OPT, NODES, random.Random(0)) is not None


TOKENS = st.sampled_from(["s(", "f(", ")", "localise", "up", "pick", "task_done?", "have_block?", "p2(", "zzz"])


@settings(max_examples=1000, deadline=None)
@given(st.one_of(st.lists(TOKENS, max_size=14), trees().map(list)), seeds)
def test_fast_validity_agrees_with_bt(tokens, seed):
    from llmgpbt.gp import is_valid

    # mutate valid trees a little too, so that near-valid token lists are common
    if tokens and random.Random(seed).random() < 0.5:
        rng = random.Random(seed)
        tokens = list(mutate_add(tokens, NODES, rng)) if rng.random() < 0.5 else list(mutate_delete(tokens, rng))
    assert is_valid(tokens, NODES.known) == is_valid_tokens(tokens, NODES.known)
