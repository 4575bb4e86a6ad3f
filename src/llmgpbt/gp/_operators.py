"""GP operators on trees in token form (tuples of str); their rules: docs/specs.md, "Genetic programming".

Every operator returns new tuples and never changes its inputs; all
randomness comes from the ``rng`` argument (a :class:`random.Random`).
The raw operators (:func:`cross_subtree`, :func:`mutate_change`,
:func:`mutate_add`, :func:`mutate_delete`) make one attempt and apply the
closing repair; the result may be invalid.  :func:`crossover` and
:func:`mutate` retry until the result is valid and new (or give up).
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field
from typing import Collection, Sequence

from ..bt import (
    CLOSE,
    FALLBACK,
    SEQUENCE,
    is_condition_name,
    is_valid_tokens,
    random_leaf,
    random_node,
    random_tokens,
    repair_closing,
)

#: the GP's validity check of offspring is the core's fast check
is_valid = is_valid_tokens

__all__ = [
    "NodeSet",
    "TokenTree",
    "is_valid",
    "random_node",
    "random_leaf",
    "random_tree",
    "random_population",
    "repair_closing",
    "subtree_end",
    "crossover_points",
    "cross_subtree",
    "crossover",
    "mutate_change",
    "mutate_add",
    "mutate_delete",
    "mutate",
    "select_tournament",
    "select_elite",
]

#: a tree in token form, ``tuple[str, ...]``
TokenTree = tuple


@dataclass(frozen=True)
class NodeSet:
    """The leaves the GP may use: action and condition names (conditions end with ``?``)."""

    actions: tuple[str, ...]
    conditions: tuple[str, ...] = ()
    known: frozenset = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        from .._errors import ConfigError

        object.__setattr__(self, "actions", tuple(self.actions))
        object.__setattr__(self, "conditions", tuple(self.conditions))
        if not self.actions:
            raise ConfigError("the GP needs at least one action")
        for name in self.actions + self.conditions:
            if not isinstance(name, str) or not name or name.endswith("(") or name == CLOSE or " " in name:
                raise ConfigError(f"bad node name {name!r}")
        bad = [c for c in self.conditions if not is_condition_name(c)]
        if bad:
            raise ConfigError(f"condition names must end with '?': {', '.join(bad)}")
        bad = [a for a in self.actions if is_condition_name(a)]
        if bad:
            raise ConfigError(f"action names must not end with '?': {', '.join(bad)}")
        object.__setattr__(self, "known", frozenset(self.actions + self.conditions))

    @classmethod
    def of(cls, catalogue) -> "NodeSet":
        """From anything with ``.actions`` and ``.conditions`` (a SkillCatalogue)."""
        return cls(tuple(catalogue.actions), tuple(catalogue.conditions))

    def is_valid(self, tree: Sequence[str]) -> bool:
        return is_valid_tokens(tree, self.known)


def _is_control(token: str) -> bool:
    return token[-1] == "("


# ---------------------------------------------------------------- random trees
# random_leaf, random_node and repair_closing are the core's (one random-tree maker)


def random_tree(n: int, nodes: NodeSet, rng: random.Random, attempts: int = 10_000) -> TokenTree:
    """A valid random tree of ``n`` nodes (``)`` not counted), redrawn until valid (:func:`llmgpbt.bt.random_tokens`)."""
    return random_tokens(n, nodes, rng, attempts=attempts)


def random_population(count: int, n: int, nodes: NodeSet, rng: random.Random,
                      exclude: Collection[TokenTree] = (), attempts: int = 100_000) -> list[TokenTree]:
    """``count`` distinct random trees of ``n`` nodes, none in ``exclude``."""
    from .._errors import ConfigError

    seen = set(exclude)
    out: list[TokenTree] = []
    for _ in range(attempts):
        if len(out) == count:
            return out
        try:
            tree = random_tree(n, nodes, rng)
        except ConfigError:
            raise ConfigError(f"could not draw a valid random tree of {n} nodes from {len(nodes.known)} skills: "
                              "lower the tree size (--initial-nodes)") from None
        if tree not in seen:
            seen.add(tree)
            out.append(tree)
    if len(out) == count:
        return out
    raise ConfigError(
        f"could not draw {count} distinct random trees of {n} nodes from {len(nodes.known)} skills: "
        "lower the population (--population) or raise the tree size (--initial-nodes)")


# ---------------------------------------------------------------- structure helpers


def subtree_end(tree: Sequence[str], i: int) -> int:
    """Index of the last token of the subtree starting at ``i`` (its ``)`` for a control node)."""
    if tree[i][-1] != "(":
        return i
    depth = 0
    for j in range(i, len(tree)):
        x = tree[j]
        if x == CLOSE:
            depth -= 1
            if depth == 0:
                return j
        elif x[-1] == "(":
            depth += 1
    return len(tree) - 1


def _parent(tree: Sequence[str], i: int) -> int | None:
    """Index of the control node whose children include position ``i``."""
    depth = 0
    for j in range(i - 1, -1, -1):
        x = tree[j]
        if x == CLOSE:
            depth += 1
        elif x[-1] == "(":
            if depth == 0:
                return j
            depth -= 1
    return None


def crossover_points(tree: Sequence[str]) -> list[int]:
    """Subtree roots a crossover may pick: any token but the root and ``)`` (a single node: itself)."""
    if len(tree) == 1:
        return [0]
    return [i for i in range(1, len(tree)) if tree[i] != CLOSE]


# ---------------------------------------------------------------- crossover


def cross_subtree(a: Sequence[str], b: Sequence[str], rng: random.Random,
                  i: int | None = None, j: int | None = None) -> tuple[TokenTree, TokenTree]:
    """Swap a random subtree of ``a`` (at ``i``) with one of ``b`` (at ``j``): two offspring."""
    if i is None:
        pts = crossover_points(a)
        i = pts[int(rng.random() * len(pts))]
    if j is None:
        pts = crossover_points(b)
        j = pts[int(rng.random() * len(pts))]
    a = tuple(a)
    b = tuple(b)
    ei = subtree_end(a, i)
    ej = subtree_end(b, j)
    c1 = a[:i] + b[j:ej + 1] + a[ei + 1:]
    c2 = b[:j] + a[i:ei + 1] + b[ej + 1:]
    return repair_closing(c1), repair_closing(c2)


def crossover(a: TokenTree, b: TokenTree, nodes: NodeSet, rng: random.Random, reject: Collection[TokenTree] = (),
              attempts: int = 100) -> tuple[TokenTree, TokenTree] | None:
    """Two valid offspring of ``a`` and ``b`` not in ``reject``, or ``None`` after ``attempts`` tries."""
    known = nodes.known
    pa = crossover_points(a)
    pb = crossover_points(b)
    ta = tuple(a)
    tb = tuple(b)
    for _ in range(attempts):
        i = pa[int(rng.random() * len(pa))]
        j = pb[int(rng.random() * len(pb))]
        ei = subtree_end(ta, i)
        ej = subtree_end(tb, j)
        c1 = ta[:i] + tb[j:ej + 1] + ta[ei + 1:]
        c2 = tb[:j] + ta[i:ei + 1] + tb[ej + 1:]
        # swapping whole subtrees keeps the closing balanced: the repair is the identity here
        if c1 in reject or c2 in reject:
            continue
        if is_valid(c1, known) and is_valid(c2, known):
            return c1, c2
    return None


# ---------------------------------------------------------------- mutation


def mutate_delete(tree: Sequence[str], rng: random.Random, index: int | None = None) -> TokenTree:
    """Delete the node at ``index`` (random; ``)`` included): docs/specs.md, "Mutation"."""
    t = list(tree)
    i = int(rng.random() * len(t)) if index is None else index
    tok = t[i]
    if tok == CLOSE:
        del t[i]
    elif tok[-1] == "(":
        end = subtree_end(t, i)
        children = t[i + 1:end]
        moved: list[str] = []
        k = 0
        while k < len(children):
            c = children[k]
            if c[-1] == "(":  # dissolve a control child: its own children move up (one level)
                e = subtree_end(children, k)
                moved.extend(children[k + 1:e])
                k = e + 1
            else:
                moved.append(c)
                k += 1
        t[i:end + 1] = moved
    else:
        del t[i]
        p = _parent(t, i)
        while p is not None:
            pe = subtree_end(t, p)
            width = pe - p - 1
            if width == 0:  # left empty: the control node goes too
                del t[p:pe + 1]
            elif width == 1 and t[p + 1][-1] != "(" and t[p + 1] != CLOSE:  # ctrl( leaf ): dissolve
                t[p:pe + 1] = [t[p + 1]]
            else:
                break
            p = _parent(t, p)
    return repair_closing(t)


def mutate_add(tree: Sequence[str], nodes: NodeSet, rng: random.Random, index: int | None = None,
               node: str | None = None) -> TokenTree:
    """Insert a random node before ``index`` (random): docs/specs.md, "Mutation"."""
    t = list(tree)
    i = int(rng.random() * len(t)) if index is None else index
    new = random_node(nodes, rng) if node is None else node
    if new[-1] == "(":
        depth = 0
        j = i
        n = len(t)
        while j < n:
            x = t[j]
            if x == CLOSE:
                if depth == 0:
                    break
                depth -= 1
            elif x[-1] == "(":
                depth += 1
            j += 1
        p = _parent(t, i)
        if p is not None and t[p] == new:
            other = FALLBACK if new == SEQUENCE else SEQUENCE
            leaf = random_leaf(nodes, rng)
            t[i:j] = [other, leaf, new, *t[i:j], CLOSE, CLOSE]
        else:
            t[i:j] = [new, *t[i:j], CLOSE]
    else:
        t.insert(i, new)
    return repair_closing(t)


def mutate_change(tree: Sequence[str], nodes: NodeSet, rng: random.Random, index: int | None = None,
                  node: str | None = None) -> TokenTree:
    """Replace the token at ``index`` (random) by a random node (``)`` never drawn): docs/specs.md, "Mutation"."""
    t = list(tree)
    i = int(rng.random() * len(t)) if index is None else index
    new = random_node(nodes, rng, close=False) if node is None else node
    old = t[i]
    if old[-1] == "(":
        if new[-1] != "(":  # a control node turned leaf loses its `)`
            del t[subtree_end(t, i)]
        t[i] = new
    elif old == CLOSE or new[-1] != "(":
        t[i] = new
    elif is_condition_name(old):  # an old condition goes first, before a random action
        t[i:i + 1] = [new, old, nodes.actions[int(rng.random() * len(nodes.actions))], CLOSE]
    else:  # an old action goes last, after a random leaf
        t[i:i + 1] = [new, random_leaf(nodes, rng), old, CLOSE]
    return repair_closing(t)


def mutate(tree: TokenTree, nodes: NodeSet, rng: random.Random, probabilities: tuple[float, float, float] = (0.3, 0.4, 0.3),
           reject: Collection[TokenTree] = (), attempts: int = 100) -> TokenTree | None:
    """A valid mutant of ``tree`` that differs from it and is not in ``reject``, or ``None``.

    Each attempt draws the kind (change / add / delete with ``probabilities``)
    and the token position anew.
    """
    p_change, p_add, _ = probabilities
    known = nodes.known
    tree = tuple(tree)
    for _ in range(attempts):
        r = rng.random()
        if r < p_change:
            child = mutate_change(tree, nodes, rng)
        elif r < p_change + p_add:
            child = mutate_add(tree, nodes, rng)
        else:
            child = mutate_delete(tree, rng)
        if child == tree or child in reject:
            continue
        if is_valid(child, known):
            return child
    return None


# ---------------------------------------------------------------- selection


def select_tournament(fitness: Sequence[float], k: int, rng: random.Random) -> list[int]:
    """Indices of ``k`` winners among ``len(fitness)`` candidates: a single-elimination bracket.

    The candidates are shuffled; the bracket has ``k * 2**m >= n`` places
    (smallest ``m``); a dummy that always loses follows each of the first
    candidates so that it gives a real candidate a bye; neighbours play
    (higher fitness wins, the left one on a tie) until ``k`` remain.
    """
    n = len(fitness)
    order = list(range(n))
    rng.shuffle(order)
    if k >= n:
        return order
    if k <= 0:
        return []
    size = k
    while size < n:
        size *= 2
    dummies = size - n
    # round one: the first `dummies` candidates get a bye, the rest play their neighbour
    winners = order[:dummies]
    rest = order[dummies:]
    for a, b in zip(rest[0::2], rest[1::2]):
        winners.append(a if fitness[a] >= fitness[b] else b)
    while len(winners) > k:
        winners = [a if fitness[a] >= fitness[b] else b for a, b in zip(winners[0::2], winners[1::2])]
    return winners


def select_elite(fitness: Sequence[float], k: int) -> list[int]:
    """Indices of the ``k`` best (highest fitness; the earlier one on a tie)."""
    return sorted(range(len(fitness)), key=lambda i: -fitness[i])[:k]
