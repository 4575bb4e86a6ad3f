"""Immutable, typed behaviour-tree values and their token form."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator, Union

__all__ = [
    "Action",
    "Condition",
    "Sequence",
    "Fallback",
    "Parallel",
    "Node",
    "Control",
    "SEQUENCE",
    "FALLBACK",
    "CLOSE",
    "parallel_token",
    "parallel_threshold",
    "is_control_token",
    "to_tokens",
    "from_tokens",
    "size",
    "depth",
    "walk",
]

SEQUENCE = "s("
FALLBACK = "f("
CLOSE = ")"


def parallel_token(threshold: int) -> str:
    return f"p{threshold}("


def parallel_threshold(token: str) -> int | None:
    """The success threshold of a ``p<z>(`` token, ``None`` if it is not one."""
    if len(token) >= 3 and token[0] == "p" and token[-1] == "(" and token[1:-1].isdigit():
        return int(token[1:-1])
    return None


def is_control_token(token: str) -> bool:
    return token == SEQUENCE or token == FALLBACK or parallel_threshold(token) is not None


@dataclass(frozen=True, slots=True)
class Action:
    """A skill that takes time and may fail."""

    name: str


@dataclass(frozen=True, slots=True)
class Condition:
    """A check that answers at once; its name ends with ``?``."""

    name: str


@dataclass(frozen=True, slots=True)
class Sequence:
    """Reactive sequence: succeeds when every child succeeds, in order."""

    children: tuple["Node", ...]


@dataclass(frozen=True, slots=True)
class Fallback:
    """Reactive fallback (selector): succeeds at the first child that succeeds."""

    children: tuple["Node", ...]


@dataclass(frozen=True, slots=True)
class Parallel:
    """Ticks every child; succeeds when ``threshold`` children succeed."""

    threshold: int
    children: tuple["Node", ...]


Node = Union[Action, Condition, Sequence, Fallback, Parallel]
Control = Union[Sequence, Fallback, Parallel]


def _open_token(node: Control) -> str:
    if isinstance(node, Sequence):
        return SEQUENCE
    if isinstance(node, Fallback):
        return FALLBACK
    return parallel_token(node.threshold)


def to_tokens(node: Node) -> tuple[str, ...]:
    """The benchmark's prefix token form, e.g. ``('f(', 'a?', 'b', ')')``."""
    out: list[str] = []

    def emit(n: Node) -> None:
        if isinstance(n, (Action, Condition)):
            out.append(n.name)
            return
        out.append(_open_token(n))
        for c in n.children:
            emit(c)
        out.append(CLOSE)

    emit(node)
    return tuple(out)


def from_tokens(tokens: "tuple[str, ...] | list[str]") -> Node:
    """Build a tree from a *structurally well-formed* token list.

    Use :func:`llmgpbt.bt.parse_tokens` for untrusted input: it validates
    first and reports every problem.
    """
    pos = 0

    def build() -> Node:
        nonlocal pos
        tok = tokens[pos]
        pos += 1
        if not is_control_token(tok):
            return Condition(tok) if tok.endswith("?") else Action(tok)
        children = []
        while tokens[pos] != CLOSE:
            children.append(build())
        pos += 1
        kids = tuple(children)
        if tok == SEQUENCE:
            return Sequence(kids)
        if tok == FALLBACK:
            return Fallback(kids)
        return Parallel(parallel_threshold(tok) or 1, kids)

    node = build()
    if pos != len(tokens):
        raise ValueError("tokens after the root was closed")
    return node


def walk(node: Node) -> Iterator[Node]:
    """Every node, in prefix order."""
    yield node
    if not isinstance(node, (Action, Condition)):
        for c in node.children:
            yield from walk(c)


def size(node: Node) -> int:
    """Node count: control nodes and leaves (not the closing tokens)."""
    return sum(1 for _ in walk(node))


def depth(node: Node) -> int:
    """Levels of the tree; a single leaf has depth 1."""
    if isinstance(node, (Action, Condition)):
        return 1
    return 1 + max(depth(c) for c in node.children)
