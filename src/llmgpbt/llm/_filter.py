"""The fitness filter: keep the LLM's valid trees that score well enough.

To keep :mod:`llmgpbt.llm` independent of worlds, the filter takes an
``evaluate(tokens) -> (fitness, completed)`` callable; the CLI builds it
from a world and :class:`llmgpbt.fitness.Evaluator`.  Every call is one
evaluation of ``episodes_per_evaluation`` episodes; identical trees are
evaluated once per run.
"""

from __future__ import annotations

import math
import re
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Sequence

from .._errors import ConfigError, Problem
from ..bt import SkillCatalogue, from_tokens, to_compact
from ._generate import GenerationStats, Sampling, generate_trees
from ._prompt import Prompt

__all__ = ["Threshold", "ScoredTree", "FilterStats", "FilterResult", "AnswerEvent", "filter_trees", "collect_trees",
           "quantile"]

Evaluate = Callable[[Sequence[str]], "tuple[float, bool]"]


@dataclass(frozen=True)
class Threshold:
    """Acceptance rule: ``fitness >= value`` (absolute), ``>= the q-quantile of the batch``, or everything."""

    value: float | None = None
    quantile: float | None = None

    def __post_init__(self) -> None:
        if self.value is not None and self.quantile is not None:
            raise ConfigError("a threshold is absolute or a quantile, not both")
        if self.quantile is not None and not 0.0 <= self.quantile <= 1.0:
            raise ConfigError(f"a quantile threshold must be between 0 and 1, not {self.quantile}")
        if self.value is not None and not math.isfinite(self.value):
            raise ConfigError("the threshold must be a finite number")

    @classmethod
    def parse(cls, text: "str | float | None") -> "Threshold":
        """``-30`` (absolute), ``q0.75`` / ``75%`` (quantile of the batch), ``none`` / ``all`` (accept every valid tree)."""
        if text is None:
            return cls()
        if isinstance(text, (int, float)):
            return cls(value=float(text))
        s = text.strip().lower()
        if s in ("", "none", "all"):
            return cls()
        m = re.fullmatch(r"q\s*([0-9.]+)|([0-9.]+)\s*%", s)
        try:
            if m:
                q = float(m.group(1)) if m.group(1) is not None else float(m.group(2)) / 100.0
                return cls(quantile=q)
            return cls(value=float(s))
        except ValueError:
            pass
        raise ConfigError(f"threshold {text!r}: expected a fitness (e.g. -30), a quantile (q0.75 or 75%) or 'none'")

    def cutoff(self, fitnesses: Sequence[float]) -> float:
        if self.value is not None:
            return self.value
        if self.quantile is not None and fitnesses:
            return quantile(fitnesses, self.quantile)
        return -math.inf

    def describe(self) -> str:
        if self.value is not None:
            return f"fitness >= {self.value:g}"
        if self.quantile is not None:
            return f"fitness >= the {self.quantile:g} quantile of the valid trees"
        return "every valid tree"

    def to_json(self) -> Any:
        if self.value is not None:
            return self.value
        if self.quantile is not None:
            return {"quantile": self.quantile}
        return None


def quantile(values: Sequence[float], q: float) -> float:
    """Linear-interpolation quantile (numpy's default method), without numpy."""
    xs = sorted(values)
    if not xs:
        raise ConfigError("quantile of no values")
    pos = (len(xs) - 1) * q
    lo = math.floor(pos)
    hi = min(lo + 1, len(xs) - 1)
    return xs[lo] + (xs[hi] - xs[lo]) * (pos - lo)


@dataclass(frozen=True)
class ScoredTree:
    tokens: tuple[str, ...]
    fitness: float
    completed: bool
    attempts: int = 1

    @property
    def compact(self) -> str:
        return to_compact(from_tokens(self.tokens))

    def to_dict(self) -> dict[str, Any]:
        return {"tree": self.compact, "fitness": self.fitness, "completed": self.completed}


@dataclass
class FilterStats:
    evaluations: int = 0
    episodes: int = 0
    evaluated: int = 0  # trees judged (duplicates included)
    accepted: int = 0
    cutoffs: list[float] = field(default_factory=list)

    @property
    def rate(self) -> float:
        return self.accepted / self.evaluated if self.evaluated else 0.0


class _Memo:
    """Evaluates each distinct tree once and counts evaluations and episodes."""

    def __init__(self, evaluate: Evaluate, episodes_per_evaluation: int, stats: FilterStats) -> None:
        if episodes_per_evaluation < 1:
            raise ConfigError("episodes_per_evaluation must be >= 1")
        self.evaluate = evaluate
        self.per = episodes_per_evaluation
        self.stats = stats
        self.seen: dict[tuple[str, ...], tuple[float, bool]] = {}

    def __call__(self, tokens: tuple[str, ...]) -> tuple[float, bool]:
        if tokens not in self.seen:
            fitness, completed = self.evaluate(tokens)
            self.seen[tokens] = (float(fitness), bool(completed))
            self.stats.evaluations += 1
            self.stats.episodes += self.per
        return self.seen[tokens]


def _judge(
    batch: Iterable[tuple[tuple[str, ...], int]], memo: _Memo, threshold: Threshold, stats: FilterStats,
    earlier: Sequence[float] = (),
) -> tuple[list[ScoredTree], list[ScoredTree]]:
    """Score ``batch``; a quantile cutoff is over ``earlier`` fitnesses plus the batch's."""
    scored = []
    for tokens, attempts in batch:
        fitness, completed = memo(tokens)
        scored.append(ScoredTree(tokens, fitness, completed, attempts))
    cutoff = threshold.cutoff([*earlier, *(s.fitness for s in scored)])
    if scored and (threshold.value is not None or threshold.quantile is not None):
        stats.cutoffs.append(cutoff)
    accepted = [s for s in scored if s.fitness >= cutoff]
    rejected = [s for s in scored if s.fitness < cutoff]
    stats.evaluated += len(scored)
    stats.accepted += len(accepted)
    return accepted, rejected


@dataclass(frozen=True)
class FilterResult:
    accepted: tuple[ScoredTree, ...]
    rejected: tuple[ScoredTree, ...]
    stats: FilterStats
    generation: GenerationStats | None = None
    requested: int = 0
    rounds: int = 0
    timed_out: bool = False  # the time limit ended the collection before n trees were accepted

    def to_stats(self) -> dict[str, Any]:
        f = self.stats
        gen = self.generation.to_dict() if self.generation else {}
        out: dict[str, Any] = {
            "answers": gen.get("answers", f.evaluated),
            "requests": gen.get("requests", 0),
            "attempts": {
                "answers": gen.get("answers", f.evaluated),
                "rejected_answers": gen.get("rejected_answers", 0),
                "gave_up": gen.get("gave_up", 0),
                "per_valid_tree": gen.get("attempts_per_valid_tree", {}),
            },
            "problems": gen.get("problems", {}),
            "valid": gen.get("valid", f.evaluated),
            "acceptance": {
                "requested": self.requested,
                "accepted": len(self.accepted),
                "evaluated": f.evaluated,
                "passed_threshold": f.accepted,
                "rate": round(f.rate, 6),
                "cutoffs": [round(c, 6) for c in f.cutoffs],
                "rounds": self.rounds,
            },
            "episodes": f.episodes,
            "evaluations": f.evaluations,
            "timed_out": self.timed_out,
        }
        return out


def filter_trees(
    trees: Iterable[Sequence[str]],
    evaluate: Evaluate,
    threshold: Threshold = Threshold(),
    *,
    episodes_per_evaluation: int = 1,
) -> FilterResult:
    """Judge a fixed batch of valid trees (the quantile is over this batch)."""
    stats = FilterStats()
    memo = _Memo(evaluate, episodes_per_evaluation, stats)
    accepted, rejected = _judge(((tuple(t), 1) for t in trees), memo, threshold, stats)
    return FilterResult(tuple(accepted), tuple(rejected), stats, None, len(accepted), 1)


@dataclass(frozen=True)
class AnswerEvent:
    """Progress of :func:`collect_trees`, sent to ``on_answer`` after every LLM answer is checked.

    ``answers`` counts the answers so far (follow-ups included), ``wanted``
    the trees asked for, ``valid`` the valid trees so far; ``fitness`` is
    this answer's tree fitness (``None``: not a valid tree),
    ``best_fitness`` the best so far; ``elapsed`` seconds since the start,
    ``seconds`` the time limit (``None``: none).
    """

    answers: int
    wanted: int
    valid: int
    fitness: float | None
    best_fitness: float | None
    elapsed: float
    seconds: float | None = None
    problems: tuple[str, ...] = ()  # problem kinds of this answer when it was rejected

    def describe(self) -> str:
        """A one-line progress text: ``answer 7/30: valid (-787.64); 7 valid, best -787.64; 12.3 s of 20 s``."""
        what = f"valid ({self.fitness:.2f})" if self.fitness is not None else \
            "rejected (" + (", ".join(sorted(set(self.problems))) or "no tree") + ")"
        best = f"best {self.best_fitness:.2f}" if self.best_fitness is not None else "no valid tree yet"
        limit = f" of {self.seconds:g} s" if self.seconds is not None else ""
        return (f"answer {self.answers}/{self.wanted}: {what}; {self.valid} valid, {best}; "
                f"{self.elapsed:.1f} s{limit}")


class _Progress:
    """The ``observe`` hook of the rounds: evaluates each valid tree at once and reports an :class:`AnswerEvent`."""

    def __init__(self, memo: _Memo, wanted: int, seconds: float | None, on_answer: Any, clock: Any) -> None:
        self.memo, self.wanted, self.seconds, self.on_answer, self.clock = memo, wanted, seconds, on_answer, clock
        self.start = clock()
        self.answers = self.valid = 0
        self.best: float | None = None

    def __call__(self, answer: str, tokens: tuple[str, ...] | None, problems: Sequence[Problem]) -> None:
        self.answers += 1
        fitness = None
        if tokens is not None:
            self.valid += 1
            fitness = self.memo(tokens)[0]
            self.best = fitness if self.best is None else max(self.best, fitness)
        if self.on_answer is not None:
            self.on_answer(AnswerEvent(self.answers, self.wanted, self.valid, fitness, self.best,
                                       self.clock() - self.start, self.seconds, tuple(p.kind for p in problems)))


def _check_limits(n: int, budget: int, batch_size: int | None, seconds: float | None) -> None:
    if n < 1:
        raise ConfigError(f"n must be >= 1, not {n}")
    if budget < 1:
        raise ConfigError(f"the answer budget must be >= 1, not {budget}")
    if batch_size is not None and (not isinstance(batch_size, int) or batch_size < 1):
        raise ConfigError(f"the batch size must be an integer >= 1, not {batch_size!r}")
    if seconds is not None and not (isinstance(seconds, (int, float)) and math.isfinite(seconds) and seconds > 0):
        raise ConfigError(f"the LLM time limit must be a finite number of seconds > 0, not {seconds!r}")


def collect_trees(
    provider: Any,
    prompt: Prompt,
    catalogue: SkillCatalogue,
    evaluate: Evaluate,
    n: int,
    *,
    threshold: Threshold = Threshold(),
    budget: int | None = None,
    batch_size: int | None = None,
    max_attempts: int = 3,
    sampling: Sampling = Sampling(),
    seed: int | None = None,
    allow_prose: bool = False,
    episodes_per_evaluation: int = 1,
    seconds: float | None = None,
    on_answer: Callable[[AnswerEvent], None] | None = None,
    clock: Callable[[], float] = time.monotonic,
) -> FilterResult:
    """Ask, validate, evaluate and filter until ``n`` trees are accepted or ``budget`` answers are spent.

    Each round asks for ``batch_size`` (default: the number still missing)
    first answers, regenerates rejected ones (:func:`generate_trees`), and
    judges the valid trees of the round (a quantile threshold is over every
    valid tree judged so far, this round's included; earlier decisions
    stand).  ``budget`` (default ``max(4 * n, n * max_attempts)``) bounds
    the answers, follow-ups included (fewer attempts per tree near the end).
    ``seconds`` bounds the time: once it is up no further request is made
    and the trees so far are judged (``timed_out``).  ``on_answer`` gets an
    :class:`AnswerEvent` after every answer.  Returns the ``n`` best accepted
    trees (other accepted ones count as rejected).
    """
    budget = max(4 * n, n * max_attempts) if budget is None else budget
    _check_limits(n, budget, batch_size, seconds)
    deadline = None if seconds is None else clock() + seconds
    gen_total = GenerationStats()
    fstats = FilterStats()
    memo = _Memo(evaluate, episodes_per_evaluation, fstats)
    observe = _Progress(memo, n, seconds, on_answer, clock)
    accepted: list[ScoredTree] = []
    rejected: list[ScoredTree] = []
    rounds, timed_out = 0, False
    while len(accepted) < n and gen_total.answers < budget and not timed_out:
        left = budget - gen_total.answers
        want = max(1, min(batch_size or (n - len(accepted)), left))
        # follow-ups may overrun the budget by at most (max_attempts - 1) answers per tree; cap attempts
        attempts = max(1, min(max_attempts, left // want))
        result = generate_trees(provider, prompt, catalogue, want, max_attempts=attempts, sampling=sampling,
                                seed=seed, allow_prose=allow_prose, round_label=rounds, observe=observe,
                                deadline=deadline, clock=clock)
        gen_total.merge(result.stats)
        rounds += 1
        timed_out = result.timed_out or (deadline is not None and clock() >= deadline)
        earlier = [t.fitness for t in (*accepted, *rejected)]
        acc, rej = _judge(((c.tokens, c.attempts) for c in result.candidates), memo, threshold, fstats, earlier)
        accepted += acc
        rejected += rej
    best, extra = _best(accepted, n)
    return FilterResult(tuple(best), tuple(rejected + extra), fstats, gen_total, n, rounds,
                        timed_out and len(best) < n)


def _best(accepted: Sequence[ScoredTree], n: int) -> tuple[list[ScoredTree], list[ScoredTree]]:
    """The ``n`` fittest (ties: the earlier first) and the rest."""
    order = sorted(range(len(accepted)), key=lambda i: (-accepted[i].fitness, i))
    return [accepted[i] for i in order[:n]], [accepted[i] for i in order[n:]]
