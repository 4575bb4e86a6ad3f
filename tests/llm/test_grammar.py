"""Tests of build_gbnf: the grammar accepts exactly the valid trees it should.

The test carries its own small GBNF reader (only the subset build_gbnf
writes: literals, rule names, ( ), |, ?), a recogniser and a random sampler,
plus an independent checker of the tree rules, so it needs no llama.cpp.
"""

from __future__ import annotations

import ast
import random
import re
from functools import lru_cache

import pytest

from llmgpbt import ConfigError
from llmgpbt.llm._grammar import build_gbnf

ACTIONS = "localise up down tuck move_pick0 move_place pick place".split()
CONDITIONS = "have_block? cube0_placed? task_done?".split()

GOOD = [
    "f(", "task_done?", "s(", "localise", "up", "f(", "have_block?", "s(", "tuck",
    "move_pick0", ")", ")", "down", "pick", "move_place", "place", ")", ")",
]


# ---------------------------------------------------------------- GBNF subset


_TOKEN = re.compile(r'\s*(?:("(?:[^"\\]|\\.)*")|([A-Za-z0-9-]+)|(\(|\)|\||\?))')


def _lex(body: str) -> list[tuple[str, str]]:
    out, pos = [], 0
    body = body.rstrip()
    while pos < len(body):
        m = _TOKEN.match(body, pos)
        assert m, f"cannot read grammar at {body[pos:]!r}"
        if m.group(1):
            out.append(("lit", ast.literal_eval(m.group(1))))
        elif m.group(2):
            out.append(("ref", m.group(2)))
        else:
            out.append(("op", m.group(3)))
        pos = m.end()
    return out


def _parse_alts(toks, i):
    """alts := seq ('|' seq)* ; returns (("alt", [seq...]), i)."""
    seqs = []
    seq, i = _parse_seq(toks, i)
    seqs.append(seq)
    while i < len(toks) and toks[i] == ("op", "|"):
        seq, i = _parse_seq(toks, i + 1)
        seqs.append(seq)
    return ("alt", seqs), i


def _parse_seq(toks, i):
    items = []
    while i < len(toks) and toks[i] not in (("op", "|"), ("op", ")")):
        kind, val = toks[i]
        if (kind, val) == ("op", "("):
            item, i = _parse_alts(toks, i + 1)
            assert toks[i] == ("op", ")")
            i += 1
        else:
            assert kind in ("lit", "ref"), toks[i]
            item, i = (kind, val), i + 1
        if i < len(toks) and toks[i] == ("op", "?"):
            item, i = ("opt", item), i + 1
        items.append(item)
    return ("seq", items), i


def read_gbnf(text: str) -> dict:
    rules = {}
    for line in text.splitlines():
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        name, body = line.split("::=", 1)
        toks = _lex(body)
        expr, i = _parse_alts(toks, 0)
        assert i == len(toks)
        assert name.strip() not in rules, f"rule {name} defined twice"
        rules[name.strip()] = expr
    # every referenced rule exists
    def refs(e):
        if e[0] == "ref":
            yield e[1]
        elif e[0] in ("alt", "seq"):
            for x in e[1]:
                yield from refs(x)
        elif e[0] == "opt":
            yield from refs(e[1])
    for e in rules.values():
        for r in refs(e):
            assert r in rules, f"undefined rule {r}"
    return rules


def accepts(rules: dict, text: str) -> bool:
    @lru_cache(maxsize=None)
    def ends_rule(name: str, pos: int) -> frozenset:
        return frozenset(ends(rules[name], pos))

    def ends(e, pos):
        kind = e[0]
        if kind == "lit":
            return {pos + len(e[1])} if text.startswith(e[1], pos) else set()
        if kind == "ref":
            return ends_rule(e[1], pos)
        if kind == "opt":
            return {pos} | ends(e[1], pos)
        if kind == "alt":
            out = set()
            for s in e[1]:
                out |= ends(s, pos)
            return out
        cur = {pos}  # seq
        for item in e[1]:
            nxt = set()
            for p in cur:
                nxt |= ends(item, p)
            cur = nxt
            if not cur:
                break
        return cur

    return len(text) in ends_rule("root", 0)


def sample(rules: dict, rng: random.Random) -> str:
    out: list[str] = []

    def gen(e):
        kind = e[0]
        if kind == "lit":
            out.append(e[1])
        elif kind == "ref":
            gen(rules[e[1]])
        elif kind == "opt":
            if rng.random() < 0.6:
                gen(e[1])
        elif kind == "alt":
            gen(rng.choice(e[1]))
        else:
            for item in e[1]:
                gen(item)

    gen(rules["root"])
    return "".join(out)


# ------------------------------------------------- independent tree checker


def check_tree(tokens, actions, conditions, *, max_depth, min_children, max_children):
    """Raise AssertionError unless tokens are a tree obeying every rule."""
    pos = 0

    def node(parent_kind, depth):
        nonlocal pos
        assert pos < len(tokens), "unexpected end"
        t = tokens[pos]
        pos += 1
        if t in ("s(", "f("):
            assert t != parent_kind, f"{t} directly inside {parent_kind}"
            assert depth + 1 <= max_depth, "too deep"
            kids = []
            while True:
                assert pos < len(tokens), "unbalanced"
                if tokens[pos] == ")":
                    pos += 1
                    break
                kids.append(node(t, depth + 1))
            assert len(kids) >= min_children, "too few children"
            assert max_children is None or len(kids) <= max_children, "too many children"
            assert kids[-1] not in conditions, "condition as last child"
            for a, b in zip(kids, kids[1:]):
                assert not (a == b and a in conditions), "repeated condition"
            return t
        assert t not in (")", "p2("), f"unexpected {t}"
        assert t in actions or t in conditions, f"unknown name {t}"
        return t

    root = node(None, 0)
    assert pos == len(tokens), "tokens after the root"
    assert root in ("s(", "f("), "root is not a control node"


def to_tokens(text: str, form: str) -> list[str]:
    if form == "list":
        value = ast.literal_eval(text)
        assert isinstance(value, list)
        assert text == "[" + ", ".join(repr(t) for t in value) + "]"
        return value
    assert text == text.strip() and "  " not in text
    return text.split(" ")


def as_text(tokens, form):
    if form == "list":
        return "[" + ", ".join(f"'{t}'" for t in tokens) + "]"
    return " ".join(tokens)


# ---------------------------------------------------------------- the tests


@pytest.mark.parametrize("form", ["list", "compact"])
def test_good_tree_accepted(form):
    rules = read_gbnf(build_gbnf(ACTIONS, CONDITIONS, form=form))
    assert accepts(rules, as_text(GOOD, form))


def test_list_form_matches_benchmark_text():
    rules = read_gbnf(build_gbnf(ACTIONS, CONDITIONS))
    assert accepts(rules, "['f(', 'task_done?', 's(', 'localise', 'up', ')', ')']")
    assert not accepts(rules, "['f(', 'task_done?', 's(', 'localise', 'up', ')', ')'] ")
    assert not accepts(rules, "['f(','task_done?','s(','localise','up',')',')']")


@pytest.mark.parametrize(
    "tokens, why",
    [
        (["f(", "have_block?", "f(", "pick", "place", ")", ")"], "fallback in fallback"),
        (["s(", "up", "s(", "pick", "place", ")", ")"], "sequence in sequence"),
        (["s(", "pick", "have_block?", ")"], "condition last"),
        (["f(", "have_block?", "have_block?", "pick", ")"], "repeated condition"),
        (["f(", "pick", ")"], "one child"),
        (["s(", ")"], "no child"),
        (["s(", "pick", "jump", ")"], "unknown name"),
        (["s(", "pick", "place"], "unbalanced"),
        (["s(", "pick", "place", ")", ")"], "unbalanced"),
        (["pick"], "single action"),
        (["have_block?"], "single condition"),
        (["s(", "pick", "place", ")", "up"], "two roots"),
        (["p2(", "pick", "place", ")"], "parallel"),
    ],
)
@pytest.mark.parametrize("form", ["list", "compact"])
def test_invalid_trees_rejected(tokens, why, form):
    rules = read_gbnf(build_gbnf(ACTIONS, CONDITIONS, form=form))
    assert not accepts(rules, as_text(tokens, form)), why


def test_different_conditions_may_follow_each_other():
    rules = read_gbnf(build_gbnf(ACTIONS, CONDITIONS))
    ok = ["f(", "have_block?", "task_done?", "pick", ")"]
    assert accepts(rules, as_text(ok, "list"))


def test_depth_bound():
    def nested(depth):
        toks = ["pick"]
        for d in range(depth):
            kind = "s(" if d % 2 == 0 else "f("
            toks = [kind, "up"] + toks + [")"]
        return toks

    rules = read_gbnf(build_gbnf(ACTIONS, CONDITIONS, max_depth=3))
    assert accepts(rules, as_text(nested(3), "list"))
    assert not accepts(rules, as_text(nested(4), "list"))


def test_children_bounds():
    rules = read_gbnf(build_gbnf(ACTIONS, CONDITIONS, min_children=3, max_children=4))
    assert not accepts(rules, as_text(["s(", "up", "pick", ")"], "list"))
    assert accepts(rules, as_text(["s(", "up", "down", "pick", ")"], "list"))
    assert accepts(rules, as_text(["s(", "up", "down", "tuck", "pick", ")"], "list"))
    assert not accepts(rules, as_text(["s(", "up", "down", "tuck", "pick", "place", ")"], "list"))
    unbounded = read_gbnf(build_gbnf(ACTIONS, CONDITIONS, max_children=None))
    assert accepts(unbounded, as_text(["s("] + ["up", "have_block?"] * 20 + ["pick", ")"], "list"))


def test_leaf_root_option():
    rules = read_gbnf(build_gbnf(ACTIONS, CONDITIONS, allow_leaf_root=True))
    assert accepts(rules, "['pick']")
    assert not accepts(rules, "['have_block?']")


@pytest.mark.parametrize("form", ["list", "compact"])
@pytest.mark.parametrize(
    "opts",
    [
        {},
        {"max_depth": 2, "max_children": 3},
        {"max_depth": 3, "min_children": 1, "max_children": 5},
        {"max_depth": 4, "max_children": None},
    ],
)
def test_every_sampled_sentence_is_a_valid_tree(form, opts):
    rules = read_gbnf(build_gbnf(ACTIONS, CONDITIONS, form=form, **opts))
    limits = {"max_depth": 5, "min_children": 2, "max_children": 8} | opts
    rng = random.Random(1234)
    seen = set()
    for _ in range(300):
        text = sample(rules, rng)
        tokens = to_tokens(text, form)
        check_tree(tokens, ACTIONS, CONDITIONS, **limits)
        assert accepts(rules, text)
        seen.add(text)
    assert len(seen) > 250  # the sampler really explores


@pytest.mark.parametrize(
    "actions, conditions",
    [
        ([], ["c?"]),
        (["a?"], []),
        (["a"], ["c"]),
        (["a b"], []),
        (["a\\b"], []),
        (["it's"], []),
        (["a", "a"], []),
        (["s("], []),
        ([")"], []),
    ],
)
def test_bad_names_raise(actions, conditions):
    with pytest.raises(ConfigError):
        build_gbnf(actions, conditions)


def test_bad_options_raise():
    with pytest.raises(ConfigError):
        build_gbnf(ACTIONS, CONDITIONS, form="xml")
    with pytest.raises(ConfigError):
        build_gbnf(ACTIONS, CONDITIONS, max_depth=0)
    with pytest.raises(ConfigError):
        build_gbnf(ACTIONS, CONDITIONS, min_children=3, max_children=2)


def test_grammar_is_deterministic_and_compact():
    a = build_gbnf(ACTIONS, CONDITIONS)
    assert a == build_gbnf(ACTIONS, CONDITIONS)
    assert a.splitlines()[2].startswith("root ::= ")
    assert len(a) < 60_000


@pytest.mark.parametrize("form", ["list", "compact"])
def test_distinct_neighbours_forbids_a_leaf_repeated_at_once(form):
    rules = read_gbnf(build_gbnf(ACTIONS, CONDITIONS, form=form, max_depth=4, max_children=7,
                                 distinct_neighbours=True))
    assert accepts(rules, as_text(GOOD, form))
    for bad in (["s(", "place", "place", ")"], ["f(", "have_block?", "s(", "up", "up", "pick", ")", ")"],
                ["s(", "up", "have_block?", "pick", "pick", ")"]):
        assert not accepts(rules, as_text(bad, form)), bad
    assert accepts(rules, as_text(["s(", "up", "f(", "have_block?", "up", ")", "up", ")"], form))
    rng = random.Random(7)
    seen = set()
    for _ in range(200):
        tokens = to_tokens(sample(rules, rng), form)
        check_tree(tokens, ACTIONS, CONDITIONS, max_depth=4, min_children=2, max_children=7)
        assert all(a != b or a in ("s(", "f(", ")") for a, b in zip(tokens, tokens[1:])), tokens
        seen.add(tuple(tokens))
    assert len(seen) > 150
