"""Immutable, typed behaviour-tree values and their token form."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator, Union

from .._errors import Problem, TreeValidationError
from ._limits import shorten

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
    "is_condition_name",
    "CONDITION_SUFFIX",
    "leaf",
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
    """The token ``p<z>(`` of a Parallel with success threshold ``threshold``."""
    return f"p{threshold}("


def parallel_threshold(token: str) -> int | None:
    """The success threshold of a ``p<z>(`` token, ``None`` if it is not one."""
    if len(token) >= 3 and token[0] == "p" and token[-1] == "(" and token[1:-1].isdigit():
        return int(token[1:-1])
    return None


def is_control_token(token: str) -> bool:
    """``s(``, ``f(`` or ``p<z>(``."""
    return token == SEQUENCE or token == FALLBACK or parallel_threshold(token) is not None


#: the leaf-name rule: a condition's name ends with this, an action's does not
CONDITION_SUFFIX = "?"


def is_condition_name(name: str) -> bool:
    """The leaf-name rule: a condition's name ends with ``?``, an action's does not."""
    return name.endswith(CONDITION_SUFFIX)


def leaf(name: str) -> "Action | Condition":
    """The leaf named ``name``: a :class:`Condition` if the name says so, else an :class:`Action`."""
    return Condition(name) if is_condition_name(name) else Action(name)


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
    """The benchmark's prefix token form, e.g. ``('f(', 'a?', 'b', ')')`` (iterative: any depth)."""
    out: list[str] = []
    stack: list[object] = [node]
    while stack:
        n = stack.pop()
        if isinstance(n, str):  # a pending CLOSE
            out.append(n)
        elif isinstance(n, (Action, Condition)):
            out.append(n.name)
        else:
            out.append(_open_token(n))  # type: ignore[arg-type]
            stack.append(CLOSE)
            stack.extend(reversed(n.children))  # type: ignore[union-attr]
    return tuple(out)


def _malformed(message: str, index: int | None = None, token: str | None = None) -> TreeValidationError:
    return TreeValidationError([Problem("malformed", message, index, token)])


def _control(opener: str, kids: tuple[Node, ...]) -> Node:
    if opener == SEQUENCE:
        return Sequence(kids)
    if opener == FALLBACK:
        return Fallback(kids)
    return Parallel(parallel_threshold(opener) or 1, kids)


def from_tokens(tokens: "tuple[str, ...] | list[str]") -> Node:
    """Build a tree from a *structurally well-formed* token list (iterative: any depth).

    Use :func:`llmgpbt.bt.parse_tokens` for untrusted input: it validates
    first and reports every problem.  A list whose brackets do not match
    raises :class:`~llmgpbt.TreeValidationError`.
    """
    stack: list[tuple[str, list[Node]]] = []
    root: Node | None = None
    for i, tok in enumerate(tokens):
        if root is not None:
            raise _malformed("tokens after the root was closed", i, shorten(tok) if isinstance(tok, str) else None)
        if not isinstance(tok, str):
            raise _malformed(f"expected a node name (a string), got {type(tok).__name__}", i)
        if tok == CLOSE:
            if not stack:
                raise _malformed("`)` closes nothing: no control node is open", i, tok)
            opener, kids = stack.pop()
            node = _control(opener, tuple(kids))
        elif is_control_token(tok):
            stack.append((tok, []))
            continue
        else:
            node = leaf(tok)
        if stack:
            stack[-1][1].append(node)
        else:
            root = node
    if stack:
        raise _malformed(f"`{stack[-1][0]}` is never closed: expected `)`", len(tokens))
    if root is None:
        raise _malformed("the token list is empty: expected at least one node")
    return root


def walk(node: Node) -> Iterator[Node]:
    """Every node, in prefix order (iterative: any depth)."""
    stack = [node]
    while stack:
        n = stack.pop()
        yield n
        if not isinstance(n, (Action, Condition)):
            stack.extend(reversed(n.children))


def size(node: Node) -> int:
    """Node count: control nodes and leaves (not the closing tokens)."""
    return sum(1 for _ in walk(node))


def depth(node: Node) -> int:
    """Levels of the tree; a single leaf has depth 1 (iterative: any depth)."""
    deepest = 0
    stack: list[tuple[Node, int]] = [(node, 1)]
    while stack:
        n, level = stack.pop()
        deepest = max(deepest, level)
        if not isinstance(n, (Action, Condition)):
            stack.extend((c, level + 1) for c in n.children)
    return deepest
