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
import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Any, Callable, Collection, Iterator, Sequence

from .._errors import ConfigError, DeadlineExceeded, ParseError, Problem
from ..bt import SkillCatalogue, validate_tokens
from ._extract import extract_tree
from ._prompt import Prompt, feedback_message
from ._request import GenerationRequest

__all__ = [
    "Sampling",
    "Candidate",
    "GenerationStats",
    "GenerationResult",
    "check_answer",
    "generate_trees",
    "derive_seed",
    "COPIED_EXAMPLE",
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


COPIED_EXAMPLE = "copied_example"


def check_answer(
    text: str, catalogue: SkillCatalogue, *, allow_prose: bool = False,
    copies: Collection[tuple[str, ...]] = (),
) -> tuple[tuple[str, ...] | None, list[Problem]]:
    """(tokens, problems) of one answer; tokens is ``None`` when no tree could be read.

    ``copies`` are token lists written in the prompt (its format example,
    :attr:`Prompt.examples`): an answer that is exactly one of them is no
    plan for the task and gets a ``copied_example`` problem.
    """
    try:
        ex = extract_tree(text, allow_prose=allow_prose)
    except ParseError as exc:
        return None, list(exc.problems)
    problems = validate_tokens(ex.tokens, catalogue)
    if not problems and ex.tokens in copies:
        problems = [Problem(COPIED_EXAMPLE, "the answer is a copy of the format example of the prompt, "
                                            "not a tree for the task")]
    return ex.tokens, problems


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
    """The valid trees of one round, its counts, and whether it stopped at the deadline."""

    candidates: tuple[Candidate, ...]
    stats: GenerationStats
    timed_out: bool = False


#: ``observe(answer_text, tokens or None, problems)``, called after every answer is checked
Observer = Callable[[str, "tuple[str, ...] | None", Sequence[Problem]], None]


class _Round:
    """One round of :func:`generate_trees`: its requests, validation loop and counts."""

    def __init__(self, provider: Any, prompt: Prompt, catalogue: SkillCatalogue, sampling: Sampling,
                 seed: int | None, round_label: object, allow_prose: bool, observe: Observer | None,
                 deadline: float | None, clock: Callable[[], float]) -> None:
        self.provider, self.prompt, self.catalogue, self.sampling = provider, prompt, catalogue, sampling
        self.seed, self.round_label, self.allow_prose = seed, round_label, allow_prose
        self.observe, self.deadline, self.clock = observe, deadline, clock
        self.stats = GenerationStats()
        self.timed_out = False

    def time_is_up(self) -> bool:
        if self.deadline is not None and self.clock() >= self.deadline:
            self.timed_out = True
        return self.timed_out

    def request(self, messages: Sequence[dict], count: int, *labels: object) -> list[str]:
        req = GenerationRequest(
            messages=tuple(messages), n=count, temperature=self.sampling.temperature, top_p=self.sampling.top_p,
            seed=derive_seed(self.seed, self.round_label, *labels), max_tokens=self.sampling.max_tokens,
            grammar=self.sampling.grammar,
            deadline=self.deadline if self.clock is time.monotonic else None,  # providers use monotonic time
        )
        self.stats.requests += 1
        try:
            answers = self.provider.generate(req)
        except DeadlineExceeded:
            self.timed_out = True
            raise
        self.stats.answers += len(answers)
        return answers

    def first_answers(self, n: int) -> Iterator[str]:
        """The ``n`` first answers: one request, or one request per answer for a sequential provider."""
        if not getattr(self.provider, "sequential", False):
            yield from self.request(self.prompt.messages(), n, "first")
            return
        for slot in range(n):
            if slot and self.time_is_up():
                return
            yield self.request(self.prompt.messages(), 1, "first", slot)[0]

    def check(self, answer: str) -> tuple[tuple[str, ...] | None, list[Problem]]:
        tokens, problems = check_answer(answer, self.catalogue, allow_prose=self.allow_prose,
                                        copies=self.prompt.examples)
        if self.observe is not None:
            self.observe(answer, tokens if not problems else None, problems)
        return tokens, problems

    def settle(self, slot: int, answer: str, max_attempts: int) -> Candidate | None:
        """Validate one slot's answer, sending it back with its problems until valid or out of attempts."""
        conversation = list(self.prompt.messages())
        rejected: list[tuple[Problem, ...]] = []
        for attempt in range(1, max_attempts + 1):
            if attempt > 1:
                if self.time_is_up():
                    break
                answer = self.request(conversation, 1, "retry", slot, attempt)[0]
            tokens, problems = self.check(answer)
            if not problems and tokens is not None:
                self.stats.valid += 1
                self.stats.attempts[attempt] += 1
                return Candidate(tokens, answer, attempt, tuple(rejected))
            self.stats.rejected_answers += 1
            self.stats.problems.update(p.kind for p in problems)
            rejected.append(tuple(problems))
            conversation += [
                {"role": "assistant", "content": answer},
                {"role": "user", "content": feedback_message(problems, self.prompt.form)},
            ]
        self.stats.gave_up += 1
        return None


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
    observe: Observer | None = None,
    deadline: float | None = None,
    clock: Callable[[], float] = time.monotonic,
) -> GenerationResult:
    """Ask ``provider`` for ``n`` trees; regenerate rejected answers with feedback.

    One request for the ``n`` first answers (one per answer when the
    provider is ``sequential``, e.g. the embedded model), then one follow-up
    request per rejected answer until it is valid or ``max_attempts``
    answers were spent on it (then it counts in ``gave_up``).  Seeds of the
    requests are derived from ``seed`` and ``round_label``, so another round
    gets other samples and a rerun the same ones (and hits the answer
    cache).  ``observe`` sees every answer once checked; past ``deadline``
    (a ``clock()`` time, passed on in each request) no further request is
    made, a request the provider cuts short (:class:`DeadlineExceeded`)
    ends the round, and the trees so far are returned with ``timed_out``.
    """
    if n < 1:
        raise ConfigError(f"n must be >= 1, not {n}")
    if max_attempts < 1:
        raise ConfigError(f"max_attempts must be >= 1, not {max_attempts}")
    rnd = _Round(provider, prompt, catalogue, sampling, seed, round_label, allow_prose, observe, deadline, clock)
    candidates = []
    try:
        for slot, answer in enumerate(rnd.first_answers(n)):
            candidate = rnd.settle(slot, answer, max_attempts)
            if candidate is not None:
                candidates.append(candidate)
    except DeadlineExceeded:
        pass  # the time is up: the trees so far are the round's result
    return GenerationResult(tuple(candidates), rnd.stats, rnd.timed_out)
