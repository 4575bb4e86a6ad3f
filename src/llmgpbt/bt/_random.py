"""The one random-tree maker: the GP's initial trees and the differential tests' trees.

All randomness comes from the ``rng`` argument: anything with a
``random()`` method returning a float in [0, 1) (a :class:`random.Random`
or a numpy ``Generator``).  The draws are those of the benchmark's GP: a
control root, then random nodes (1/2 a control-or-close token, equally
likely, else a leaf: a condition with probability 0.3 if there are any),
redrawn until the tree is valid.
"""

from __future__ import annotations

from typing import Any, Protocol, Sequence as Seq

from .._errors import ConfigError
from ._limits import MAX_TOKENS
from ._tree import CLOSE, FALLBACK, SEQUENCE, is_condition_name, parallel_token
from ._validate import is_valid_tokens

__all__ = ["LeafNames", "random_leaf", "random_node", "random_tokens", "repair_closing", "split_leaves"]

_CONTROL_OR_CLOSE = (SEQUENCE, FALLBACK, CLOSE)
_CONTROLS = (SEQUENCE, FALLBACK)


class LeafNames(Protocol):
    """What the maker needs: action names and condition names (a SkillCatalogue, the GP's NodeSet)."""

    actions: Seq[str]
    conditions: Seq[str]


class _Leaves:
    __slots__ = ("actions", "conditions", "known")

    def __init__(self, actions: Seq[str], conditions: Seq[str]) -> None:
        self.actions = tuple(actions)
        self.conditions = tuple(conditions)
        self.known = frozenset(self.actions + self.conditions)


def split_leaves(names: Seq[str]) -> LeafNames:
    """Leaf names split into actions and conditions by the leaf-name rule."""
    names = tuple(dict.fromkeys(names))
    leaves = _Leaves([n for n in names if not is_condition_name(n)], [n for n in names if is_condition_name(n)])
    if not leaves.actions:
        raise ConfigError("a random tree needs at least one action name")
    return leaves


def random_leaf(nodes: LeafNames, rng: Any) -> str:
    """A condition with probability 0.3 (if there are any), else an action."""
    if nodes.conditions and rng.random() < 0.3:
        return nodes.conditions[int(rng.random() * len(nodes.conditions))]
    return nodes.actions[int(rng.random() * len(nodes.actions))]


def random_node(nodes: LeafNames, rng: Any, close: bool = True) -> str:
    """The GP's node draw: 1/2 a control-or-close token (equally likely), else a leaf.

    ``close=False`` leaves ``)`` out of the control draw (``s(`` / ``f(`` then 1/2 each).
    """
    if rng.random() < 0.5:
        if close:
            return _CONTROL_OR_CLOSE[int(rng.random() * 3)]
        return _CONTROLS[int(rng.random() * 2)]
    return random_leaf(nodes, rng)


def repair_closing(tree: Seq[str]) -> tuple[str, ...]:
    """The GP's closing repair.

    If the tree starts with a control node and does not end with ``)``, one
    is appended; then missing ``)`` are appended at the end, or surplus ``)``
    removed scanning backwards from the second-to-last token.
    """
    t = list(tree)
    if not t:
        return ()
    if t[0][-1] == "(" and t[-1] != CLOSE:
        t.append(CLOSE)
    closes = t.count(CLOSE)
    opens = t.count(SEQUENCE) + t.count(FALLBACK)  # GP trees have no other control nodes
    if closes < opens:
        t.extend([CLOSE] * (opens - closes))
    elif closes > opens:
        surplus = closes - opens
        i = len(t) - 2
        while surplus and i >= 0:
            if t[i] == CLOSE:
                del t[i]
                surplus -= 1
            i -= 1
    return tuple(t)


def _draw_once(n: int, nodes: LeafNames, rng: Any) -> tuple[str, ...]:
    t = [_CONTROLS[int(rng.random() * 2)]]
    depth = 1
    count = 1
    while count < n:
        node = random_node(nodes, rng)
        if node == CLOSE:
            # a `)` may not follow a control node, nor close the root early
            if t[-1][-1] == "(" or depth == 1:
                continue
            t.append(CLOSE)
            depth -= 1
            continue
        if count == n - 1 and (node[-1] == "(" or is_condition_name(node)):
            node = nodes.actions[int(rng.random() * len(nodes.actions))]  # end with an action
        t.append(node)
        count += 1
        if node[-1] == "(":
            depth += 1
    return repair_closing(t)


def _with_parallels(tree: tuple[str, ...], rng: Any, p_parallel: float) -> tuple[str, ...]:
    """Each ``s(`` becomes a ``p<z>(`` with probability ``p_parallel`` (z drawn among its child counts)."""
    out = list(tree)
    stack: list[list[int]] = []  # [index of the opener, child count]
    for i, tok in enumerate(tree):
        if tok == CLOSE:
            at, kids = stack.pop()
            if out[at] == SEQUENCE and rng.random() < p_parallel:
                out[at] = parallel_token(1 + int(rng.random() * kids))
        else:
            if stack:
                stack[-1][1] += 1
            if tok[-1] == "(":
                stack.append([i, 0])
    return tuple(out)


def random_tokens(n: int, nodes: LeafNames, rng: Any, *, attempts: int = 10_000,
                  p_parallel: float = 0.0) -> tuple[str, ...]:
    """A valid random tree of ``n`` nodes (``)`` not counted), in token form, redrawn until valid.

    A control root followed by random nodes; a ``)`` is never drawn right
    after a control node or so as to close the root early, and the last node
    is an action; closed with :func:`repair_closing`.  With ``p_parallel > 0``
    some sequences then become Parallels (extra draws after the tree's own,
    so ``p_parallel=0`` gives exactly the GP's trees).
    """
    if n < 1 or 2 * n > MAX_TOKENS:
        raise ConfigError(f"a random tree has between 1 and {MAX_TOKENS // 2} nodes, not {n}")
    if not isinstance(getattr(nodes, "known", None), frozenset):  # e.g. a SkillCatalogue: its names once
        nodes = _Leaves(nodes.actions, nodes.conditions)
    known = nodes.known  # type: ignore[attr-defined]
    if not nodes.actions:
        raise ConfigError("a random tree needs at least one action name")
    if n == 1:
        return (nodes.actions[int(rng.random() * len(nodes.actions))],)
    for _ in range(attempts):
        tree = _draw_once(n, nodes, rng)
        if is_valid_tokens(tree, known):
            return _with_parallels(tree, rng, p_parallel) if p_parallel > 0 else tree
    raise ConfigError(f"no valid random tree of {n} nodes after {attempts} draws")  # pragma: no cover
