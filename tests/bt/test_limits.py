"""Tree limits: linear-time readers, no recursion past the limits, capped problem lists."""

import random
import time

import pytest
from hypothesis import given, settings, strategies as st

from llmgpbt import ParseError, TreeValidationError
from llmgpbt.bt import (
    MAX_DEPTH, MAX_NAME_CHARS, MAX_PROBLEMS, MAX_TEXT_CHARS, MAX_TOKENS, check_tree_limits, depth,
    from_tokens, parse, random_tokens, size, split_leaves, to_compact, to_functional, to_tokens, tokenize,
    tokenize_compact, tokenize_functional, tokenize_list, validate_tokens, walk,
)

LEAVES = split_leaves(("a", "b", "move_pick0", "pick", "x?", "y?", "task_done?"))


def nested(levels: int, form: str) -> str:
    if form == "compact":
        return "s( f( " * (levels // 2) + "a" + " )" * (levels // 2 * 2)
    if form == "functional":
        return "Sequence(Fallback(" * (levels // 2) + "a" + "))" * (levels // 2)
    return str(["s(", "f("] * (levels // 2) + ["a"] + [")"] * (levels // 2 * 2))


def test_deepest_allowed_tree_reads_in_every_form():
    # 2 * 99 control levels and a leaf: depth 199 < MAX_DEPTH
    for form in ("compact", "functional", "list"):
        tree = parse(nested(198, form))
        assert depth(tree) == 199


@pytest.mark.parametrize("levels", [MAX_DEPTH, 500, 990, 5000, 100_000])
@pytest.mark.parametrize("form", ["compact", "functional", "list"])
def test_too_deep_is_a_parse_error_naming_the_limit(levels, form):
    text = nested(levels, form)
    t0 = time.monotonic()
    with pytest.raises(ParseError) as info:
        tokenize(text) if len(text) <= MAX_TEXT_CHARS else parse(text)
    assert time.monotonic() - t0 < 2
    kinds = {p.kind for p in info.value.problems}
    assert kinds <= {"too_deep", "too_long", "too_many_tokens"}
    assert f"{MAX_DEPTH} levels" in str(info.value) or "limit" in str(info.value)


def test_tokenize_is_linear_time():
    # 9,000 tokens spread over almost MAX_TEXT_CHARS characters: the old reader took seconds here
    body = " ".join(["a"] * 8998)
    text = "s(" + " " * (MAX_TEXT_CHARS - len(body) - 10) + body + " )"
    for reader in (tokenize, tokenize_compact):
        t0 = time.monotonic()
        assert len(reader(text)) == 9000
        assert time.monotonic() - t0 < 0.5
    listed = str(["s("] + ["a"] * 8000 + [")"])
    func = "Sequence(" + ", ".join(["a"] * 8000) + ")"
    t0 = time.monotonic()
    assert len(tokenize_list(listed)) == 8002 and len(tokenize_functional(func)) == 8002
    assert time.monotonic() - t0 < 0.5


@pytest.mark.parametrize("text, kind", [
    ("a " * (MAX_TEXT_CHARS // 2 + 1), "too_long"),
    ("s( " + "a " * MAX_TOKENS + ")", "too_many_tokens"),
    ("s( " + "x" * (MAX_NAME_CHARS + 1) + " )", "name_too_long"),
    (str(["s(", "y" * (MAX_NAME_CHARS + 1), ")"]), "name_too_long"),
    ("Sequence(" + "z" * 50_000 + ")", "name_too_long"),
])
def test_over_limit_text_is_refused_fast(text, kind):
    t0 = time.monotonic()
    with pytest.raises(ParseError) as info:
        parse(text)
    assert time.monotonic() - t0 < 0.5
    assert info.value.problems[0].kind == kind
    assert len(str(info.value)) < 500  # a huge name is never printed back whole


def test_limits_do_not_apply_to_valid_large_trees_built_in_code():
    # the validator and the builders work at any size and depth (no recursion)
    levels = 50_000
    tokens = ["s(", "f("] * (levels // 2) + ["a"] + [")"] * levels
    assert validate_tokens(tokens) == []
    node = from_tokens(tokens)
    assert depth(node) == levels + 1 and size(node) == levels + 1
    assert to_tokens(node) == tuple(tokens)
    assert to_compact(node) == " ".join(tokens)
    functional = to_functional(node)
    assert functional.startswith("Sequence(Fallback(Sequence(") and functional.endswith("a" + ")" * levels)
    assert sum(1 for _ in walk(node)) == levels + 1
    with pytest.raises(TreeValidationError) as info:
        check_tree_limits(tokens)
    assert info.value.problems[0].kind == "too_deep"


def test_from_tokens_malformed_is_a_typed_error():
    for bad in (["s(", "a"], [")"], ["s(", "a", ")", "b"], [], ["s(", 3, ")"]):
        with pytest.raises(TreeValidationError):
            from_tokens(bad)


def test_problem_lists_are_capped():
    tokens = ["s("] + [f"nope{i}" for i in range(5000)] + [")"]
    t0 = time.monotonic()
    problems = validate_tokens(tokens, {"a", "b"})
    assert time.monotonic() - t0 < 1
    assert len(problems) == MAX_PROBLEMS + 1
    assert problems[-1].kind == "more_problems" and f"{5000 - MAX_PROBLEMS} more" in problems[-1].message
    assert "did you mean" in problems[0].message or "not a skill" in problems[0].message


# -- property tests -----------------------------------------------------------

@given(st.integers(1, 15), st.integers(0, 2**32), st.sampled_from([0.0, 0.5]))
@settings(max_examples=200, deadline=None)
def test_random_trees_round_trip_through_every_form(n, seed, p_parallel):
    tokens = random_tokens(n, LEAVES, random.Random(seed), p_parallel=p_parallel)
    node = parse(" ".join(tokens))
    assert to_tokens(node) == tokens
    assert parse(to_functional(node)) == node
    assert parse(str(list(tokens))) == node
    assert parse(to_compact(node)) == node


_PIECES = st.sampled_from(["s(", "f(", "p2(", ")", "a", "b?", "[", "]", ",", "'", '"', "Sequence(", "Parallel(",
                           "Fallback(", "2", " ", "\n", "$", "foo(", "x" * 120, "(" * 50, ")" * 50])


@given(st.lists(_PIECES, max_size=60).map("".join) | st.text(max_size=200))
@settings(max_examples=1500, deadline=None)
def test_garbage_gives_only_parse_errors(text):
    for reader in (parse, tokenize, tokenize_compact, tokenize_list, tokenize_functional):
        try:
            reader(text)
        except ParseError:
            pass


@given(st.integers(150, 3000), st.sampled_from(["compact", "functional", "list"]))
@settings(max_examples=60, deadline=None)
def test_deep_nesting_is_read_or_refused_never_recursion(levels, form):
    text = nested(levels, form)
    try:
        node = parse(text)
    except ParseError as exc:
        assert exc.problems[0].kind == "too_deep"
    else:
        assert depth(node) <= MAX_DEPTH
