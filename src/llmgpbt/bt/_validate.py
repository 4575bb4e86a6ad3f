"""Validity of a tree in token form (office-world.md section 8).

Two entry points: :func:`validate_tokens` reports *every* problem (for
users and for the LLM feedback loop); :func:`is_valid_tokens` is the
allocation-light boolean the GP calls hundreds of thousands of times.
"""

from __future__ import annotations

from typing import Collection, Sequence as Seq

from .._errors import Problem, TreeValidationError, did_you_mean
from ._catalogue import SkillCatalogue
from ._tree import CLOSE, FALLBACK, SEQUENCE, is_control_token, parallel_threshold

__all__ = ["validate_tokens", "check_tokens", "is_valid_tokens", "PROBLEM_KINDS"]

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
)


def _known(names: "SkillCatalogue | Collection[str] | None") -> Collection[str] | None:
    if names is None:
        return None
    if isinstance(names, SkillCatalogue):
        return frozenset(names.names)
    return names


def validate_tokens(
    tokens: Seq[object], names: "SkillCatalogue | Collection[str] | None" = None
) -> list[Problem]:
    """Every problem of ``tokens``; an empty list means the tree is valid.

    ``names`` are the known leaf names (a catalogue or a collection); with
    ``None`` any leaf name is accepted.
    """
    known = _known(names)
    if len(tokens) == 0:
        return [Problem("empty", "the tree is empty: expected at least one node")]
    problems: list[Problem] = []
    toks: list[str] = []
    for i, t in enumerate(tokens):
        if isinstance(t, str):
            toks.append(t)
        else:
            problems.append(Problem("not_a_string", f"expected a node name (a string), got {type(t).__name__}", i))
            toks.append("<?>")  # a placeholder leaf keeps the structure checks going
    # frames: [open token, its index, child count, index of the last child];
    # a root that is not a control node gets a virtual frame (token None) so
    # the rest of the list is still checked
    stack: list[list] = []
    if len(toks) > 1 and not toks[0].endswith("("):
        problems.append(Problem("root_not_control", "a tree of more than one node must start with a control node (s( f( p<z>( )", 0, toks[0]))
        stack.append([None, -1, 0, -1])
    root_closed = False
    for i, t in enumerate(toks):
        if root_closed:
            problems.append(Problem("after_root", "the root is already closed here: nothing may follow it", i, t))
            break
        if t == CLOSE:
            if not stack or stack[-1][0] is None:
                problems.append(Problem("extra_close", "`)` closes nothing: no control node is open", i, t))
                continue
            opener, at, count, last = stack.pop()
            if count == 0:
                problems.append(Problem("empty_control", f"`)` right after `{opener}`: a control node needs children", i, t))
            elif _is_condition(toks[last]):
                problems.append(Problem("last_child_condition", f"condition `{toks[last]}` is the last child of `{opener}` (token {at})", last, toks[last]))
            z = parallel_threshold(opener)
            if z is not None and count and not 1 <= z <= count:
                problems.append(Problem("parallel_threshold", f"`{opener}` needs a success threshold between 1 and its {count} children", at, opener))
            root_closed = not stack
            continue
        if stack:
            parent = stack[-1]
            parent[2] += 1
            parent[3] = i
            if (t == SEQUENCE or t == FALLBACK) and t == parent[0]:
                kind = "sequence" if t == SEQUENCE else "fallback"
                problems.append(Problem("nested_same_control", f"a {kind} directly inside a {kind}", i, t))
        if t.endswith("("):  # a control node; an unknown one still opens a level
            if not is_control_token(t):
                problems.append(Problem("unknown_node", f"unknown control node `{t}` (expected s( f( or p<z>( )", i, t))
            stack.append([t, i, 0, i])
            continue
        if known is not None and t not in known and t != "<?>":
            problems.append(Problem("unknown_node", f"unknown node `{t}` (not a skill of this robot){did_you_mean(t, known)}", i, t))
        if i + 1 < len(toks) and toks[i + 1] == t and _is_condition(t):
            problems.append(Problem("repeated_condition", f"condition `{t}` immediately repeated", i + 1, t))
    if stack and stack[-1][0] is None:
        stack.pop()
    for opener, at, _, _ in reversed(stack):
        problems.append(Problem("unclosed", f"`{opener}` opened at token {at} is never closed: expected `)`", len(toks)))
    return problems


def _is_condition(token: str) -> bool:
    return token.endswith("?")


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
            if counts[-1] == 0 or prev[-1] == "?":  # empty, or a condition as last child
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
            elif t not in known or (t == prev and t[-1] == "?"):
                return False
        prev = t
    return False
