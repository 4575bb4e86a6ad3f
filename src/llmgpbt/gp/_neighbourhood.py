"""Structural neighbourhood of a tree for local search: small edits that keep a tree valid.

A tree is edited in nested form (a leaf is its name, a control node is
``(kind, children)``), tidied (a control node inside one of the same kind
is merged into it, an empty control node is dropped, a control node with one
child is replaced by that child) and turned back into tokens.  Every
operator takes a token tuple and a position, never changes its input and
returns a new valid tree over the node set, or ``None`` when the edit cannot
give one.  :func:`neighbours` lists every edit of a tree once, in an order
that puts the edits that shrink the tree first (parsimony: a smaller tree of
the same behaviour is better), each group shuffled by the given generator;
the last group holds compound edits (two or three coordinated changes
evaluated as one, for steps that are worse one at a time).
"""

from __future__ import annotations

import random
from functools import lru_cache
from typing import Callable, Iterator, Sequence, Union

from ._operators import NodeSet

__all__ = [
    "Move",
    "apply_move",
    "delete_subtree",
    "pair_leaf",
    "insert_leaf",
    "move_subtree",
    "hoist_leaf",
    "factor_leaf",
    "moves",
    "neighbours",
    "random_neighbour",
    "replace_node",
    "swap_siblings",
    "lift_condition",
    "merge_guards",
    "rotate_leaves",
    "reassign",
    "chain",
    "exchange_subtrees",
    "unwrap_node",
    "wrap_children",
]

Nested = Union[str, tuple]  # a leaf name, or (kind, (children...))
Path = tuple  # child indices from the root
Move = tuple  # (operator name, *arguments): a description of one edit
SEQ, FAL, CLOSE = "s(", "f(", ")"
# the neighbourhood's groups of edits, in the order a scan tries them (see :func:`neighbours`)
GROUPS = ("shrinking", "size-keeping", "exchanges", "growing", "grafts", "compound")
LAST_GROUP = len(GROUPS) - 1


# ---------------------------------------------------------------- nested form


def to_nested(tree: Sequence[str]) -> Nested:
    """The nested form of a token tree (assumed balanced, e.g. valid)."""
    return _nested(tuple(tree))


@lru_cache(maxsize=256)  # a scan edits one tree hundreds of times: parse it once (nested values are immutable)
def _nested(tree: tuple[str, ...]) -> Nested:
    stack: list[tuple[str, list]] = [("", [])]
    for tok in tree:
        if tok == CLOSE:
            kind, kids = stack.pop()
            stack[-1][1].append((kind, tuple(kids)))
        elif tok[-1] == "(":
            stack.append((tok, []))
        else:
            stack[-1][1].append(tok)
    return stack[0][1][0]


def to_tokens(node: Nested) -> tuple[str, ...]:
    out: list[str] = []

    def walk(n: Nested) -> None:
        if isinstance(n, str):
            out.append(n)
            return
        out.append(n[0])
        for c in n[1]:
            walk(c)
        out.append(CLOSE)

    walk(node)
    return tuple(out)


def tidy(node: Nested | None) -> Nested | None:
    """Merge same-kind nesting, drop empty control nodes, dissolve one-child control nodes."""
    if node is None or isinstance(node, str):
        return node
    kind, kids = node
    new: list[Nested] = []
    for c in kids:
        c = tidy(c)
        if c is None:
            continue
        if not isinstance(c, str) and c[0] == kind:
            new.extend(c[1])
        else:
            new.append(c)
    if not new:
        return None
    if len(new) == 1:
        return new[0]
    return (kind, tuple(new))


def _paths(node: Nested, path: Path = ()) -> Iterator[tuple[Path, Nested]]:
    yield path, node
    if not isinstance(node, str):
        for i, c in enumerate(node[1]):
            yield from _paths(c, path + (i,))


def _get(node: Nested, path: Path) -> Nested:
    for i in path:
        node = node[1][i]
    return node


def _edit(node: Nested, path: Path, fn) -> Nested:
    """``node`` with the children list of the control node at ``path`` replaced by ``fn(children)``."""
    if not path:
        return (node[0], tuple(fn(list(node[1]))))
    i = path[0]
    kids = list(node[1])
    kids[i] = _edit(kids[i], path[1:], fn)
    return (node[0], tuple(kids))


def _replace(node: Nested, path: Path, sub: Nested | None) -> Nested | None:
    """``node`` with the subtree at ``path`` replaced by ``sub`` (``None``: removed)."""
    if not path:
        return sub
    parent, i = path[:-1], path[-1]
    return _edit(node, parent, lambda kids: kids[:i] + ([] if sub is None else [sub]) + kids[i + 1:])


def _finish(node: Nested | None, nodes: NodeSet, original: Sequence[str]) -> tuple[str, ...] | None:
    node = tidy(node)
    if node is None:
        return None
    tree = to_tokens(node)
    if tree == tuple(original) or not nodes.is_valid(tree):
        return None
    return tree


def _other(kind: str) -> str:
    return FAL if kind == SEQ else SEQ


# ---------------------------------------------------------------- operators


def delete_subtree(tree: Sequence[str], nodes: NodeSet, path: Path) -> tuple[str, ...] | None:
    """Remove the subtree at ``path`` (not the root)."""
    if not path:
        return None
    return _finish(_replace(to_nested(tree), path, None), nodes, tree)


def unwrap_node(tree: Sequence[str], nodes: NodeSet, path: Path) -> tuple[str, ...] | None:
    """Replace the control node at ``path`` by its children (spliced into its parent)."""
    root = to_nested(tree)
    node = _get(root, path)
    if isinstance(node, str) or not path:
        return None
    parent, i = path[:-1], path[-1]
    return _finish(_edit(root, parent, lambda kids: kids[:i] + list(node[1]) + kids[i + 1:]), nodes, tree)


def replace_node(tree: Sequence[str], nodes: NodeSet, path: Path, new: str) -> tuple[str, ...] | None:
    """Replace the node at ``path``: a leaf by leaf ``new``, a control node by the other kind or by a leaf."""
    root = to_nested(tree)
    node = _get(root, path)
    if new[-1] == "(":
        if isinstance(node, str):
            return None
        sub: Nested = (new, node[1])
    else:
        sub = new
    return _finish(_replace(root, path, sub), nodes, tree)


def _run(leaves: "str | Sequence[str]") -> list[str]:
    return [leaves] if isinstance(leaves, str) else list(leaves)


def insert_leaf(tree: Sequence[str], nodes: NodeSet, parent: Path, index: int,
                leaf: "str | Sequence[str]") -> tuple[str, ...] | None:
    """Insert ``leaf`` (or a run of leaves, e.g. ``("down", "place")``) as child ``index`` of ``parent``."""
    root = to_nested(tree)
    if isinstance(_get(root, parent), str):
        return None
    return _finish(_edit(root, parent, lambda kids: kids[:index] + _run(leaf) + kids[index:]), nodes, tree)


def move_subtree(tree: Sequence[str], nodes: NodeSet, path: Path, parent: Path, index: int) -> tuple[str, ...] | None:
    """Cut the subtree at ``path`` and insert it as child ``index`` of ``parent`` (a path in the cut tree)."""
    if not path:
        return None
    root = to_nested(tree)
    return _insert_into_cut(_replace(root, path, None), _get(root, path), parent, index, nodes, tree)


def _insert_into_cut(cut, sub, parent: Path, index: int, nodes: NodeSet,
                     tree: Sequence[str]) -> tuple[str, ...] | None:
    """``sub`` inserted as child ``index`` of the control node at ``parent`` in ``cut`` (a tree with a part cut out)."""
    if cut is None or isinstance(cut, str):
        return None
    try:
        target = _get(cut, parent)
    except (IndexError, TypeError):
        return None
    if isinstance(target, str):
        return None
    return _finish(_edit(cut, parent, lambda kids: kids[:index] + [sub] + kids[index:]), nodes, tree)


def swap_siblings(tree: Sequence[str], nodes: NodeSet, path: Path) -> tuple[str, ...] | None:
    """Swap the node at ``path`` with its next sibling."""
    if not path:
        return None
    parent, i = path[:-1], path[-1]

    def swap(kids: list) -> list:
        if i + 1 < len(kids):
            kids[i], kids[i + 1] = kids[i + 1], kids[i]
        return kids

    return _finish(_edit(to_nested(tree), parent, swap), nodes, tree)


def exchange_subtrees(tree: Sequence[str], nodes: NodeSet, a: Path, b: Path) -> tuple[str, ...] | None:
    """Exchange two subtrees, neither inside the other (e.g. which move follows which condition)."""
    if not a or not b or a[:len(b)] == b or b[:len(a)] == a:
        return None
    root = to_nested(tree)
    x, y = _get(root, a), _get(root, b)
    if x == y:
        return None
    # replacing a subtree by one node keeps every other path valid
    return _finish(_replace(_replace(root, a, y), b, x), nodes, tree)


def wrap_children(tree: Sequence[str], nodes: NodeSet, parent: Path, start: int, stop: int) -> tuple[str, ...] | None:
    """Group children ``start:stop`` (two or more) of ``parent`` under a new control node of the other kind."""
    root = to_nested(tree)
    node = _get(root, parent)
    if isinstance(node, str) or stop - start < 2:
        return None
    kind = _other(node[0])
    return _finish(_edit(root, parent, lambda kids: kids[:start] + [(kind, tuple(kids[start:stop]))] + kids[stop:]),
                   nodes, tree)


def pair_leaf(tree: Sequence[str], nodes: NodeSet, path: Path, leaf: "str | Sequence[str]", before: bool,
              kind: str | None = None) -> tuple[str, ...] | None:
    """Put the node at ``path`` under a new control node with ``leaf`` (or a run of leaves) before or after it.

    The new node is of the other kind than its parent (the root: ``kind``,
    default a fallback), e.g. ``f( c? node )`` guards a node in a sequence
    and ``s( node move )`` makes a whole tree go on with ``move``.
    """
    root = to_nested(tree)
    node = _get(root, path)
    kind = (kind or FAL) if not path else _other(_get(root, path[:-1])[0])
    kids = (*_run(leaf), node) if before else (node, *_run(leaf))
    return _finish(_replace(root, path, (kind, kids)), nodes, tree)


_MARK = "\0"


def _cut_keeping(root: Nested, keep: Path, drop: Path) -> Nested | None:
    """``root`` without the subtree at ``drop`` and without the leaf at ``keep`` (an empty control node may remain)."""
    marked = _replace(root, keep, _MARK)
    gone = _replace(marked, drop, None)
    where = next((p for p, n in _paths(gone) if n == _MARK), None)
    return None if where is None else _replace(gone, where, None)


def hoist_leaf(tree: Sequence[str], nodes: NodeSet, keep: Path, drop: Path, parent: Path,
               index: int) -> tuple[str, ...] | None:
    """Merge two copies of a leaf: drop the one at ``drop``, move the one at ``keep`` to child ``index`` of
    ``parent`` (a path in the tree without both), e.g. one ``up`` before two branches that each raised the head."""
    root = to_nested(tree)
    a, b = _get(root, keep), _get(root, drop)
    if not isinstance(a, str) or a != b or keep == drop or not keep or not drop:
        return None
    return _insert_into_cut(_cut_keeping(root, keep, drop), a, parent, index, nodes, tree)


def factor_leaf(tree: Sequence[str], nodes: NodeSet, path: Path, leaf: str, last: bool) -> tuple[str, ...] | None:
    """Take ``leaf`` out of the branches of the control node at ``path`` that end (``last``) or start with it,
    and run it once after (before) that node: ``f( s( a x ) s( b x ) )`` becomes ``s( f( a b ) x )``."""
    root = to_nested(tree)
    node = _get(root, path)
    if isinstance(node, str):
        return None
    end = -1 if last else 0
    hits = 0
    kids = []
    for c in node[1]:
        if not isinstance(c, str) and len(c[1]) >= 2 and c[1][end] == leaf:
            hits += 1
            c = (c[0], c[1][:-1] if last else c[1][1:])
        kids.append(c)
    if hits < 2:
        return None
    new = (node[0], tuple(kids))
    return _finish(_replace(root, path, (SEQ, (new, leaf) if last else (leaf, new))), nodes, tree)


def inline_alternatives(tree: Sequence[str], nodes: NodeSet, path: Path, k: int, stop: int
                        ) -> tuple[str, ...] | None:
    """The alternatives after a sequence in its fallback (children up to ``stop``) moved to where the sequence's
    condition ``k`` fails: ``f( s( a c? b ) d e )`` becomes ``s( a f( c? d e ) b )`` (``d``, ``e`` run
    where ``c?`` fails, and the sequence goes on after them instead of waiting for the next tick)."""
    if not path:
        return None
    root = to_nested(tree)
    parent, seq = _get(root, path[:-1]), _get(root, path)
    i = path[-1]
    if (isinstance(seq, str) or seq[0] != SEQ or parent[0] != FAL or not i + 1 < stop <= len(parent[1])
            or not 0 <= k < len(seq[1])):
        return None
    c = seq[1][k]
    if not isinstance(c, str) or not c.endswith("?"):
        return None
    new_seq = (SEQ, (*seq[1][:k], (FAL, (c, *parent[1][i + 1:stop])), *seq[1][k + 1:]))
    new = (FAL, (*parent[1][:i], new_seq, *parent[1][stop:]))
    return _finish(_replace(root, path[:-1], new), nodes, tree)


def lift_condition(tree: Sequence[str], nodes: NodeSet, path: Path, ancestor: Path) -> tuple[str, ...] | None:
    """Take the condition at ``path`` out and let it guard ``ancestor`` instead (``f( c? ancestor )`` in a
    sequence, or at the root): a check of the goal moved up to where it stops the whole tree."""
    root = to_nested(tree)
    c = _get(root, path)
    if not isinstance(c, str) or not c.endswith("?") or path[:len(ancestor)] != ancestor or path == ancestor:
        return None
    cut = _replace(root, path, None)
    node = _get(cut, ancestor)
    kind = FAL if not ancestor else _other(_get(cut, ancestor[:-1])[0])
    return _finish(_replace(cut, ancestor, (kind, (c, node))), nodes, tree)


def merge_guards(tree: Sequence[str], nodes: NodeSet, path: Path, other: int | None = None,
                 later: bool = False) -> tuple[str, ...] | None:
    """Merge the control node at ``path`` with its next sibling (or sibling ``other``, a later one) when both
    are of one kind and start with the same leaf: ``f( c? a ) f( c? b )`` becomes ``f( c? s( a b ) )``, in
    the place of the first (``later``: of the second)."""
    if not path:
        return None
    root = to_nested(tree)
    parent, i = path[:-1], path[-1]
    kids = _get(root, parent)[1]
    j = i + 1 if other is None else other
    if j <= i or j >= len(kids):
        return None
    a, b = kids[i], kids[j]
    if isinstance(a, str) or isinstance(b, str) or a[0] != b[0] or a[1][0] != b[1][0] or not isinstance(a[1][0], str):
        return None

    def rest(n: Nested) -> Nested:
        return n[1][1] if len(n[1]) == 2 else (n[0], n[1][1:])

    merged = (a[0], (a[1][0], (_other(a[0]), (rest(a), rest(b)))))
    if later:
        return _finish(_edit(root, parent, lambda ks: ks[:i] + ks[i + 1:j] + [merged] + ks[j + 1:]), nodes, tree)
    return _finish(_edit(root, parent, lambda ks: ks[:i] + [merged] + ks[i + 1:j] + ks[j + 1:]), nodes, tree)


def rotate_leaves(tree: Sequence[str], nodes: NodeSet, a: Path, b: Path, c: Path) -> tuple[str, ...] | None:
    """Move the leaf at ``a`` to ``b``, the one at ``b`` to ``c`` and the one at ``c`` to ``a`` (three leaves
    of different names): a permutation of, e.g., which move follows which condition, that no exchange of two
    reaches without a worse tree in between."""
    root = to_nested(tree)
    try:
        x, y, z = _get(root, a), _get(root, b), _get(root, c)
    except (IndexError, TypeError):
        return None
    if not all(isinstance(n, str) for n in (x, y, z)) or len({x, y, z}) < 3 or not (a and b and c):
        return None
    return _finish(_replace(_replace(_replace(root, b, x), c, y), a, z), nodes, tree)


def reassign(tree: Sequence[str], nodes: NodeSet, a: Path, b: Path, c: Path, d: Path) -> tuple[str, ...] | None:
    """Exchange the leaves at ``a`` and ``b`` and those at ``c`` and ``d`` at once (two conditions and two
    actions: which action follows which condition, and in which order the conditions are tried)."""
    root = to_nested(tree)
    try:
        w, x, y, z = (_get(root, p) for p in (a, b, c, d))
    except (IndexError, TypeError):
        return None
    if not all(isinstance(n, str) for n in (w, x, y, z)) or w == x or y == z or len({a, b, c, d}) < 4:
        return None
    return _finish(_replace(_replace(_replace(_replace(root, a, x), b, w), c, z), d, y), nodes, tree)


def chain(tree: Sequence[str], nodes: NodeSet, first: Move, second: Move) -> tuple[str, ...] | None:
    """Two edits evaluated as one (``second`` is a move of the tree ``first`` gives): steps worse alone."""
    mid = apply_move(tree, nodes, first)
    if mid is None:
        return None
    out = apply_move(mid, nodes, second)
    return None if out is None or out == tuple(tree) else out


_OPERATORS = {
    "delete": delete_subtree, "unwrap": unwrap_node, "replace": replace_node, "insert": insert_leaf,
    "move": move_subtree, "hoist": hoist_leaf, "factor": factor_leaf, "inline": inline_alternatives, "swap": swap_siblings,
    "exchange": exchange_subtrees, "lift": lift_condition, "merge": merge_guards, "wrap": wrap_children,
    "pair": pair_leaf, "rotate": rotate_leaves, "reassign": reassign,
    "chain": chain,
}


def apply_move(tree: Sequence[str], nodes: NodeSet, move: Move) -> tuple[str, ...] | None:
    """Apply a move description (as listed by :func:`moves`)."""
    return _OPERATORS[move[0]](tree, nodes, *move[1:])


# ---------------------------------------------------------------- the neighbourhood


def _hoists(root: Nested) -> list[Move]:
    leaves: dict[str, list[Path]] = {}
    for path, node in _paths(root):
        if isinstance(node, str) and path:
            leaves.setdefault(node, []).append(path)
    out: list[Move] = []
    for paths in leaves.values():
        for keep in paths:
            for drop in paths:
                cut = None if keep == drop else _cut_keeping(root, keep, drop)
                if cut is None or isinstance(cut, str):
                    continue
                out.extend(("hoist", keep, drop, p, i) for p, n in _paths(cut) if not isinstance(n, str)
                           for i in range(len(n[1]) + 1))
    return out


def _factors(root: Nested) -> list[Move]:
    out: list[Move] = []
    for path, node in _paths(root):
        if isinstance(node, str):
            continue
        for last, end in ((True, -1), (False, 0)):
            ends = [c[1][end] for c in node[1] if not isinstance(c, str) and isinstance(c[1][end], str)]
            out.extend(("factor", path, x, last) for x in sorted(set(ends)) if ends.count(x) >= 2)
    return out


def _inlines(root: Nested) -> list[Move]:
    out: list[Move] = []
    for path, node in _paths(root):
        if isinstance(node, str) or node[0] != FAL:
            continue
        kids = node[1]
        for i, seq in enumerate(kids[:-1]):
            if isinstance(seq, str) or seq[0] != SEQ:
                continue
            out.extend(("inline", path + (i,), k, stop) for k, c in enumerate(seq[1])
                       if isinstance(c, str) and c.endswith("?") for stop in range(i + 2, len(kids) + 1))
    return out


def _lifts_and_merges(root: Nested) -> list[Move]:
    out: list[Move] = []
    for path, node in _paths(root):
        if isinstance(node, str):
            if node.endswith("?"):
                out.extend(("lift", path, path[:k]) for k in range(len(path) - 1))
            continue
        if path:
            out.append(("merge", path))
    return out


def _shrinking(root: Nested, nodes: NodeSet) -> list[Move]:
    out: list[Move] = _hoists(root) + _factors(root)
    for path, node in _paths(root):
        if not path:
            continue
        out.append(("delete", path))
        if not isinstance(node, str):
            out.append(("unwrap", path))
            out.extend(("replace", path, a) for a in nodes.actions)
    return out


def _same_size(root: Nested, nodes: NodeSet) -> list[Move]:
    out: list[Move] = []
    leaves = nodes.actions + nodes.conditions
    for path, node in _paths(root):
        if isinstance(node, str):
            out.extend(("replace", path, x) for x in leaves if x != node)
        else:
            out.append(("replace", path, _other(node[0])))
        if path:
            out.append(("swap", path))
            cut = _replace(root, path, None)
            if cut is not None and not isinstance(cut, str):
                out.extend(("move", path, p, i) for p, n in _paths(cut) if not isinstance(n, str)
                           for i in range(len(n[1]) + 1))
    return out


def _exchanges(tree: Sequence[str], root: Nested, nodes: NodeSet) -> list[Move]:
    """Two subtrees of different branches exchanged (siblings: "swap" and "move" cover them); a condition
    lifted to guard an ancestor; two neighbouring guards of one condition merged; alternatives inlined under a
    condition and their common leaf factored out; two conditions and two actions exchanged at once."""
    every = [p for p, _ in _paths(root) if p]
    return ([("exchange", a, b) for i, a in enumerate(every) for b in every[i + 1:]
             if b[:len(a)] != a and a[:-1] != b[:-1]] + _lifts_and_merges(root)
            + _inline_factors(tree, root, nodes) + _reassigns(root))


def _growing(root: Nested, nodes: NodeSet) -> list[Move]:
    out: list[Move] = []
    leaves = nodes.actions + nodes.conditions
    for path, node in _paths(root):
        kinds = (SEQ, FAL) if not path else (None,)
        out.extend(("pair", path, c, True, k) for c in nodes.conditions for k in kinds)
        out.extend(("pair", path, a, b, k) for a in nodes.actions for b in (True, False) for k in kinds)
        if isinstance(node, str):
            continue
        k = len(node[1])
        out.extend(("insert", path, i, x) for i in range(k + 1) for x in leaves)
        out.extend(("wrap", path, a, b) for a in range(k) for b in range(a + 2, k + 1) if b - a < k)
    return out


def _grafting(root: Nested, nodes: NodeSet) -> list[Move]:
    """Two actions at once (e.g. ``down place``): steps that pay off only together."""
    runs = [(a, b) for a in nodes.actions for b in nodes.actions if a != b]
    out: list[Move] = []
    for path, node in _paths(root):
        kinds = (SEQ, FAL) if not path else (None,)
        out.extend(("pair", path, r, False, k) for r in runs for k in kinds)
        if not isinstance(node, str):
            out.extend(("insert", path, i, r) for i in range(len(node[1]) + 1) for r in runs)
    return out


def _merges_apart(root: Nested) -> list[Move]:
    """Merges of a control node with a later sibling that is not its neighbour."""
    return [("merge", path + (i,), j, later) for path, node in _paths(root) if not isinstance(node, str)
            for i in range(len(node[1])) for j in range(i + 1, len(node[1])) for later in (False, True)
            if not isinstance(node[1][i], str) and not isinstance(node[1][j], str) and (j > i + 1 or later)]


def _reassigns(root: Nested) -> list[Move]:
    """Two conditions and two actions exchanged at once: which step follows which check."""
    leaves = [p for p, n in _paths(root) if isinstance(n, str) and p]
    sorts = [[p for p in leaves if _get(root, p).endswith("?") == cond] for cond in (False, True)]
    swaps = [[(a, b) for i, a in enumerate(g) for b in g[i + 1:] if _get(root, a) != _get(root, b)] for g in sorts]
    return [("reassign", *s, *t) for s in swaps[1] for t in swaps[0]]


def _compound(tree: Sequence[str], root: Nested, nodes: NodeSet) -> list[Move]:
    """Edits of two or three coordinated changes, each worse alone: three leaves of one sort (actions, or
    conditions) rotated; two guards of one condition merged across their siblings; a condition lifted to
    guard an ancestor and then two guards merged."""
    out: list[Move] = _merges_apart(root)
    leaves = [p for p, n in _paths(root) if isinstance(n, str) and p]
    sorts = [[p for p in leaves if _get(root, p).endswith("?") == cond] for cond in (False, True)]
    for group in sorts:
        out.extend(("rotate", *order) for i, a in enumerate(group) for j, b in enumerate(group[i + 1:], i + 1)
                   for c in group[j + 1:] for order in ((a, b, c), (a, c, b)))
    for lift in (m for m in _lifts_and_merges(root) if m[0] == "lift"):
        mid = apply_move(tree, nodes, lift)
        if mid is not None:
            mroot = to_nested(mid)
            out.extend(("chain", lift, m) for m in _lifts_and_merges(mroot) + _merges_apart(mroot) if m[0] == "merge")
    return out


def _inline_factors(tree: Sequence[str], root: Nested, nodes: NodeSet) -> list[Move]:
    """Alternatives moved under a sequence's condition, then their common first or last leaf factored out."""
    out: list[Move] = []
    for inline in _inlines(root):
        mid = apply_move(tree, nodes, inline)
        if mid is not None:
            out.extend(("chain", inline, m) for m in _factors(to_nested(mid)))
    return out


def _group_makers(tree: Sequence[str], nodes: NodeSet) -> list[Callable[[], list[Move]]]:
    root = to_nested(tree)
    return [lambda: _shrinking(root, nodes), lambda: _same_size(root, nodes), lambda: _exchanges(tree, root, nodes),
            lambda: _growing(root, nodes), lambda: _grafting(root, nodes), lambda: _compound(tree, root, nodes)]


def _shuffled_groups(tree: Sequence[str], nodes: NodeSet, rng: random.Random) -> Iterator[list[Move]]:
    """The groups of edits in scan order, each listed and shuffled only when it is reached."""
    for make in _group_makers(tree, nodes):
        group = make()
        rng.shuffle(group)
        yield group


def moves(tree: Sequence[str], nodes: NodeSet, rng: random.Random) -> list[Move]:
    """Every edit of ``tree``: shrinking edits first, then size-keeping, exchanges, growing, grafts, compound
    edits; each group shuffled."""
    return [m for group in _shuffled_groups(tree, nodes, rng) for m in group]


def neighbours(tree: Sequence[str], nodes: NodeSet, rng: random.Random) -> Iterator[tuple[int, tuple[str, ...]]]:
    """(group, tree) for the distinct valid trees one edit away, in the order of :func:`moves`.

    ``group`` is the index in :data:`GROUPS`: 0 for shrinking edits, 1 for size-keeping ones, 2 for
    exchanges (of two subtrees; lifts and merges of guards; :func:`reassign`; an inline followed by a factor),
    3 for growing edits, 4 for two-action grafts, 5 for compound edits (:func:`rotate_leaves`, merges across
    siblings, a lift followed by a merge).  A group is listed (and ``rng`` drawn for its order) only when
    the iteration reaches it: most scans stop early, and the later groups are the large ones.
    """
    seen = {tuple(tree)}
    for g, group in enumerate(_shuffled_groups(tree, nodes, rng)):
        for move in group:
            t = apply_move(tree, nodes, move)
            if t is not None and t not in seen:
                seen.add(t)
                yield g, t


def random_neighbour(tree: Sequence[str], nodes: NodeSet, rng: random.Random, attempts: int = 200) -> tuple[str, ...]:
    """A random valid tree one edit away (``tree`` itself if none was found in ``attempts`` draws)."""
    all_moves = list(moves(tree, nodes, rng))
    for _ in range(min(attempts, len(all_moves))):
        t = apply_move(tree, nodes, all_moves[int(rng.random() * len(all_moves))])
        if t is not None:
            return t
    return tuple(tree)
