"""The refinement search's structural edits: valid trees out, inputs unchanged (hypothesis), and examples."""

import random

from hypothesis import given, settings
from hypothesis import strategies as st

from llmgpbt.gp import NodeSet, mutate, random_tree
from llmgpbt.gp._neighbourhood import (
    _inlines,
    apply_move,
    delete_subtree,
    exchange_subtrees,
    factor_leaf,
    hoist_leaf,
    inline_alternatives,
    insert_leaf,
    lift_condition,
    merge_guards,
    reassign,
    rotate_leaves,
    move_subtree,
    pair_leaf,
    moves,
    neighbours,
    random_neighbour,
    replace_node,
    swap_siblings,
    tidy,
    to_nested,
    to_tokens,
    unwrap_node,
    wrap_children,
)

NODES = NodeSet(("a", "b", "c", "up"), ("x?", "y?"))
# every kind a scan lists as a move of its own ("inline" only comes inside a chain: its own test below)
OPERATORS = ("delete", "unwrap", "replace", "insert", "move", "hoist", "factor", "swap", "exchange", "lift",
             "merge", "wrap", "pair", "rotate", "reassign", "chain")


@st.composite
def trees(draw):
    rng = random.Random(draw(st.integers(0, 2**32)))
    t = random_tree(draw(st.integers(1, 9)), NODES, rng)
    for _ in range(draw(st.integers(0, 6))):  # grow some variety: deeper, with repeated leaves
        t = mutate(t, NODES, rng, (0.2, 0.7, 0.1)) or t
    return t


def t(text):
    return tuple(text.split())


@settings(max_examples=150, deadline=None)
@given(trees(), st.integers(0, 2**32), st.sampled_from(OPERATORS))
def test_every_operator_gives_a_valid_new_tree_and_leaves_its_input(tree, seed, kind):
    rng = random.Random(seed)
    candidates = [m for m in moves(tree, NODES, rng) if m[0] == kind]
    given_list = list(tree)
    for move in candidates[:40]:
        out = apply_move(given_list, NODES, move)
        assert given_list == list(tree)  # the input is never changed
        if out is not None:
            assert isinstance(out, tuple)
            assert NODES.is_valid(out), (tree, move, out)
            assert out != tree


@settings(max_examples=80, deadline=None)
@given(trees(), st.integers(0, 2**32))
def test_neighbours_are_distinct_valid_and_in_group_order(tree, seed):
    seen = set()
    last_group = 0
    for group, n in neighbours(tree, NODES, random.Random(seed)):
        assert NODES.is_valid(n) and n != tree and n not in seen
        assert group >= last_group
        last_group = group
        seen.add(n)


@settings(max_examples=80, deadline=None)
@given(trees(), st.integers(0, 2**32))
def test_random_neighbour_is_valid_and_reproducible(tree, seed):
    a = random_neighbour(tree, NODES, random.Random(seed))
    assert NODES.is_valid(a)
    assert a == random_neighbour(tree, NODES, random.Random(seed))


@settings(max_examples=100, deadline=None)
@given(trees())
def test_nested_form_round_trips_and_tidy_keeps_the_leaves(tree):
    assert to_tokens(to_nested(tree)) == tree
    once = tidy(to_nested(tree))
    assert tidy(once) == once  # idempotent
    assert [x for x in to_tokens(once) if x[-1] not in "()"] == [x for x in tree if x[-1] not in "()"]


def test_neighbour_order_depends_only_on_the_generator():
    tree = t("s( a f( x? b ) c up )")
    one = list(neighbours(tree, NODES, random.Random(3)))
    assert one == list(neighbours(tree, NODES, random.Random(3)))
    assert one != list(neighbours(tree, NODES, random.Random(4)))
    assert one[0][0] == 0  # shrinking edits come first


def test_examples_of_each_edit():
    tree = t("s( a f( x? b ) c )")
    assert delete_subtree(tree, NODES, (1,)) == t("s( a c )")
    assert delete_subtree(tree, NODES, ()) is None  # the root stays
    assert unwrap_node(tree, NODES, (1,)) == t("s( a x? b c )")
    assert unwrap_node(t("s( a f( b x? ) )"), NODES, (1,)) is None  # a condition would end the sequence
    assert replace_node(tree, NODES, (0,), "up") == t("s( up f( x? b ) c )")
    assert replace_node(tree, NODES, (1,), "b") == t("s( a b c )")  # a control node by a leaf
    assert insert_leaf(tree, NODES, (), 3, "up") == t("s( a f( x? b ) c up )")
    assert move_subtree(tree, NODES, (0,), (), 2) == t("s( f( x? b ) c a )")
    assert swap_siblings(tree, NODES, (0,)) == t("s( f( x? b ) a c )")
    assert wrap_children(t("s( a b c )"), NODES, (), 0, 2) == t("s( f( a b ) c )")
    assert pair_leaf(t("s( a b )"), NODES, (1,), "y?", True) == t("s( a f( y? b ) )")
    assert pair_leaf(t("f( x? a )"), NODES, (), "b", False, "s(") == t("s( f( x? a ) b )")


def test_unwrap_and_tidy_merge_same_kind_nesting():
    assert unwrap_node(t("s( a f( b s( c up ) ) )"), NODES, (1,)) == t("s( a b c up )")
    assert delete_subtree(t("s( a f( x? b ) )"), NODES, (1, 0)) == t("s( a b )")  # f( b ) dissolves


def test_hoist_merges_two_copies_of_a_leaf():
    # both branches raise the head: one `up` before them does it once
    tree = t("f( s( x? up a ) s( up b ) )")
    assert hoist_leaf(tree, NODES, (1, 0), (0, 1), (), 0) == t("f( up s( x? a ) b )")
    assert hoist_leaf(t("s( f( x? a ) up f( y? b ) up c )"), NODES, (3,), (1,), (), 0) == \
        t("s( up f( x? a ) f( y? b ) c )")
    assert hoist_leaf(tree, NODES, (0, 0), (1, 1), (), 0) is None  # not two copies of one leaf


def test_factor_takes_a_common_last_or_first_leaf_out_of_branches():
    tree = t("s( up f( s( x? a c ) s( y? b c ) ) )")
    assert factor_leaf(tree, NODES, (1,), "c", True) == t("s( up f( s( x? a ) s( y? b ) ) c )")
    assert factor_leaf(t("f( s( a x? b ) s( a y? c ) )"), NODES, (), "a", False) == t("s( a f( s( x? b ) s( y? c ) ) )")
    assert factor_leaf(tree, NODES, (1,), "a", True) is None  # only one branch ends with it


@st.composite
def fallbacks_of_guarded_sequences(draw):
    """``f( s( A c? B ) C D ... )`` with random subtrees: every shape the inline edit applies to."""
    rng = random.Random(draw(st.integers(0, 2**32)))
    part = lambda: list(random_tree(draw(st.integers(1, 4)), NODES, rng))  # noqa: E731
    seq = ["s(", *part(), draw(st.sampled_from(NODES.conditions)), *part(), ")"]
    rest = [tok for _ in range(draw(st.integers(1, 3))) for tok in part()]
    tree = tuple(["f(", *seq, *rest, ")"])
    return tree if NODES.is_valid(tree) else tuple(["f(", *seq, "a", ")"])


@settings(max_examples=150, deadline=None)
@given(fallbacks_of_guarded_sequences())
def test_inline_and_inline_then_factor_give_valid_new_trees_and_leave_their_input(tree):
    given_list = list(tree)
    found = _inlines(to_nested(tree))
    assert found  # the drawn shape always has one
    for move in found:
        out = apply_move(given_list, NODES, move)
        assert given_list == list(tree)
        if out is not None:
            assert NODES.is_valid(out) and out != tree
    for g, n in neighbours(given_list, NODES, random.Random(0)):
        assert NODES.is_valid(n)
    assert given_list == list(tree)


def test_inline_moves_the_alternatives_to_where_a_condition_fails():
    tree = t("f( s( a x? b ) s( y? c ) up )")
    assert inline_alternatives(tree, NODES, (0,), 1, 3) == t("s( a f( x? s( y? c ) up ) b )")
    assert inline_alternatives(tree, NODES, (0,), 1, 2) == t("f( s( a f( x? s( y? c ) ) b ) up )")
    assert inline_alternatives(tree, NODES, (0,), 0, 3) is None  # not a condition
    assert inline_alternatives(tree, NODES, (1,), 0, 2) is None  # nothing after the last branch
    assert inline_alternatives(t("s( f( x? a ) b )"), NODES, (0,), 0, 1) is None  # not a sequence in a fallback


def test_inline_then_factor_is_one_compound_neighbour():
    # the office's "place if holding, else fetch" fallback becomes one sequence with the shared step once
    tree = t("f( s( up x? a ) s( y? b c ) s( b c ) )")
    move = ("chain", ("inline", (0,), 1, 3), ("factor", (1,), "c", True))
    assert apply_move(tree, NODES, move) == t("s( up f( x? s( y? b ) b ) c a )")
    assert t("s( up f( x? s( y? b ) b ) c a )") in {n for _, n in neighbours(tree, NODES, random.Random(0))}


def test_exchange_swaps_two_subtrees_anywhere():
    tree = t("f( s( x? a ) s( y? b ) c )")
    assert exchange_subtrees(tree, NODES, (0, 1), (1, 1)) == t("f( s( x? b ) s( y? a ) c )")
    assert exchange_subtrees(tree, NODES, (0,), (0, 1)) is None  # one inside the other


def test_lift_moves_a_condition_up_to_guard_an_ancestor_and_merge_joins_guards():
    tree = t("s( a f( x? y? b ) f( x? c ) )")
    assert lift_condition(tree, NODES, (1, 1), ()) == t("f( y? s( a f( x? b ) f( x? c ) ) )")
    assert lift_condition(tree, NODES, (0,), ()) is None  # not a condition
    assert merge_guards(t("s( a f( x? b ) f( x? c ) )"), NODES, (1,)) == t("s( a f( x? s( b c ) ) )")
    assert merge_guards(t("s( a f( x? b ) f( y? c ) )"), NODES, (1,)) is None  # different first children


def test_merge_across_siblings_keeps_the_first_or_the_second_place():
    tree = t("s( f( x? b ) a f( x? c ) )")
    assert merge_guards(tree, NODES, (0,), 2) == t("s( f( x? s( b c ) ) a )")
    assert merge_guards(tree, NODES, (0,), 2, True) == t("s( a f( x? s( b c ) ) )")
    assert merge_guards(tree, NODES, (0,), 0) is None  # the other must come later


def test_compound_edits_rotate_reassign_and_chain():
    tree = t("f( s( x? a ) s( y? b ) c )")
    assert rotate_leaves(tree, NODES, (0, 1), (1, 1), (2,)) == t("f( s( x? c ) s( y? a ) b )")
    assert rotate_leaves(tree, NODES, (0, 1), (0, 1), (2,)) is None  # three different leaves
    assert reassign(tree, NODES, (0, 0), (1, 0), (1, 1), (2,)) == t("f( s( y? a ) s( x? c ) b )")
    lifted = ("chain", ("lift", (0, 1), ()), ("merge", (1, 0), 2, True))
    assert apply_move(t("s( f( x? y? b ) a f( x? c ) )"), NODES, lifted) == t("f( y? s( a f( x? s( b c ) ) ) )")


@settings(max_examples=60, deadline=None)
@given(trees(), st.integers(0, 2**32))
def test_compound_group_is_last_and_its_trees_are_valid(tree, seed):
    given_list = list(tree)
    groups = [g for g, n in neighbours(given_list, NODES, random.Random(seed))]
    assert given_list == list(tree)
    assert groups == sorted(groups) and all(0 <= g <= 5 for g in groups)
