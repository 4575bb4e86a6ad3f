"""Text forms of a tree: compact tokens, token lists, functional form.

Nothing here evaluates its input.  Every reader is a linear scan (no
slicing of the rest of the text per token, no recursion): the text length,
the token count, the nesting and the name length are checked as the scan
goes (:mod:`._limits`), so an over-limit input is refused at once with a
:class:`ParseError` that names the limit.
"""

from __future__ import annotations

import re
from typing import Collection

from .._errors import ParseError, Problem
from ._catalogue import SkillCatalogue
from ._limits import MAX_TEXT_CHARS, TreeBudget, shorten
from ._tree import CLOSE, FALLBACK, SEQUENCE, Node, from_tokens, parallel_threshold, parallel_token, to_tokens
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
    "text_form",
    "COMPACT_TOKEN",
    "COMPACT_START",
    "FUNCTIONAL_START",
    "LIST_START",
]

#: functional-form names accepted for each control node (BehaviorTree.CPP / py_trees spellings too)
_FUNCTIONAL_NAMES = {
    "sequence": "s",
    "reactivesequence": "s",
    "fallback": "f",
    "selector": "f",
    "reactivefallback": "f",
    "parallel": "p",
}

_NAME = r"[A-Za-z_][A-Za-z0-9_\-]*+\??"
#: one compact-form token after optional blanks; any `word(` is read as a control token so the
#: validator can name it ("unknown control node")
COMPACT_TOKEN = re.compile(rf"\s*+(?:(?P<open>[A-Za-z_][A-Za-z0-9_]*+\()|(?P<close>\))|(?P<name>{_NAME}))")
#: where a compact-form tree starts in free text: a known control token not glued to a word
COMPACT_START = re.compile(r"(?<![\w?'\"])(?:[sf]|p\d+)\(")
#: where a functional-form tree starts: a control node's name and `(`
FUNCTIONAL_START = re.compile(
    r"(?<![\w?])(" + "|".join(sorted(_FUNCTIONAL_NAMES, key=len, reverse=True)) + r")\s*\(", re.I)
#: where a token list starts: `[` and a quote
LIST_START = re.compile(r"\[\s*['\"]")
_LIST_TOKEN = re.compile(r"""\s*+(?:(?P<punct>[\[\],])|'(?P<sq>[^'\\\n]*+)'|"(?P<dq>[^"\\\n]*+)")""")
_FUNC_TOKEN = re.compile(rf"\s*+(?:(?P<punct>[(),])|(?P<int>\d+)|(?P<name>{_NAME}))")
_SPACE = re.compile(r"\s*+")


def _syntax(message: str, offset: int) -> ParseError:
    return ParseError([Problem("syntax", message, offset)])


def _check_length(text: str) -> None:
    if len(text) > MAX_TEXT_CHARS:
        raise ParseError([Problem("too_long", f"the tree text has {len(text)} characters: "
                                  f"the limit is {MAX_TEXT_CHARS}")])


class _Tokens:
    """Tokens read so far, with the limits checked on every token."""

    __slots__ = ("out", "budget")

    def __init__(self) -> None:
        self.out: list[str] = []
        self.budget = TreeBudget()

    def add(self, token: str, at: int) -> None:
        problem = self.budget.over(token)
        if problem is not None:
            raise ParseError([Problem(problem.kind, f"{problem.message} (at character {at})", None, problem.token)])
        self.out.append(token)


def _next_at(text: str, pos: int) -> int:
    """Position of the next non-blank character at or after ``pos`` (``len(text)`` if none)."""
    return _SPACE.match(text, pos).end()  # type: ignore[union-attr]


def tokenize_compact(text: str) -> tuple[str, ...]:
    """``'f( a? s( b c ) )'`` -> tokens; ``s(``/``f(`` may touch the next name."""
    _check_length(text)
    tokens = _Tokens()
    n = len(text)
    pos = _next_at(text, 0)
    while pos < n:
        m = COMPACT_TOKEN.match(text, pos)
        if not m:
            raise _syntax(f"unexpected text {text[pos:pos + 20]!r}: expected a node name, `s(`, `f(`, `p<z>(` or `)`",
                          pos)
        tokens.add(m.group("open") or m.group("close") or m.group("name"), pos)
        pos = _next_at(text, m.end())
    if not tokens.out:
        raise ParseError([Problem("empty", "the text holds no tree")])
    return tuple(tokens.out)


def _list_step(state: str, punct: str | None, at: int) -> str:
    """The list reader's next state after a punctuation mark or (``punct is None``) a string."""
    if state == "start":
        if punct != "[":
            raise _syntax("a token list starts with `[`", at)
        return "item"
    if state == "done":
        raise _syntax("text after the closing `]`", at)
    if punct == "]":
        return "done"  # a trailing comma is fine
    if punct == ",":
        if state != "comma":
            raise _syntax("`,` where a quoted node name was expected", at)
        return "item"
    if punct == "[":
        raise _syntax("nested lists are not a tree: expected a flat list of strings", at)
    if state != "item":
        raise _syntax("two strings without a `,` between them", at)
    return "comma"


def tokenize_list(text: str) -> tuple[str, ...]:
    """``"['f(', 'a?', ')']"`` (Python or JSON list of strings) -> tokens."""
    _check_length(text)
    tokens = _Tokens()
    n = len(text)
    state = "start"  # start -> item|done -> comma|done ...
    pos = _next_at(text, 0)
    while pos < n:
        m = _LIST_TOKEN.match(text, pos)
        if not m:
            raise _syntax(f"unexpected {text[pos:pos + 15]!r} in a list of strings: expected a quoted node name, "
                          "`,` or `]`", pos)
        punct = m.group("punct")
        state = _list_step(state, punct, pos)
        if punct is None:
            value = m.group("sq") if m.group("sq") is not None else m.group("dq")
            tokens.add(value.strip(), pos)
        pos = _next_at(text, m.end())
    if state != "done":
        raise _syntax("the list is not closed: expected `]`", n)
    if not tokens.out:
        raise ParseError([Problem("empty", "the list holds no tokens")])
    return tuple(tokens.out)


class _FunctionalReader:
    """An iterative reader of the functional form (an explicit stack of open control nodes)."""

    def __init__(self, text: str) -> None:
        self.n = len(text)
        self.lexemes = self._lex(text)
        self.i = 0
        self.tokens = _Tokens()
        self.open = 0

    @staticmethod
    def _lex(text: str) -> list[tuple[str, str, int]]:
        lexemes: list[tuple[str, str, int]] = []
        n = len(text)
        pos = _next_at(text, 0)
        while pos < n:
            m = _FUNC_TOKEN.match(text, pos)
            if not m:
                raise _syntax(f"unexpected {text[pos:pos + 15]!r}: expected a node, `(`, `,` or `)`", pos)
            kind = "punct" if m.group("punct") else ("int" if m.group("int") else "name")
            lexemes.append((kind, m.group(kind), pos))
            pos = _next_at(text, m.end())
        return lexemes

    def peek(self) -> tuple[str, str, int]:
        return self.lexemes[self.i] if self.i < len(self.lexemes) else ("end", "", self.n)

    def close(self, at: int) -> None:
        self.i += 1
        self.open -= 1
        self.tokens.add(CLOSE, at)

    def read(self) -> tuple[str, ...]:
        state = "node"  # "node": a node (or `)` inside a control node) is expected; "after": `,` or `)`
        while state != "end":
            state = self._after() if state == "after" else self._node()
        if self.i != len(self.lexemes):
            _, value, at = self.lexemes[self.i]
            raise _syntax(f"text after the tree: {shorten(value)!r}", at)
        return tuple(self.tokens.out)

    def _after(self) -> str:
        if not self.open:
            return "end"
        _, value, at = self.peek()
        if value == ",":
            self.i += 1
            return "node"
        if value == ")":
            self.close(at)
            return "after"
        raise _syntax(f"expected `,` or `)` after a child, found {shorten(value) or 'the end'!r}", at)

    def _node(self) -> str:
        kind, value, at = self.peek()
        if self.open and value == ")":  # an empty control node, or a trailing comma
            self.close(at)
            return "after"
        if kind != "name":
            raise _syntax(f"expected a node, found {shorten(value) or 'the end'!r}", at)
        self.i += 1
        if self.peek()[1] != "(":
            self.tokens.add(value, at)
            return "after"
        control = _FUNCTIONAL_NAMES.get(value.lower())
        if control is None:
            raise _syntax(f"unknown control node {shorten(value)!r}: expected Sequence, Fallback or Parallel", at)
        self.i += 1
        if control == "p":
            self.tokens.add(self._threshold(), at)
        else:
            self.tokens.add(SEQUENCE if control == "s" else FALLBACK, at)
        self.open += 1
        return "node"

    def _threshold(self) -> str:
        k, v, a = self.peek()
        if k != "int":
            raise _syntax("Parallel needs its success threshold first: Parallel(2, a, b, ...)", a)
        self.i += 1
        if self.peek()[1] == ",":
            self.i += 1
        return parallel_token(int(v))


def tokenize_functional(text: str) -> tuple[str, ...]:
    """``'Fallback(a?, Sequence(b, c))'`` / ``'Parallel(2, a, b)'`` -> tokens."""
    _check_length(text)
    return _FunctionalReader(text).read()


def text_form(text: str) -> str:
    """Which text form ``text`` is in: ``"list"``, ``"functional"`` or ``"compact"``."""
    stripped = text.lstrip()
    if stripped.startswith("["):
        return "list"
    if FUNCTIONAL_START.match(stripped):
        return "functional"
    return "compact"


def tokenize(text: str) -> tuple[str, ...]:
    """Tokens of a tree in any of the three text forms (detected by :func:`text_form`)."""
    _check_length(text)
    stripped = text.strip()
    if not stripped:
        raise ParseError([Problem("empty", "the text holds no tree")])
    form = text_form(stripped)
    if form == "list":
        return tokenize_list(stripped)
    if form == "functional":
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


_FUNCTIONAL_OPEN = {SEQUENCE: "Sequence(", FALLBACK: "Fallback("}


def to_functional(node: Node) -> str:
    """``'Fallback(task_done?, Sequence(localise, up))'`` (iterative: any depth)."""
    parts: list[str] = []
    after_open = True
    for tok in to_tokens(node):
        if tok == CLOSE:
            parts.append(")")
            after_open = False
            continue
        if not after_open:
            parts.append(", ")
        z = parallel_threshold(tok)
        if tok in _FUNCTIONAL_OPEN or z is not None:
            parts.append(_FUNCTIONAL_OPEN.get(tok) or f"Parallel({z}, ")
            after_open = True
        else:
            parts.append(tok)
            after_open = False
    return "".join(parts)
