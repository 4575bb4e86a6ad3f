"""Validation with regeneration (the method's "BT nodes validation").

Each answer is read (:func:`extract_tree`) and validated against the skill
catalogue (:func:`llmgpbt.bt.validate_tokens`).  A rejected answer - no
tree, prose hiding the tree, unknown skills, structural errors - is sent
back to the LLM in a follow-up message that lists every problem, and the
LLM answers again, up to ``max_attempts`` answers per tree.  Counts of
requests, answers, attempts per tree and of every problem kind are kept in
:class:`GenerationStats`.
"""

from __future__ import annotations

import hashlib
from collections import Counter
from dataclasses import dataclass, field
from typing import Any, Sequence

from .._errors import ConfigError, ParseError, Problem
from ..bt import SkillCatalogue, validate_tokens
from ._extract import extract_tree
from ._prompt import Prompt, feedback_message
from ._providers import GenerationRequest

__all__ = [
    "Sampling",
    "Candidate",
    "GenerationStats",
    "GenerationResult",
    "check_answer",
    "generate_trees",
    "derive_seed",
]


def derive_seed(seed: int | None, *labels: object) -> int | None:
    """A 31-bit seed derived from ``seed`` and ``labels`` (``None`` stays ``None``)."""
    if seed is None:
        return None
    key = ":".join(str(x) for x in (seed, *labels)).encode()
    return int.from_bytes(hashlib.blake2b(key, digest_size=8).digest(), "little") % (2**31 - 1)


@dataclass(frozen=True)
class Sampling:
    """Sampling parameters of every request (the paper's: temperature 1.2, top_p 0.95)."""

    temperature: float = 1.2
    top_p: float = 0.95
    max_tokens: int = 1024
    grammar: str | None = field(default=None, repr=False)


def check_answer(
    text: str, catalogue: SkillCatalogue, *, allow_prose: bool = False
) -> tuple[tuple[str, ...] | None, list[Problem]]:
    """(tokens, problems) of one answer; tokens is ``None`` when no tree could be read."""
    try:
        ex = extract_tree(text, allow_prose=allow_prose)
    except ParseError as exc:
        return None, list(exc.problems)
    return ex.tokens, validate_tokens(ex.tokens, catalogue)


@dataclass(frozen=True)
class Candidate:
    """A tree that passed validation, with its history.

    ``attempts`` is how many answers it took (1 = valid at once);
    ``rejected`` holds the problems of each rejected earlier answer.
    """

    tokens: tuple[str, ...]
    answer: str
    attempts: int
    rejected: tuple[tuple[Problem, ...], ...] = ()


@dataclass
class GenerationStats:
    requests: int = 0
    answers: int = 0
    valid: int = 0
    gave_up: int = 0
    attempts: Counter = field(default_factory=Counter)  # attempts needed -> number of valid trees
    problems: Counter = field(default_factory=Counter)  # problem kind -> count over all rejected answers
    rejected_answers: int = 0

    def merge(self, other: "GenerationStats") -> None:
        self.requests += other.requests
        self.answers += other.answers
        self.valid += other.valid
        self.gave_up += other.gave_up
        self.attempts.update(other.attempts)
        self.problems.update(other.problems)
        self.rejected_answers += other.rejected_answers

    def to_dict(self) -> dict[str, Any]:
        return {
            "requests": self.requests,
            "answers": self.answers,
            "valid": self.valid,
            "rejected_answers": self.rejected_answers,
            "gave_up": self.gave_up,
            "attempts_per_valid_tree": {str(k): v for k, v in sorted(self.attempts.items())},
            "problems": dict(sorted(self.problems.items())),
        }


@dataclass(frozen=True)
class GenerationResult:
    candidates: tuple[Candidate, ...]
    stats: GenerationStats


def generate_trees(
    provider: Any,
    prompt: Prompt,
    catalogue: SkillCatalogue,
    n: int,
    *,
    max_attempts: int = 3,
    sampling: Sampling = Sampling(),
    seed: int | None = None,
    allow_prose: bool = False,
    round_label: object = 0,
) -> GenerationResult:
    """Ask ``provider`` for ``n`` trees; regenerate rejected answers with feedback.

    One request for the ``n`` first answers, then one follow-up request per
    rejected answer until it is valid or ``max_attempts`` answers were
    spent on it (then it counts in ``gave_up``).  Seeds of the requests are
    derived from ``seed`` and ``round_label``, so another round gets other
    samples and a rerun the same ones (and hits the answer cache).
    """
    if n < 1:
        raise ConfigError(f"n must be >= 1, not {n}")
    if max_attempts < 1:
        raise ConfigError(f"max_attempts must be >= 1, not {max_attempts}")
    stats = GenerationStats()
    base = prompt.messages()

    def request(messages: Sequence[dict], count: int, *labels: object) -> list[str]:
        req = GenerationRequest(
            messages=tuple(messages), n=count, temperature=sampling.temperature, top_p=sampling.top_p,
            seed=derive_seed(seed, round_label, *labels), max_tokens=sampling.max_tokens, grammar=sampling.grammar,
        )
        stats.requests += 1
        answers = provider.generate(req)
        stats.answers += len(answers)
        return answers

    first = request(base, n, "first")
    candidates: list[Candidate] = []
    for slot, answer in enumerate(first):
        conversation = list(base)
        rejected: list[tuple[Problem, ...]] = []
        attempt = 1
        while True:
            tokens, problems = check_answer(answer, catalogue, allow_prose=allow_prose)
            if not problems and tokens is not None:
                candidates.append(Candidate(tokens, answer, attempt, tuple(rejected)))
                stats.valid += 1
                stats.attempts[attempt] += 1
                break
            stats.rejected_answers += 1
            stats.problems.update(p.kind for p in problems)
            rejected.append(tuple(problems))
            if attempt >= max_attempts:
                stats.gave_up += 1
                break
            conversation += [
                {"role": "assistant", "content": answer},
                {"role": "user", "content": feedback_message(problems, prompt.form)},
            ]
            attempt += 1
            answer = request(conversation, 1, "retry", slot, attempt)[0]
    return GenerationResult(tuple(candidates), stats)
