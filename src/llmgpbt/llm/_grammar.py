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

from .._errors import ConfigError
from ..bt import CLOSE, CONDITION_SUFFIX, is_condition_name, is_control_token

__all__ = ["build_gbnf", "FORMS"]

FORMS = ("list", "compact")

# A skill name must survive both text forms: no whitespace, no quotes, no
# brackets or commas, and it must not look like a control token.
_NAME_RE = re.compile(r"^[^\s'\"\[\](),\\]+$")


def _check_names(actions: list[str], conditions: list[str]) -> None:
    if not actions:
        raise ConfigError("build_gbnf needs at least one action (a tree cannot end in a condition)")
    seen: set[str] = set()
    for kind, names in (("action", actions), ("condition", conditions)):
        for name in names:
            if not isinstance(name, str) or not _NAME_RE.match(name) or is_control_token(name) or name == CLOSE:
                raise ConfigError(f"{kind} name {name!r} cannot be written in a tree token list")
            if kind == "action" and is_condition_name(name):
                raise ConfigError(f"action name {name!r} must not end with '{CONDITION_SUFFIX}'")
            if kind == "condition" and not is_condition_name(name):
                raise ConfigError(f"condition name {name!r} must end with '{CONDITION_SUFFIX}'")
            if name in seen:
                raise ConfigError(f"skill name {name!r} given twice")
            seen.add(name)


def _check_shape(form: str, max_depth: int, min_children: int, max_children: int | None) -> None:
    if form not in FORMS:
        raise ConfigError(f"unknown form {form!r}; expected one of {FORMS}")
    if max_depth < 1:
        raise ConfigError("max_depth must be >= 1")
    if min_children < 1:
        raise ConfigError("min_children must be >= 1")
    if max_children is not None and max_children < min_children:
        raise ConfigError("max_children must be >= min_children")


def _lit(text: str) -> str:
    """A GBNF string literal."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


_KINDS = {"s": "seq", "f": "fb"}
_OTHER = {"s": "f", "f": "s"}


class _Rules:
    """The grammar's rules, generated on demand, in the order they were first named."""

    def __init__(self, form: str, actions: list[str], conditions: list[str], max_depth: int, min_children: int,
                 max_children: int | None, distinct: bool) -> None:
        self.form = form
        self.sep = _lit(", ") if form == "list" else _lit(" ")
        self.cond_rule = {c: f"cond{i}" for i, c in enumerate(conditions)}
        # one rule per action only when the child lists remember the previous action too
        self.act_rule = {a: f"act{i}" for i, a in enumerate(actions)} if distinct else {}
        self.max_depth = max_depth
        self.min_children = min_children
        self.max_children = max_children
        self.rules: dict[str, str] = {}
        self.order: list[str] = []

    def tok(self, t: str) -> str:
        return _lit(f"'{t}'") if self.form == "list" else _lit(t)

    def add(self, name: str, body: str) -> None:
        if name not in self.rules:
            self.order.append(name)
        self.rules[name] = body

    def node(self, k: str, d: int) -> str:
        """The rule of a control node of kind ``k`` at depth ``d``."""
        name = f"{_KINDS[k]}{d}"
        if name in self.rules:
            return name
        self.add(name, "")  # reserve the name (and its place in the listing)
        # A non-condition child: an action, or (if depth allows) a control
        # node of the other kind one level deeper.
        item = f"item-{_KINDS[k]}{d}"
        alts = ["act"]
        if d < self.max_depth:
            alts.append(self.node(_OTHER[k], d + 1))
        if not self.act_rule:
            self.add(item, " | ".join(alts))
        first = self.kids(k, d, item, 0, None)
        self.add(name, f"{self.tok(k + '(')} {self.sep} {first} {self.tok(')')}")
        return name

    def _items(self, k: str, d: int, item: str, prev: str | None) -> list[tuple[str, str | None]]:
        """(rule, leaf it ends on) of each non-condition child that may follow the leaf ``prev``."""
        if not self.act_rule:
            return [(item, None)]
        out: list[tuple[str, str | None]] = [(r, a) for a, r in self.act_rule.items() if a != prev]
        if d < self.max_depth:
            out.append((self.node(_OTHER[k], d + 1), None))
        return out

    def kids(self, k: str, d: int, item: str, i: int, prev: str | None) -> str:
        """The rest of a child list of a k-node at depth d after ``i`` children, the last one the leaf ``prev``.

        ``prev`` is remembered for conditions (and, with ``distinct``, for
        actions too), ``None`` otherwise.  Writes the separator *after* each
        child, so the closing token follows ``sep``.
        """
        state = i if self.max_children is not None else min(i, self.min_children)
        leaf = self.cond_rule.get(prev) or self.act_rule.get(prev) if prev else None
        name = f"kids-{_KINDS[k]}{d}-{state}" + (f"-{leaf}" if leaf else "")
        if name in self.rules:
            return name
        self.add(name, "")
        n = i + 1  # children after this one
        alts = []
        if self.max_children is None or n < self.max_children:
            # ``X?``: a non-condition child may be the last one.
            opt = "?" if n >= self.min_children else ""
            alts += [f"{r} {self.sep} {self.kids(k, d, item, n, last)}{opt}" for r, last in self._items(k, d, item, prev)]
            # A condition is never the last child, so it needs room for one more.
            alts += [f"{r} {self.sep} {self.kids(k, d, item, n, c)}" for c, r in self.cond_rule.items() if c != prev]
        elif n >= self.min_children:
            alts += [f"{r} {self.sep}" for r, _ in self._items(k, d, item, prev)]
        self.add(name, " | ".join(alts))
        return name


def build_gbnf(
    actions: list[str],
    conditions: list[str],
    *,
    form: str = "list",
    max_depth: int = 5,
    min_children: int = 2,
    max_children: int | None = 8,
    allow_leaf_root: bool = False,
    distinct_neighbours: bool = False,
) -> str:
    """Return a GBNF grammar (root rule ``root``) of behaviour trees.

    ``actions`` and ``conditions`` are the skill names (conditions end with
    ``?``).  ``max_depth`` is the largest number of nested control nodes
    (``f( a? s( b c ) )`` has depth 2).  ``min_children`` / ``max_children``
    bound the number of children of every control node (``max_children=None``
    for no upper bound).  ``allow_leaf_root`` also admits a tree that is a
    single action.  ``distinct_neighbours`` also forbids an action directly
    followed by the same action (``s( place place )``; conditions never
    repeat), at the cost of one rule per action and child position.  Bad
    arguments raise :class:`ConfigError`.
    """
    _check_shape(form, max_depth, min_children, max_children)
    actions = list(actions)
    conditions = list(conditions)
    _check_names(actions, conditions)
    g = _Rules(form, actions, conditions, max_depth, min_children, max_children, distinct_neighbours)
    top = [g.node("f", 1), g.node("s", 1)]
    if allow_leaf_root:
        top.append("act")
    body = " | ".join(top)
    if form == "list":
        body = f"{_lit('[')} ( {body} ) {_lit(']')}"
    header = [
        "# Behaviour trees over the given skills (generated by llmgpbt.llm.build_gbnf).",
        f"# form={form} max_depth={max_depth} min_children={min_children} "
        f"max_children={max_children}",
        f"root ::= {body}",
        "act ::= " + " | ".join(g.tok(a) for a in actions),
    ]
    header += [f"{g.act_rule[a]} ::= {g.tok(a)}" for a in g.act_rule]
    header += [f"{g.cond_rule[c]} ::= {g.tok(c)}" for c in conditions]
    # Each child rule writes the separator after the child, so an inner
    # node's closer is followed by its parent's separator; the root's closer
    # by nothing (or by ']').
    lines = header + [f"{n} ::= {g.rules[n]}" for n in g.order]
    return "\n".join(lines) + "\n"
