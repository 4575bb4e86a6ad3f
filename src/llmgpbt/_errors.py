"""One error hierarchy for the whole package.

Every error the project raises on purpose derives from :class:`LlmgpbtError`,
so a caller (the CLI, a user's script) can catch one type and print a clear
message instead of a traceback.
"""

from __future__ import annotations

from dataclasses import dataclass
from difflib import get_close_matches
from typing import Iterable, Sequence

__all__ = [
    "LlmgpbtError",
    "Problem",
    "ParseError",
    "TreeValidationError",
    "UnknownNameError",
    "ConfigError",
    "ProviderError",
    "DeadlineExceeded",
    "did_you_mean",
]


class LlmgpbtError(Exception):
    """Base class of every error raised by llmgpbt."""


@dataclass(frozen=True)
class Problem:
    """One thing wrong with a tree text or token list.

    ``index`` is the 0-based token position (or character offset for
    ``kind == "syntax"`` problems found before tokenising), ``None`` when
    the problem concerns the tree as a whole.
    """

    kind: str
    message: str
    index: int | None = None
    token: str | None = None

    def __str__(self) -> str:
        if self.index is None:
            where = "tree"
        elif self.kind == "syntax":
            where = f"character {self.index}"
        else:
            where = f"token {self.index}"
        if self.token is not None and self.index is not None:
            where += f" ({self.token!r})"
        return f"{where}: {self.message}"


class _ProblemsError(LlmgpbtError):
    def __init__(self, problems: Sequence[Problem], what: str) -> None:
        self.problems: tuple[Problem, ...] = tuple(problems)
        lines = [f"{what}: {len(self.problems)} problem(s)"]
        lines += [f"  - {p}" for p in self.problems]
        super().__init__("\n".join(lines))


class ParseError(_ProblemsError):
    """A text could not be read as a behaviour tree."""

    def __init__(self, problems: Sequence[Problem]) -> None:
        super().__init__(problems, "cannot parse tree")


class TreeValidationError(_ProblemsError):
    """A token list is not a valid tree; ``problems`` lists every problem."""

    def __init__(self, problems: Sequence[Problem]) -> None:
        super().__init__(problems, "invalid tree")


def did_you_mean(name: str, known: Iterable[str]) -> str:
    """A ' (did you mean `x`?)' suffix, or '' when nothing is close."""
    close = get_close_matches(name, list(known), n=1, cutoff=0.6)
    return f" (did you mean `{close[0]}`?)" if close else ""


class UnknownNameError(LlmgpbtError, KeyError):
    """A name (world, profile, skill set, provider...) is not known."""

    def __init__(self, what: str, name: str, known: Iterable[str]) -> None:
        known = sorted(known)
        self.name = name
        self.known = tuple(known)
        msg = f"unknown {what} {name!r}{did_you_mean(name, known)}; known: {', '.join(known)}"
        super().__init__(msg)

    def __str__(self) -> str:  # KeyError would repr() the message
        return self.args[0]


class ConfigError(LlmgpbtError, ValueError):
    """A parameter or setting is out of range or inconsistent."""


class ProviderError(LlmgpbtError):
    """An LLM provider could not produce answers (network, key, model file...)."""


class DeadlineExceeded(ProviderError):
    """A request's deadline (the LLM phase's time limit) passed before its answers were complete."""
