"""Reading trees out of free LLM text, and fuzzing the reader with mutated real answers."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from llmgpbt import LlmgpbtError, ParseError
from llmgpbt.llm import ExtractionError, check_answer, extract_tree
from llmgpbt.world import make_world

TOKENS = ("f(", "cube0_placed?", "s(", "localise", "tuck", "up", "move_pick0", "down", "pick", ")", ")")
LIST = "['f(', 'cube0_placed?', 's(', 'localise', 'tuck', 'up', 'move_pick0', 'down', 'pick', ')', ')']"
COMPACT = "f( cube0_placed? s( localise tuck up move_pick0 down pick ) )"
FUNCTIONAL = "Fallback(cube0_placed?, Sequence(localise, tuck, up, move_pick0, down, pick))"
JSON = json.dumps(list(TOKENS))

_SHARED = Path(os.environ.get("LLMGPBT_SHARED", Path(__file__).resolve().parents[3] / "shared")) / "data" / "llm-responses"
REAL = [r for f in sorted(_SHARED.glob("*.json")) for r in json.loads(f.read_text())["responses"]] if _SHARED.is_dir() else []
SEEDS = REAL or [LIST, "```python\n" + LIST + "\n```", COMPACT, FUNCTIONAL]


@pytest.mark.parametrize("text,form", [
    (LIST, "list"), (JSON, "list"), (COMPACT, "compact"), (FUNCTIONAL, "functional"),
    ("```python\n" + LIST + "\n```", "list"), ("```\n" + COMPACT + "\n```", "compact"),
    ("  \n" + LIST + "\n\n", "list"), ("```json\n" + JSON + "```", "list"),
    ("Selector(cube0_placed?, ReactiveSequence(localise, tuck, up, move_pick0, down, pick))", "functional"),
])
def test_forms_without_prose(text, form):
    ex = extract_tree(text, allow_prose=False)
    assert ex.tokens == TOKENS and ex.form == form and ex.extra_text == ""


@pytest.mark.parametrize("body", [LIST, JSON, COMPACT, FUNCTIONAL])
def test_prose_around_the_tree(body):
    text = f"Here is the behavior tree for the task:\n\n```python\n{body}\n```\n\nIt first checks the goal."
    ex = extract_tree(text)
    assert ex.tokens == TOKENS
    assert text[ex.start:ex.end] == body
    assert "Here is the behavior tree" in ex.extra_text and "checks the goal" in ex.extra_text
    with pytest.raises(ExtractionError) as info:
        extract_tree(text, allow_prose=False)
    assert [p.kind for p in info.value.problems] == ["extra_text"]
    assert "answer with the tree only" in str(info.value)


def test_prose_without_fence():
    ex = extract_tree(f"Sure! The tree is {LIST}. Hope this helps.")
    assert ex.tokens == TOKENS and not ex.fenced


def test_same_tree_twice_is_one_tree():
    assert extract_tree(f"{LIST}\nor, compactly,\n{COMPACT}").tokens == TOKENS


@pytest.mark.parametrize("text,kind", [
    ("", "no_tree"), ("   \n", "no_tree"), ("I am sorry, I cannot plan this task.", "no_tree"),
    ("[1, 2, 3]", "no_tree"),
    (f"{LIST} or maybe ['s(', 'localise', 'up', ')']", "several_trees"),
    ("['f(', 'a?', 'b' ')']", "syntax"), ("The tree: ['f(', 'a?', 'b'", "syntax"),
    ("Fallback(a?, Sequence(b, c)", "syntax"), ("x" * 300_000, "too_long"),
    ("Sequence(a, " * 200 + "b" + ")" * 200, "too_deep"),
])
def test_precise_errors(text, kind):
    with pytest.raises(ExtractionError) as info:
        extract_tree(text)
    assert info.value.problems[0].kind == kind
    assert isinstance(info.value, ParseError) and isinstance(info.value, LlmgpbtError)


def test_syntax_offsets_point_into_the_answer():
    text = "The tree: ['f(', 'a?', 'b' 'c', ')']"
    with pytest.raises(ExtractionError) as info:
        extract_tree(text)
    p = info.value.problems[0]
    assert p.kind == "syntax" and text[p.index:].startswith("'c'")


def test_check_answer_reports_validation_problems():
    cat = make_world("office").catalogue
    tokens, problems = check_answer("['f(', 'cube0_placed?', 's(', 'localise', 'mvoe_pick0', ')']", cat)
    assert tokens is not None
    kinds = sorted(p.kind for p in problems)
    assert kinds == ["unclosed", "unknown_node"]
    assert any("did you mean `move_pick0`" in p.message for p in problems)
    assert check_answer(LIST, cat) == (TOKENS, [])
    assert check_answer("no tree", cat)[0] is None


def test_real_answers_are_read(responses_dir):
    """Every recorded answer (fenced or not) is one valid tree over its scenario's skills."""
    for f in sorted(responses_dir.glob("*.json")):
        data = json.loads(f.read_text())
        cat = make_world("office", scenario=data["scenario"]).catalogue
        for r in data["responses"]:
            tokens, problems = check_answer(r, cat)
            assert problems == [] and tokens


# ---------------------------------------------------------------- fuzzing

_NOISE = st.sampled_from(["[", "]", "(", ")", "'", '"', ",", "`", "```", "\n", " ", "s(", "f(", "p2(", "?",
                          "Sequence(", "Fallback(", "here is", "\\", "\x00", "é", "[[", "'])"])


@st.composite
def mutated(draw):
    text = draw(st.sampled_from(SEEDS))
    for _ in range(draw(st.integers(0, 6))):
        op = draw(st.sampled_from(["delete", "insert", "replace", "cut", "dup", "wrap"]))
        i = draw(st.integers(0, len(text)))
        j = draw(st.integers(i, min(len(text), i + 20)))
        if op == "delete":
            text = text[:i] + text[j:]
        elif op == "insert":
            text = text[:i] + draw(_NOISE) + text[i:]
        elif op == "replace":
            text = text[:i] + draw(st.text(max_size=5)) + text[j:]
        elif op == "cut":
            text = text[:i]
        elif op == "dup":
            text = text[:j] + text[i:j] + text[j:]
        else:
            text = draw(st.text(max_size=30)) + text + draw(st.text(max_size=30))
    return text


CAT = make_world("office", scenario=2).catalogue


@settings(max_examples=600, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated(), st.booleans())
def test_fuzz_mutated_real_answers(text, allow_prose):
    try:
        ex = extract_tree(text, allow_prose=allow_prose)
    except ExtractionError as exc:
        assert exc.problems and all(p.kind for p in exc.problems)
    else:
        assert ex.tokens and all(isinstance(t, str) for t in ex.tokens)
        assert 0 <= ex.start <= ex.end <= len(text)
    tokens, problems = check_answer(text, CAT, allow_prose=allow_prose)
    assert tokens is not None or problems


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=400))
def test_fuzz_arbitrary_text(text):
    try:
        extract_tree(text)
    except ExtractionError:
        pass


def test_pathological_inputs_are_fast():
    import time

    for text in ["[" * 50_000, "['" * 30_000, "f(" * 50_000, "f(x) " * 20_000, "Sequence(" * 30_000,
                 "'" * 100_000, "s( a " * 30_000, "Sequence(a, " * 3000 + "b" + ")" * 3000,
                 "x " + "Fallback(Sequence(" * 2000 + "a" + "))" * 2000, "s( f( " * 2000 + "a" + " ) )" * 2000]:
        t0 = time.perf_counter()
        try:
            extract_tree(text)
        except ExtractionError:
            pass
        assert time.perf_counter() - t0 < 2.0, text[:20]
