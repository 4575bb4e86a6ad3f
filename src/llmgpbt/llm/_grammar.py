"""GBNF grammars whose every sentence is a behaviour tree over given skills.

:func:`build_gbnf` writes a grammar for llama.cpp's grammar-constrained
sampling (GBNF).  Sampling under it can only produce a syntactically valid
tree that uses only the catalogue's skill names, in one of two text forms:

* ``form="list"`` (the benchmark's token list):
  ``['f(', 'task_done?', 's(', 'localise', 'up', ')', ')']``
* ``form="compact"``: ``f( task_done? s( localise up ) )``

The grammar is finite: it is built level by level, one set of rules per
control-node depth, so a tree never has more than ``max_depth`` nested
control nodes, and (unless ``max_children`` is ``None``) no control node has
more than ``max_children`` children.

What it enforces (everything the validator checks on single trees except
semantics):

* the tree is one control node (a lone action is allowed only with
  ``allow_leaf_root=True``); brackets are balanced;
* every control node has at least ``min_children`` children;
* a fallback is never a direct child of a fallback, a sequence never a
  direct child of a sequence (each level keeps separate rules for the
  children of a sequence and of a fallback);
* the last child of a control node is never a condition;
* a condition is never directly followed by the same condition (the child
  lists are a small automaton whose state remembers the previous condition,
  so this *is* expressed in the grammar, at the cost of one rule per
  condition and child position).

Only the token ``s(`` and ``f(`` are produced, never ``p2(`` (Parallel).
"""

from __future__ import annotations

import re

__all__ = ["build_gbnf", "FORMS"]

FORMS = ("list", "compact")

_CONTROL_TOKENS = {"s(", "f(", ")", "p2("}
# A skill name must survive both text forms: no whitespace, no quotes, no
# brackets or commas, and it must not look like a control token.
_NAME_RE = re.compile(r"^[^\s'\"\[\](),\\]+$")


def _check_names(actions: list[str], conditions: list[str]) -> None:
    if not actions:
        raise ValueError("build_gbnf needs at least one action (a tree cannot end in a condition)")
    seen: set[str] = set()
    for kind, names in (("action", actions), ("condition", conditions)):
        for name in names:
            if not isinstance(name, str) or not _NAME_RE.match(name) or name in _CONTROL_TOKENS:
                raise ValueError(f"{kind} name {name!r} cannot be written in a tree token list")
            if kind == "action" and name.endswith("?"):
                raise ValueError(f"action name {name!r} must not end with '?'")
            if kind == "condition" and not name.endswith("?"):
                raise ValueError(f"condition name {name!r} must end with '?'")
            if name in seen:
                raise ValueError(f"skill name {name!r} given twice")
            seen.add(name)


def _lit(text: str) -> str:
    """A GBNF string literal."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def build_gbnf(
    actions: list[str],
    conditions: list[str],
    *,
    form: str = "list",
    max_depth: int = 5,
    min_children: int = 2,
    max_children: int | None = 8,
    allow_leaf_root: bool = False,
) -> str:
    """Return a GBNF grammar (root rule ``root``) of behaviour trees.

    ``actions`` and ``conditions`` are the skill names (conditions end with
    ``?``).  ``max_depth`` is the largest number of nested control nodes
    (``f( a? s( b c ) )`` has depth 2).  ``min_children`` / ``max_children``
    bound the number of children of every control node (``max_children=None``
    for no upper bound).  ``allow_leaf_root`` also admits a tree that is a
    single action.
    """
    if form not in FORMS:
        raise ValueError(f"unknown form {form!r}; expected one of {FORMS}")
    if max_depth < 1:
        raise ValueError("max_depth must be >= 1")
    if min_children < 1:
        raise ValueError("min_children must be >= 1")
    if max_children is not None and max_children < min_children:
        raise ValueError("max_children must be >= min_children")
    actions = list(actions)
    conditions = list(conditions)
    _check_names(actions, conditions)

    if form == "list":
        sep = _lit(", ")

        def tok(t: str) -> str:
            return _lit(f"'{t}'")

        open_root, close_root = _lit("["), _lit("]")
    else:
        sep = _lit(" ")

        def tok(t: str) -> str:
            return _lit(t)

        open_root = close_root = ""

    rules: dict[str, str] = {}
    order: list[str] = []

    def add(name: str, body: str) -> None:
        if name not in rules:
            order.append(name)
        rules[name] = body

    cond_rule = {c: f"cond{i}" for i, c in enumerate(conditions)}
    kinds = {"s": "seq", "f": "fb"}
    other = {"s": "f", "f": "s"}

    # Rules for a control node of kind k at depth d, generated on demand.
    def node(k: str, d: int) -> str:
        name = f"{kinds[k]}{d}"
        if name in rules:
            return name
        add(name, "")  # reserve the name (and its place in the listing)
        # A non-condition child: an action, or (if depth allows) a control
        # node of the other kind one level deeper.
        item = f"item-{kinds[k]}{d}"
        alts = ["act"]
        if d < max_depth:
            alts.append(node(other[k], d + 1))
        add(item, " | ".join(alts))
        first = kids(k, d, item, 0, None)
        add(name, f"{tok(k + '(')} {sep} {first} {tok(')')}")
        return name

    # kids(k, d, item, i, prev): the rest of a child list of a k-node at
    # depth d, after i children were written, the last one being condition
    # ``prev`` (None: not a condition).  Writes the separator *after* each
    # child, so the closing token follows ``sep``.
    def kids(k: str, d: int, item: str, i: int, prev: str | None) -> str:
        state = i if max_children is not None else min(i, min_children)
        name = f"kids-{kinds[k]}{d}-{state}" + (f"-{cond_rule[prev]}" if prev else "")
        if name in rules:
            return name
        add(name, "")
        n = i + 1  # children after this one
        alts = []
        more = max_children is None or n < max_children
        if more:
            nxt = kids(k, d, item, n, None)
            # ``X?``: this non-condition child may be the last one.
            alts.append(f"{item} {sep} {nxt}" + ("?" if n >= min_children else ""))
            # A condition is never the last child, so it needs room for one more.
            for c in conditions:
                if c != prev:
                    alts.append(f"{cond_rule[c]} {sep} {kids(k, d, item, n, c)}")
        elif n >= min_children:
            alts.append(f"{item} {sep}")
        add(name, " | ".join(alts))
        return name

    top = [node("f", 1), node("s", 1)]
    if allow_leaf_root:
        top.append("act")
    body = " | ".join(top)
    if open_root:
        body = f"{open_root} ( {body} ) {close_root}"
    header = [
        "# Behaviour trees over the given skills (generated by llmgpbt.llm.build_gbnf).",
        f"# form={form} max_depth={max_depth} min_children={min_children} "
        f"max_children={max_children}",
        f"root ::= {body}",
        "act ::= " + " | ".join(tok(a) for a in actions),
    ]
    header += [f"{cond_rule[c]} ::= {tok(c)}" for c in conditions]
    # Each child rule writes the separator after the child, so an inner
    # node's closer is followed by its parent's separator; the root's closer
    # by nothing (or by ']').
    lines = header + [f"{n} ::= {rules[n]}" for n in order]
    return "\n".join(lines) + "\n"
