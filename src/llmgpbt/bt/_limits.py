"""The input limits of a tree, written once.

Every reader (text parsers, token builders, serialisers, the XML importer,
tree files) checks these *before* any recursion or large allocation, so a
hostile input is refused quickly with a message that names the limit.
"""

from __future__ import annotations

from .._errors import Problem

__all__ = [
    "MAX_DEPTH",
    "MAX_TOKENS",
    "MAX_TEXT_CHARS",
    "MAX_NAME_CHARS",
    "MAX_PROBLEMS",
    "MAX_TREE_FILE_BYTES",
    "MAX_LINE_BYTES",
    "shorten",
    "TreeBudget",
]

#: levels of nesting of a tree (a single leaf has depth 1)
MAX_DEPTH = 200
#: tokens of a tree in token form (control nodes, leaves and closing brackets)
MAX_TOKENS = 10_000
#: characters of one tree text (compact, list or functional form)
MAX_TEXT_CHARS = 500_000
#: characters of one leaf name
MAX_NAME_CHARS = 100
#: problems kept in one error report; the rest are counted ("... and K more")
MAX_PROBLEMS = 50
#: bytes of a file of trees (or of one tree file: text, JSON, XML)
MAX_TREE_FILE_BYTES = 16 * 1024 * 1024
#: bytes of one line of a trees file
MAX_LINE_BYTES = MAX_TEXT_CHARS


def shorten(text: str, limit: int = 40) -> str:
    """``text`` cut to ``limit`` characters for a message: ``'abc... (5000 characters)'``.

    Messages never print a hostile input back whole.
    """
    if len(text) <= limit:
        return text
    return f"{text[:limit]}... ({len(text)} characters)"


class TreeBudget:
    """Counts the tokens and the nesting of a tree while it is read.

    ``over(token)`` is called once per token, in order; it returns the
    :class:`~llmgpbt.Problem` of the first limit passed (``index`` left to
    the caller), or ``None``.  Readers stop at that point, so nothing ever
    recurses or allocates past a limit.
    """

    __slots__ = ("count", "level")

    def __init__(self) -> None:
        self.count = 0
        self.level = 0

    def over(self, token: str, index: int | None = None) -> Problem | None:
        self.count += 1
        if self.count > MAX_TOKENS:
            return Problem("too_many_tokens", f"the tree has more than {MAX_TOKENS} tokens (the limit)", index)
        if len(token) > MAX_NAME_CHARS:
            return Problem("name_too_long", f"node name {shorten(token)!r} is longer than the limit of "
                           f"{MAX_NAME_CHARS} characters", index, shorten(token))
        if token == ")":
            self.level -= 1
        elif token.endswith("("):
            self.level += 1
            if self.level >= MAX_DEPTH:  # a control node at this level has leaves one level deeper
                return Problem("too_deep", f"the tree is nested deeper than the limit of {MAX_DEPTH} levels", index)
        return None
