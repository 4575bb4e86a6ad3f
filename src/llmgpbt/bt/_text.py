"""Text forms of a tree: compact tokens, token lists, functional form.

Nothing here evaluates its input: every form is read by a small tokenizer
and, for the functional form, a recursive-descent parser.
"""

from __future__ import annotations

import re
from typing import Collection

from .._errors import ParseError, Problem
from ._catalogue import SkillCatalogue
from ._tree import (
    CLOSE,
    FALLBACK,
    SEQUENCE,
    Action,
    Condition,
    Fallback,
    Node,
    Parallel,
    Sequence,
    from_tokens,
    parallel_token,
    to_tokens,
)
from ._validate import validate_tokens

__all__ = [
    "parse",
    "parse_tokens",
    "tokenize",
    "tokenize_compact",
    "tokenize_list",
    "tokenize_functional",
    "to_compact",
    "to_functional",
]

_NAME = r"[A-Za-z_][A-Za-z0-9_\-]*\??"
# any `word(` is read as a control token so the validator can name it ("unknown control node")
_COMPACT_TOKEN = re.compile(rf"\s*(?:(?P<open>[A-Za-z_][A-Za-z0-9_]*\()|(?P<close>\))|(?P<name>{_NAME}))")
_LIST_TOKEN = re.compile(r"""\s*(?:(?P<punct>[\[\],])|'(?P<sq>[^'\\\n]*)'|"(?P<dq>[^"\\\n]*)")""")
_FUNC_TOKEN = re.compile(rf"\s*(?:(?P<punct>[(),])|(?P<int>\d+)|(?P<name>{_NAME}))")

#: functional-form names accepted for each control node (BehaviorTree.CPP / py_trees spellings too)
_FUNCTIONAL_NAMES = {
    "sequence": "s",
    "reactivesequence": "s",
    "fallback": "f",
    "selector": "f",
    "reactivefallback": "f",
    "parallel": "p",
}


def _syntax(message: str, offset: int) -> ParseError:
    return ParseError([Problem("syntax", message, offset)])


def tokenize_compact(text: str) -> tuple[str, ...]:
    """``'f( a? s( b c ) )'`` -> tokens; ``s(``/``f(`` may touch the next name."""
    out: list[str] = []
    pos = 0
    n = len(text)
    while pos < n:
        if text[pos:].strip() == "":
            break
        m = _COMPACT_TOKEN.match(text, pos)
        if not m:
            bad = text[pos:].lstrip()[:20]
            raise _syntax(f"unexpected text {bad!r}: expected a node name, `s(`, `f(`, `p<z>(` or `)`", pos + len(text[pos:]) - len(text[pos:].lstrip()))
        out.append(m.group("open") or m.group("close") or m.group("name"))
        pos = m.end()
    if not out:
        raise ParseError([Problem("empty", "the text holds no tree")])
    return tuple(out)


def tokenize_list(text: str) -> tuple[str, ...]:
    """``"['f(', 'a?', ')']"`` (Python or JSON list of strings) -> tokens."""
    pos = 0
    n = len(text)
    out: list[str] = []
    state = "start"  # start -> item|end -> comma|end ...
    while pos < n:
        if text[pos:].strip() == "":
            break
        m = _LIST_TOKEN.match(text, pos)
        if not m:
            at = pos + len(text[pos:]) - len(text[pos:].lstrip())
            raise _syntax(f"unexpected {text[at:at + 15]!r} in a list of strings: expected a quoted node name, `,` or `]`", at)
        at = m.start() + len(m.group(0)) - len(m.group(0).lstrip())
        p = m.group("punct")
        if state == "start":
            if p != "[":
                raise _syntax("a token list starts with `[`", at)
            state = "item"
        elif state == "done":
            raise _syntax("text after the closing `]`", at)
        elif p == "]":
            if state == "item" and out:
                pass  # trailing comma is fine
            state = "done"
        elif p == ",":
            if state != "comma":
                raise _syntax("`,` where a quoted node name was expected", at)
            state = "item"
        elif p == "[":
            raise _syntax("nested lists are not a tree: expected a flat list of strings", at)
        else:
            if state != "item":
                raise _syntax("two strings without a `,` between them", at)
            value = m.group("sq") if m.group("sq") is not None else m.group("dq")
            out.append(value.strip())
            state = "comma"
        pos = m.end()
    if state != "done":
        raise _syntax("the list is not closed: expected `]`", n)
    if not out:
        raise ParseError([Problem("empty", "the list holds no tokens")])
    return tuple(out)


def tokenize_functional(text: str) -> tuple[str, ...]:
    """``'Fallback(a?, Sequence(b, c))'`` / ``'Parallel(2, a, b)'`` -> tokens."""
    lexemes: list[tuple[str, str, int]] = []
    pos = 0
    n = len(text)
    while pos < n:
        if text[pos:].strip() == "":
            break
        m = _FUNC_TOKEN.match(text, pos)
        if not m:
            at = pos + len(text[pos:]) - len(text[pos:].lstrip())
            raise _syntax(f"unexpected {text[at:at + 15]!r}: expected a node, `(`, `,` or `)`", at)
        at = m.start() + len(m.group(0)) - len(m.group(0).lstrip())
        kind = "punct" if m.group("punct") else ("int" if m.group("int") else "name")
        lexemes.append((kind, m.group(kind), at))
        pos = m.end()
    out: list[str] = []
    i = 0

    def peek() -> tuple[str, str, int]:
        return lexemes[i] if i < len(lexemes) else ("end", "", n)

    def node() -> None:
        nonlocal i
        kind, value, at = peek()
        if kind != "name":
            raise _syntax(f"expected a node, found {value or 'the end'!r}", at)
        i += 1
        if peek()[1] != "(":
            out.append(value)
            return
        control = _FUNCTIONAL_NAMES.get(value.lower())
        if control is None:
            raise _syntax(f"unknown control node {value!r}: expected Sequence, Fallback or Parallel", at)
        i += 1
        if control == "p":
            k, v, a = peek()
            if k != "int":
                raise _syntax("Parallel needs its success threshold first: Parallel(2, a, b, ...)", a)
            i += 1
            out.append(parallel_token(int(v)))
            if peek()[1] == ",":
                i += 1
        else:
            out.append(SEQUENCE if control == "s" else FALLBACK)
        while True:
            if peek()[1] == ")":
                i += 1
                out.append(CLOSE)
                return
            node()
            k, v, a = peek()
            if v == ",":
                i += 1
            elif v != ")":
                raise _syntax(f"expected `,` or `)` after a child, found {v or 'the end'!r}", a)

    node()
    if i != len(lexemes):
        raise _syntax(f"text after the tree: {lexemes[i][1]!r}", lexemes[i][2])
    return tuple(out)


_FUNCTIONAL_START = re.compile(r"\s*([A-Za-z]+)\s*\(")


def tokenize(text: str) -> tuple[str, ...]:
    """Tokens of a tree in any of the three text forms (detected)."""
    stripped = text.strip()
    if not stripped:
        raise ParseError([Problem("empty", "the text holds no tree")])
    if stripped[0] == "[":
        return tokenize_list(stripped)
    m = _FUNCTIONAL_START.match(stripped)
    if m and m.group(1).lower() in _FUNCTIONAL_NAMES:
        return tokenize_functional(stripped)
    return tokenize_compact(stripped)


def parse_tokens(tokens, names: "SkillCatalogue | Collection[str] | None" = None) -> Node:
    """A tree from a token list, after validation (raises :class:`ParseError` with every problem)."""
    problems = validate_tokens(tokens, names)
    if problems:
        raise ParseError(problems)
    return from_tokens(tuple(tokens))


def parse(text: str, names: "SkillCatalogue | Collection[str] | None" = None) -> Node:
    """A tree from text in compact, list or functional form."""
    return parse_tokens(tokenize(text), names)


def to_compact(node: Node) -> str:
    """``'f( task_done? s( localise up ) )'``."""
    return " ".join(to_tokens(node))


def to_functional(node: Node) -> str:
    """``'Fallback(task_done?, Sequence(localise, up))'``."""
    if isinstance(node, (Action, Condition)):
        return node.name
    inner = ", ".join(to_functional(c) for c in node.children)
    if isinstance(node, Sequence):
        return f"Sequence({inner})"
    if isinstance(node, Fallback):
        return f"Fallback({inner})"
    assert isinstance(node, Parallel)
    return f"Parallel({node.threshold}, {inner})"
