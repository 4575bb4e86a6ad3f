import pytest
from hypothesis import given, settings, strategies as st

from llmgpbt import ParseError
from llmgpbt.bt import (
    Action, Condition, Fallback, Parallel, Sequence, depth, parse, size, to_compact,
    to_functional, to_tokens, tokenize,
)

S1 = "f( task_done? s( localise up f( have_block? s( tuck move_pick0 ) ) down pick move_place place ) )"


def test_three_forms_agree():
    t = parse(S1)
    assert parse(str(list(to_tokens(t)))) == t
    assert parse(to_functional(t)) == t
    assert to_compact(t) == S1
    assert size(t) == 14 and depth(t) == 5


def test_functional_spellings_and_parallel():
    t = parse("ReactiveFallback(a?, Selector_not? , Parallel(2, x, y, z))".replace("Selector_not? , ", ""))
    assert t == Fallback((Condition("a?"), Parallel(2, (Action("x"), Action("y"), Action("z")))))
    assert to_tokens(t) == ("f(", "a?", "p2(", "x", "y", "z", ")", ")")


def test_compact_tokens_may_touch():
    assert tokenize("f(a? s(b c))") == ("f(", "a?", "s(", "b", "c", ")", ")")


@pytest.mark.parametrize("text, where", [
    ("['f(', 'a?', b]", 13),
    ("['f(' 'a?']", 6),
    ("['f(', 'a?'", 11),
    ("Sequence(a b)", 11),
    ("Sequence(a, Blah(b))", 12),
    ("f( a? $ b )", 6),
])
def test_syntax_errors_say_where(text, where):
    with pytest.raises(ParseError) as e:
        tokenize(text)
    assert e.value.problems[0].index == where
    assert f"character {where}" in str(e.value)


def test_list_form_with_double_quotes_and_trailing_comma():
    assert tokenize('["s(", "a", "b", ")",]') == ("s(", "a", "b", ")")


names = st.sampled_from(["a", "b", "move_pick0", "pick"])
conds = st.sampled_from(["x?", "y?", "task_done?"])


def _trees(max_leaves=12):
    leaf = st.one_of(names.map(Action), conds.map(Condition))

    def extend(children):
        kids = st.lists(children, min_size=1, max_size=4).map(tuple)
        return st.one_of(
            kids.map(Sequence), kids.map(Fallback),
            kids.flatmap(lambda k: st.integers(1, len(k)).map(lambda z: Parallel(z, k))),
        )

    return st.recursive(leaf, extend, max_leaves=max_leaves)


@given(_trees())
@settings(max_examples=300)
def test_print_parse_roundtrip(tree):
    # every printed form reads back as the same tree (structure only; validity is separate)
    from llmgpbt.bt import from_tokens
    assert from_tokens(tokenize(to_compact(tree))) == tree
    assert from_tokens(tokenize(str(list(to_tokens(tree))))) == tree
    assert from_tokens(tokenize(to_functional(tree))) == tree


@given(st.text(max_size=80))
@settings(max_examples=500)
def test_tokenize_raises_only_parse_error(text):
    try:
        parse(text)
    except ParseError:
        pass
