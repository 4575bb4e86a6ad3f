"""Validity of a tree in token form (the benchmark's rules, listed in :data:`PROBLEM_KINDS`).

Two entry points: :func:`validate_tokens` reports *every* problem (for
users and for the LLM feedback loop); :func:`is_valid_tokens` is the
allocation-light boolean the GP calls hundreds of thousands of times.
"""

from __future__ import annotations

from typing import Collection, Sequence as Seq

from .._errors import Problem, TreeValidationError, did_you_mean
from ._catalogue import SkillCatalogue
from ._limits import MAX_PROBLEMS, TreeBudget
from ._tree import CLOSE, CONDITION_SUFFIX, FALLBACK, SEQUENCE, is_condition_name, is_control_token, parallel_threshold

__all__ = ["validate_tokens", "check_tokens", "check_tree_limits", "is_valid_tokens", "PROBLEM_KINDS"]

#: every ``Problem.kind`` the validator emits
PROBLEM_KINDS = (
    "empty",
    "not_a_string",
    "root_not_control",
    "unknown_node",
    "empty_control",
    "extra_close",
    "unclosed",
    "after_root",
    "repeated_condition",
    "nested_same_control",
    "last_child_condition",
    "parallel_threshold",
    "more_problems",
)


def _known(names: "SkillCatalogue | Collection[str] | None") -> Collection[str] | None:
    if names is None:
        return None
    if isinstance(names, SkillCatalogue):
        return frozenset(names.names)
    return names


def _strings(tokens: Seq[object], problems: list[Problem]) -> list[str]:
    toks: list[str] = []
    for i, t in enumerate(tokens):
        if isinstance(t, str):
            toks.append(t)
        else:
            problems.append(Problem("not_a_string", f"expected a node name (a string), got {type(t).__name__}", i))
            toks.append("<?>")  # a placeholder leaf keeps the structure checks going
    return toks


def _over_limit(toks: list[str]) -> Problem | None:
    budget = TreeBudget()
    for i, t in enumerate(toks):
        problem = budget.over(t, i)
        if problem is not None:
            return problem
    return None


class _Checker:
    """One pass over the tokens with a stack of open control nodes."""

    def __init__(self, toks: list[str], known: Collection[str] | None, problems: list[Problem]) -> None:
        self.toks = toks
        self.known = known
        self.problems = problems
        # frames: [open token, its index, child count, index of the last child]; a root that is
        # not a control node gets a virtual frame (token None) so the rest of the list is still checked
        self.stack: list[list] = []

    def add(self, kind: str, message: str, index: int | None, token: str | None = None) -> None:
        self.problems.append(Problem(kind, message, index, token))

    def run(self) -> None:
        toks = self.toks
        if len(toks) > 1 and not toks[0].endswith("("):
            self.add("root_not_control", "a tree of more than one node must start with a control node "
                     "(s( f( p<z>( )", 0, toks[0])
            self.stack.append([None, -1, 0, -1])
        for i, t in enumerate(toks):
            if t == CLOSE:
                if self.close(i, t):
                    if i + 1 < len(toks):
                        self.add("after_root", "the root is already closed here: nothing may follow it",
                                 i + 1, toks[i + 1])
                    break
            else:
                self.node(i, t)
        if self.stack and self.stack[-1][0] is None:
            self.stack.pop()
        for opener, at, _, _ in reversed(self.stack):
            self.add("unclosed", f"`{opener}` opened at token {at} is never closed: expected `)`", len(toks))

    def close(self, i: int, t: str) -> bool:
        """Handle a `)`; true when it closed the root."""
        if not self.stack or self.stack[-1][0] is None:
            self.add("extra_close", "`)` closes nothing: no control node is open", i, t)
            return False
        opener, at, count, last = self.stack.pop()
        toks = self.toks
        if count == 0:
            self.add("empty_control", f"`)` right after `{opener}`: a control node needs children", i, t)
        elif is_condition_name(toks[last]):
            self.add("last_child_condition", f"condition `{toks[last]}` is the last child of `{opener}` "
                     f"(token {at})", last, toks[last])
        z = parallel_threshold(opener)
        if z is not None and count and not 1 <= z <= count:
            self.add("parallel_threshold", f"`{opener}` needs a success threshold between 1 and its {count} "
                     "children", at, opener)
        return not self.stack

    def node(self, i: int, t: str) -> None:
        if self.stack:
            parent = self.stack[-1]
            parent[2] += 1
            parent[3] = i
            if (t == SEQUENCE or t == FALLBACK) and t == parent[0]:
                kind = "sequence" if t == SEQUENCE else "fallback"
                self.add("nested_same_control", f"a {kind} directly inside a {kind}", i, t)
        if t.endswith("("):  # a control node; an unknown one still opens a level
            if not is_control_token(t):
                self.add("unknown_node", f"unknown control node `{t}` (expected s( f( or p<z>( )", i, t)
            self.stack.append([t, i, 0, i])
            return
        known = self.known
        if known is not None and t not in known and t != "<?>":
            # "did you mean" costs a fuzzy match: only for the problems that will be shown
            hint = did_you_mean(t, known) if len(self.problems) < MAX_PROBLEMS else ""
            self.add("unknown_node", f"unknown node `{t}` (not a skill of this robot){hint}", i, t)
        toks = self.toks
        if i + 1 < len(toks) and toks[i + 1] == t and is_condition_name(t):
            self.add("repeated_condition", f"condition `{t}` immediately repeated", i + 1, t)


def _capped(problems: list[Problem]) -> list[Problem]:
    if len(problems) <= MAX_PROBLEMS:
        return problems
    more = len(problems) - MAX_PROBLEMS
    return problems[:MAX_PROBLEMS] + [Problem("more_problems", f"... and {more} more problem(s)")]


def validate_tokens(
    tokens: Seq[object], names: "SkillCatalogue | Collection[str] | None" = None
) -> list[Problem]:
    """Every problem of ``tokens`` (the first :data:`MAX_PROBLEMS`, then a count); empty means valid.

    ``names`` are the known leaf names (a catalogue or a collection); with
    ``None`` any leaf name is accepted.  One linear pass, no recursion: any
    size and depth is checked (the readers of untrusted text bound both
    first; :func:`check_tree_limits` applies the same limits to a list).
    """
    if len(tokens) == 0:
        return [Problem("empty", "the tree is empty: expected at least one node")]
    problems: list[Problem] = []
    toks = _strings(tokens, problems)
    _Checker(toks, _known(names), problems).run()
    return _capped(problems)


def check_tree_limits(tokens: Seq[str]) -> None:
    """Raise :class:`TreeValidationError` if ``tokens`` pass a tree limit (tokens, nesting, name length)."""
    problem = _over_limit(list(tokens))
    if problem is not None:
        raise TreeValidationError([problem])


def check_tokens(tokens: Seq[object], names: "SkillCatalogue | Collection[str] | None" = None) -> tuple[str, ...]:
    """Return ``tokens`` as a tuple, or raise :class:`TreeValidationError` with every problem."""
    problems = validate_tokens(tokens, names)
    if problems:
        raise TreeValidationError(problems)
    return tuple(tokens)  # type: ignore[arg-type]


def is_valid_tokens(tokens: Seq[str], known: Collection[str]) -> bool:
    """Fast validity check (same answers as :func:`validate_tokens`; the GP's hot loop).

    ``known`` holds the leaf names; only ``s(`` and ``f(`` control nodes are
    accepted here (the benchmark's GP has no Parallel).
    """
    n = len(tokens)
    if n == 1:
        return tokens[0] in known
    if n == 0:
        return False
    first = tokens[0]
    if first != SEQUENCE and first != FALLBACK:
        return False
    kinds = [first]  # open control nodes
    counts = [0]  # children seen so far of each
    prev = first
    last = n - 1
    for i in range(1, n):
        t = tokens[i]
        if t == CLOSE:
            if counts[-1] == 0 or prev[-1] == CONDITION_SUFFIX:  # empty, or a condition as last child
                return False
            kinds.pop()
            counts.pop()
            if not kinds:
                return i == last
        else:
            counts[-1] += 1
            if t == SEQUENCE or t == FALLBACK:
                if kinds[-1] == t:
                    return False
                kinds.append(t)
                counts.append(0)
            elif t not in known or (t == prev and t[-1] == CONDITION_SUFFIX):
                return False
        prev = t
    return False
