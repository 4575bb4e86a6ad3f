import pytest
from hypothesis import given, settings, strategies as st

from llmgpbt import TreeValidationError
from llmgpbt.bt import check_tokens, is_valid_tokens, tokenize, validate_tokens

KNOWN = ["a", "b", "c", "a?", "b?", "move_pick0", "move_place"]


def kinds(text, names=KNOWN):
    return [p.kind for p in validate_tokens(tokenize(text), names)]


@pytest.mark.parametrize("text, expected", [
    ("f( a? s( a b ) )", []),
    ("a", []),
    ("a?", []),
    ("s( a? )", ["last_child_condition"]),
    ("f( f( a b ) c )", ["nested_same_control"]),
    ("s( f( a b ) s( a b ) )", ["nested_same_control"]),
    ("a b", ["root_not_control"]),
    ("s( a ) )", ["after_root"]),
    ("s( a ) b", ["after_root"]),
    ("s( a", ["unclosed"]),
    ("s( )", ["empty_control"]),
    (")", ["extra_close"]),
    ("f( a? a? b )", ["repeated_condition"]),
    ("s( mov_pick0 b )", ["unknown_node"]),
    ("p3( a b )", ["parallel_threshold"]),
    ("x( a )", ["unknown_node"]),
])
def test_rules(text, expected):
    assert kinds(text) == expected


def test_every_problem_is_reported_with_position_and_suggestion():
    problems = validate_tokens(tokenize("s( f( f( move_pik0 a? ) ) a? a?"), KNOWN)
    got = {(p.kind, p.index) for p in problems}
    assert ("nested_same_control", 2) in got
    assert ("unknown_node", 3) in got
    assert ("last_child_condition", 4) in got
    assert ("repeated_condition", 8) in got
    assert ("unclosed", 9) in got
    msg = next(p.message for p in problems if p.kind == "unknown_node")
    assert "did you mean `move_pick0`" in msg


def test_check_tokens_raises_with_all_problems():
    with pytest.raises(TreeValidationError) as e:
        check_tokens(["s(", "zz", "a?", ")"], KNOWN)
    assert {p.kind for p in e.value.problems} == {"unknown_node", "last_child_condition"}


tokens = st.lists(st.sampled_from(["s(", "f(", ")", "a", "b", "a?", "b?", "zz"]), max_size=14)


@given(tokens)
@settings(max_examples=3000)
def test_fast_check_agrees_with_full_validator(toks):
    assert is_valid_tokens(toks, frozenset(KNOWN)) == (validate_tokens(toks, KNOWN) == [])


@given(st.lists(st.one_of(st.text(max_size=6), st.integers(), st.none()), max_size=12))
@settings(max_examples=500)
def test_validator_never_raises_on_arbitrary_lists(toks):
    validate_tokens(toks, KNOWN)
    validate_tokens(toks)
