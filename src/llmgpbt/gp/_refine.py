"""Refinement search: iterated local search over a structural neighbourhood, noise-aware (docs/refine.md).

From the best of the initial trees, a first-improvement local search walks
the structural neighbourhood (:mod:`._neighbourhood`: shrinking edits
first, then size-keeping ones, exchanges, growing edits, two-action
grafts, compound edits of two or three coordinated changes), a batch of new neighbours per iteration.  A neighbour surely
better than the current tree by more than half the ``tie`` is taken at
once; when a batch brings no improvement but a neighbour as good as the
level of the last improvement (within ``tie``), the search steps onto it
(neutral move; the level stays, so noise cannot make the walk drift
down).  The first local searches (from the best initial tree, then from
each of the next ``restarts`` best) are surveys: they scan only the
cheap groups up to ``survey``; the deep search from the best tree they
found scans every group.  At a local optimum after that (the whole
neighbourhood seen) the search is kicked: a crossover of
the best tree with an elite or initial tree or an earlier local optimum, or
a few random edits.  No
better tree for ``patience`` episodes, and for at least as many episodes as
it took to find the best one: converged.

Noise: every comparison is statistical and its cost adapts to the noise it
meets (the gp layer cannot ask the world; the office world's
"deterministic" profile is noisy for trees that get lost).  A tree's
fitness is the mean of its episodes; each new current tree gets a second
episode, and a neighbour whose first episode beats the current mean races
it (both get episodes until their means differ by ``confidence`` standard
errors, or the challenger has ``race_episodes``).  Once some tree has shown
a spread above ``tie``, the returned tree comes out of a final race among
the best ``final_contenders``.  ``noise="deterministic"`` (one episode per
tree) and ``noise="stochastic"`` (always the final race) override this.
"""

from __future__ import annotations

import math
import random
import time
from dataclasses import asdict, dataclass
from typing import Any, Callable, Iterable, Iterator, Mapping, Sequence

from .._errors import ConfigError
from ._engine import EvaluationCall, GPResult, MapFn, tree_seed
from ._neighbourhood import LAST_GROUP, neighbours, random_neighbour
from ._operators import NodeSet, TokenTree, crossover, random_population
from ._options import RunOptions, as_rng, params_from_dict
from ._racing import compare, halving_schedule, mean, std
from ._records import RunFiles
from ._state import FIELD_CHECKS, check_fields, check_trees

__all__ = ["RefineParams", "refine"]

NOISE_MODES = ("auto", "deterministic", "stochastic")


@dataclass(frozen=True)
class RefineParams:
    """Settings of :func:`refine` (defaults: what ``llmgpbt plan`` runs).

    ``budget``: episodes (``RunOptions.budget`` may lower it); ``population``:
    initial trees are completed with random trees of ``initial_nodes`` nodes
    up to this many; ``batch``: new evaluations per iteration (one ``map``
    call); ``tie``: fitness differences up to this are ties; ``drift``: a
    neutral move may lose up to ``max(tie, drift * |level|)`` against the
    level of the last improvement (default 0: ``tie``); ``neutral``: neutral
    moves in a row before the local search stops walking; ``kick``: random
    edits of a perturbation; ``restarts``: after the first local search, one
    from each of the next best initial trees (as they are), this many;
    ``survey``: the last neighbourhood group these first local searches
    scan (0 shrinking, 1 size-keeping, 2 exchanges, ... 5 compound edits),
    the deep search from the best tree they found scans all; ``patience``:
    episodes without a better best tree (and at
    least as many as the best took to find) before the search counts as
    converged; ``noise``: ``auto`` (statistical comparisons, final race once
    noise was seen), ``deterministic`` (one episode per tree) or
    ``stochastic`` (always the final race); ``confidence``: standard errors
    that tell two means apart; ``race_episodes`` / ``incumbent_episodes``:
    most episodes of a challenger in one race / of the current tree;
    ``final_contenders`` and ``final_episodes``: the final race; ``elite``:
    trees kept as crossover partners and restart points (and returned as
    the population); ``target``: stop once the best fitness reaches it.
    """

    budget: int = 50_000
    population: int = 16
    initial_nodes: int = 4
    batch: int = 8
    tie: float = 0.1
    drift: float = 0.0
    neutral: int = 40
    kick: int = 2
    restarts: int = 3
    survey: int = 2
    patience: int = 10_000
    noise: str = "auto"
    confidence: float = 2.0
    race_episodes: int = 16
    incumbent_episodes: int = 64
    final_contenders: int = 8
    final_episodes: int = 200
    elite: int = 30
    target: float | None = None

    def __post_init__(self) -> None:
        problems = []
        for name, low in (("budget", 1), ("population", 1), ("initial_nodes", 1), ("batch", 1), ("neutral", 0),
                          ("kick", 1), ("restarts", 0), ("patience", 1), ("race_episodes", 1),
                          ("incumbent_episodes", 1),
                          ("final_contenders", 1), ("final_episodes", 1), ("elite", 2)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                problems.append(f"{name} must be a whole number >= {low}, not {value!r}")
        if isinstance(self.survey, bool) or not isinstance(self.survey, int) or not 0 <= self.survey <= LAST_GROUP:
            problems.append(f"survey must be a neighbourhood group 0-{LAST_GROUP}, not {self.survey!r}")
        for name in ("tie", "drift", "confidence"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value < math.inf:
                problems.append(f"{name} must be a number >= 0, not {value!r}")
        if self.noise not in NOISE_MODES:
            problems.append(f"noise must be one of {', '.join(NOISE_MODES)}, not {self.noise!r}")
        if self.target is not None and (isinstance(self.target, bool) or not isinstance(self.target, (int, float))
                                        or math.isnan(self.target)):
            problems.append(f"target must be a number, not {self.target!r}")
        if problems:
            raise ConfigError("refine parameters: " + "; ".join(problems))

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "RefineParams":
        return params_from_dict(cls, data, "refine parameters")

    def final_cost(self) -> int:
        """Most episodes the final race can spend (kept aside from the search's budget when stochastic)."""
        return sum(k * n for k, n in halving_schedule(self.final_contenders, self.final_episodes))


class _Budget(Exception):
    """The episode budget is spent."""


class _Search:
    """State of one refinement run; an iteration at a time (one batch, or one round of the final race)."""

    def __init__(self, p: RefineParams, nodes: NodeSet, call: EvaluationCall, map_fn: MapFn, budget: int) -> None:
        self.p, self.nodes, self.call, self.map = p, nodes, call, map_fn
        self.budget = budget
        self.values: dict[TokenTree, list[float]] = {}
        self._stats: dict[TokenTree, tuple[float, float, int]] = {}
        self.born: dict[TokenTree, int] = {}
        self.elite: dict[TokenTree, None] = {}
        self.episodes = 0
        self.rng = random.Random()
        self.eval_base = 0
        self.iteration = 0
        self.noisy = p.noise != "deterministic"
        self.noise_seen = p.noise == "stochastic"
        self.cur: TokenTree = ()
        self.level = -math.inf
        self.visited: dict[TokenTree, None] = {}
        self.neutral_steps = 0
        self.scan_seed = 0
        self.scan_pos = 0
        self.scan_group = 0
        self.scan_from = 0  # after a neutral move: groups 1 .. scan_from - 1 are skipped (seen on its equal)
        self._scan: Iterator[tuple[int, TokenTree]] | None = None
        self.best_key = -math.inf  # rank of the best tree when it last got better
        self.best_since = 0  # episodes spent then
        self.phase = "search"
        self.contenders: list[TokenTree] = []
        self.final_round = 0
        self.stopped = ""
        self.initial_fitness: list[float] = []
        self.kicks = 0
        self.seeds: list[TokenTree] = []  # the initial trees: partners and restart points that keep their variety
        self.optima: list[TokenTree] = []  # distinct local optima met (the best ``elite``): crossover partners
        self.patience_if: Callable[[TokenTree], bool] | None = None
        self._patience_memo: dict[TokenTree, bool] = {}

    # ---------------------------------------------------------- values
    def stats(self, t: TokenTree) -> tuple[float, float, int]:
        """(mean, standard deviation, episodes) of a tree, memoised until it gets another episode."""
        got = self._stats.get(t)
        if got is None:
            vals = self.values[t]
            got = self._stats[t] = (mean(vals), std(vals), len(vals))
        return got

    def value(self, t: TokenTree) -> float:
        return self.stats(t)[0]

    def spread(self) -> float:
        """The episode spread of the current tree (stands in for a single episode's unknown spread)."""
        if self.cur not in self.values:
            return self.p.tie
        _, s, n = self.stats(self.cur)
        return s if n >= 2 else self.p.tie

    def key(self, t: TokenTree) -> float:
        """Rank of a tree: its mean, less ``confidence`` standard errors unless the world is declared deterministic."""
        m, s, n = self.stats(t)
        if not self.noisy:
            return m
        return m - self.p.confidence * (s if n >= 2 else self.spread()) / math.sqrt(n)

    def best_tree(self) -> TokenTree:
        pool = list(self.elite) + ([self.cur] if self.cur in self.values else [])
        return max(pool, key=self.key)

    def limit(self) -> int:
        """Episodes the current phase may reach (the search keeps the final race's share when stochastic)."""
        if self.phase == "final" or not self.noisy:
            return self.budget
        return self.budget - min(self.p.final_cost(), self.budget // 5)

    def evaluate(self, requests: Sequence[tuple[TokenTree, int]]) -> None:
        """Run ``count`` more episodes of each tree (episode k of a tree has seed ``tree_seed(base, tree, k)``)."""
        jobs: list[tuple[TokenTree, int]] = []
        for t, count in requests:
            n = len(self.values.get(t, ()))
            jobs.extend((t, tree_seed(self.eval_base, t, k)) for k in range(n, n + count))
        room = max(0, self.limit() - self.episodes)
        short = len(jobs) > room
        jobs = jobs[:room]
        if jobs:
            results = list(self.map(self.call, jobs))
            if len(results) != len(jobs):
                raise ConfigError(f"the map returned {len(results)} results for {len(jobs)} evaluations")
            for (t, _), v in zip(jobs, results):
                v = float(v)
                self.values.setdefault(t, []).append(-math.inf if math.isnan(v) else v)
                self._stats.pop(t, None)
                self.episodes += 1
                self.born.setdefault(t, self.episodes)
            self.remember_all(dict.fromkeys(t for t, _ in jobs))
        if short:
            raise _Budget()

    def remember(self, t: TokenTree) -> None:
        """Keep ``t`` among the elite (the best ``elite`` trees by :meth:`key`)."""
        self.remember_all((t,))

    def remember_all(self, trees: Iterable[TokenTree]) -> None:
        """:meth:`remember` each of ``trees`` in turn; the ranks are computed once (no episode comes in between)."""
        keys: dict[TokenTree, float] | None = None
        for t in trees:
            self.elite[t] = None
            if len(self.elite) > self.p.elite:
                if keys is None:
                    keys = {e: self.key(e) for e in self.elite}
                elif t not in keys:
                    keys[t] = self.key(t)
                del self.elite[min(self.elite, key=keys.__getitem__)]

    # ---------------------------------------------------------- local search
    def new_scan(self) -> None:
        self.scan_seed = self.rng.getrandbits(64)
        self.scan_pos = 0
        self.scan_group = 0
        self.scan_from = 0
        self._scan = None

    def next_batch(self) -> list[TokenTree]:
        """The next neighbours of the current tree, up to ``batch`` not evaluated yet (cached ones ride along)."""
        if self._scan is None:
            self._scan = neighbours(self.cur, self.nodes, random.Random(self.scan_seed))
            for _ in range(self.scan_pos):
                next(self._scan, None)
        out: list[TokenTree] = []
        new = 0
        depth = self.depth()
        for g, t in self._scan:
            if g > depth:
                break
            self.scan_pos += 1
            if 0 < g < self.scan_from:
                continue
            self.scan_group = g
            out.append(t)
            if t not in self.values:
                new += 1
                if new >= self.p.batch:
                    break
        return out

    def surveys(self) -> int:
        """Local searches from the next best initial trees (``restarts``, at most) before the deep search."""
        return min(self.p.restarts, len(self.seeds) - 1)

    def depth(self) -> int:
        """The last neighbourhood group the current local search scans: ``survey`` while surveying."""
        return self.p.survey if self.kicks <= self.surveys() and self.surveys() > 0 else LAST_GROUP

    def move_to(self, t: TokenTree, improved: bool) -> None:
        self.cur = t
        self.probe(t)
        group = self.scan_group
        self.new_scan()
        if improved:
            self.level = self.value(t)
            self.visited = {t: None}
            self.neutral_steps = 0
        else:
            # an equal tree: the size-keeping and later groups its equal exhausted are not scanned again
            # (the shrinking edits are: they are few, and an equal tree often has a smaller neighbour)
            self.visited[t] = None
            self.neutral_steps += 1
            self.scan_from = group

    def probe(self, t: TokenTree) -> None:
        """More episodes of each new current tree: its spread is the noise its challengers are judged against.

        Two episodes while no tree has shown noise; once one has (two episodes
        of a tree differ by more than ``tie``: the world is stochastic), a
        quarter of ``race_episodes``.
        """
        if not self.noisy:
            return
        want = max(2, self.p.race_episodes // 4) if self.noise_seen else 2
        have = len(self.values[t])
        if have < want:
            self.evaluate([(t, want - have)])
        if not self.noise_seen:
            vals = self.values[t]
            self.noise_seen = max(vals) - min(vals) > self.p.tie

    def pick(self, batch: Sequence[TokenTree]) -> None:
        """Deterministic step: the best improvement of the batch, else a neutral move."""
        half = self.p.tie / 2
        better = [t for t in batch if self.value(t) > self.level + half]
        if better:
            self.move_to(max(better, key=self.value), True)
            return
        self.neutral_move(batch)

    def slack(self) -> float:
        """How much worse than the level a neutral move may be: ``tie``, or ``drift`` of the level's size."""
        return max(self.p.tie, self.p.drift * abs(self.level)) if math.isfinite(self.level) else self.p.tie

    def neutral_move(self, batch: Sequence[TokenTree]) -> None:
        """Step onto a neighbour as good as the level (within ``tie``), once the shrinking edits are all seen."""
        if self.neutral_steps >= self.p.neutral or self.scan_group == 0:
            return
        for t in batch:
            if t not in self.visited and self.value(t) >= self.level - self.slack():
                self.move_to(t, False)
                return

    def race(self, c: TokenTree) -> bool:
        """Challenger ``c`` against the current tree: episodes for both until their means differ surely."""
        p, inc = self.p, self.cur
        while True:
            nc = len(self.values[c])
            verdict = compare(self.values[c], self.values[inc], p.confidence, self.spread())
            if verdict < 0:
                return False
            if verdict > 0 and nc >= 2:
                return True
            if nc >= p.race_episodes:
                ni = len(self.values[inc])
                if ni < p.incumbent_episodes:  # each full race sharpens the current tree's mean
                    self.evaluate([(inc, min(p.race_episodes, p.incumbent_episodes - ni))])
                # not surely better: no move (taking a coin flip would let noise walk the search away)
                return compare(self.values[c], self.values[inc], p.confidence, self.spread()) > 0
            target = min(2 * nc, p.race_episodes)
            grow_inc = max(0, min(target, p.incumbent_episodes) - len(self.values[inc]))
            self.evaluate([(c, target - nc), (inc, grow_inc)])

    def pick_noisy(self, batch: Sequence[TokenTree]) -> None:
        """Stochastic step: neighbours whose first episodes beat the current mean race it, best first."""
        here = self.value(self.cur) + self.p.tie / 2
        promising = sorted((t for t in batch if t not in self.visited and self.value(t) > here),
                           key=self.value, reverse=True)
        for c in promising[:2]:  # the two most promising: in a noisy region most neighbours look promising once
            if self.race(c):
                self.move_to(c, True)
                return
            self.visited[c] = None
        self.neutral_move(batch)

    # ---------------------------------------------------------- perturbation
    def perturbed(self, home: TokenTree) -> TokenTree:
        """A restart point: a crossover of the best tree with an elite or initial tree, such a tree edited,
        or random edits of the best tree."""
        rng, nodes = self.rng, self.nodes
        elite = [t for t in dict.fromkeys([*self.elite, *self.seeds]) if t != home]
        optima = [t for t in self.optima if t != home]
        r = rng.random()
        if r < 1 / 3 and elite:
            pool = optima if optima and rng.random() < 0.5 else elite
            partner = pool[int(rng.random() * len(pool))]
            pair = crossover(home, partner, nodes, rng, self.values, attempts=20)
            if pair is not None:
                return pair[0]
        start = elite[int(rng.random() * len(elite))] if (r < 1 / 2 and elite) else home
        t = start
        for _ in range(self.p.kick):
            t = random_neighbour(t, nodes, rng)
        return t if t != home else random_neighbour(home, nodes, rng)

    def kick(self) -> None:
        """At a local optimum: restart the local search elsewhere (first from the next best initial trees)."""
        self.kicks += 1
        self.keep_optimum(self.cur)
        ranked = sorted(self.seeds, key=self.value, reverse=True)
        if self.kicks <= self.surveys():
            t = ranked[self.kicks]
        elif self.kicks == self.surveys() + 1 and self.surveys() > 0:
            t = self.best_tree()  # the surveys are done: the deep search starts from the best tree found
        else:
            t = self.perturbed(self.best_tree())
        if t not in self.values:
            self.evaluate([(t, 1)])
        self.cur = t
        self.probe(t)
        self.level = self.value(t)
        self.visited = {t: None}
        self.neutral_steps = 0
        self.new_scan()

    def keep_optimum(self, t: TokenTree) -> None:
        """Remember a local optimum (distinct trees, the best ``elite`` of them by :meth:`key`)."""
        if t in self.values and t not in self.optima:
            self.optima.append(t)
            self.optima = sorted(self.optima, key=self.key, reverse=True)[:self.p.elite]

    def _patience_ok(self, best: TokenTree) -> bool:
        if self.patience_if is None:
            return True
        if best not in self._patience_memo:
            self._patience_memo[best] = bool(self.patience_if(best))
        return self._patience_memo[best]

    # ---------------------------------------------------------- the final race
    def converge(self, why: str) -> None:
        """Stop the search; when stochastic, first the final race among the best contenders."""
        self.stopped = why
        best = self.best_tree()
        if not self.noise_seen and std(self.values[best]) <= self.p.tie:
            self.phase = "done"  # no tree showed noise above the fitness resolution: no final race needed
            return
        pool = dict.fromkeys([*self.elite, self.cur])
        self.contenders = sorted(pool, key=self.key, reverse=True)[:self.p.final_contenders]
        self.final_round = 0
        self.phase = "final"

    def final_step(self) -> None:
        """One round of successive halving: every contender up to the round's episodes, the better part kept."""
        rounds = halving_schedule(len(self.contenders), self.p.final_episodes)
        keep, episodes = rounds[self.final_round] if self.final_round < len(rounds) else rounds[-1]
        field = self.contenders[:max(keep, 1)] if self.final_round else self.contenders
        try:
            self.evaluate([(t, max(0, episodes - len(self.values[t]))) for t in field])
        finally:
            self.contenders = sorted(field, key=self.value, reverse=True)
            self.final_round += 1
        if self.final_round >= len(rounds):
            self.contenders = self.contenders[:1]
            self.phase = "done"
        else:
            self.contenders = self.contenders[:rounds[self.final_round][0]]

    def returned(self) -> TokenTree:
        """The tree the run returns: the final race's winner, else the best tree."""
        if self.contenders:
            return self.contenders[0] if self.phase == "done" else max(self.contenders, key=self.key)
        return self.best_tree()

    # ---------------------------------------------------------- one iteration
    def step(self) -> None:
        self.iteration += 1
        try:
            if self.phase == "final":
                self.final_step()
                return
            batch = self.next_batch()
            if not batch:
                self.kick()
                return
            self.evaluate([(t, 1) for t in batch if t not in self.values])
            if self.noisy:
                self.pick_noisy(batch)
            else:
                self.pick(batch)
        except _Budget:
            self.on_budget()
        if self.phase == "search":
            self.check_progress()

    def check_progress(self) -> None:
        """Target reached, or converged: no better tree for ``patience`` episodes and as many as the best took."""
        best = self.best_tree()
        if self.key(best) > self.best_key + self.p.tie / 2:
            self.best_key, self.best_since = self.key(best), self.episodes
        if self.p.target is not None and self.value(best) >= self.p.target:
            self.converge("target")
        elif (self.episodes - self.best_since >= max(self.p.patience, self.best_since)
              and self._patience_ok(best)):
            self.converge("converged")

    def on_budget(self) -> None:
        if self.phase == "search" and self.noisy:
            self.converge("budget")
            return
        self.stopped = self.stopped or "budget"
        if self.phase == "final":
            self.contenders = [max(self.contenders, key=self.key)]
        self.phase = "done"

    # ---------------------------------------------------------- start, records, state
    def start(self, trees: list[TokenTree], evaluated: Mapping[Sequence[str], float] | None) -> None:
        p = self.p
        self.eval_base = self.rng.getrandbits(64)
        if len(trees) < p.population:
            trees += random_population(p.population - len(trees), p.initial_nodes, self.nodes, self.rng, exclude=trees)
        for t, f in (evaluated or {}).items():
            t = tuple(t)
            self.values[t] = [float(f)]
            self._stats.pop(t, None)
            if self.nodes.is_valid(t):
                self.remember(t)
        try:
            self.evaluate([(t, 1) for t in dict.fromkeys(trees) if t not in self.values])
        except _Budget:
            self.on_budget()
        known = [t for t in trees if t in self.values]
        self.initial_fitness = [self.value(t) if t in self.values else -math.inf for t in trees]
        if not known:
            self.stopped, self.phase = "budget", "done"
            return
        for t in known:
            self.remember(t)
        self.seeds = list(dict.fromkeys(known))
        self.cur = max(known, key=self.value)
        self.level = self.value(self.cur)
        self.visited = {self.cur: None}
        self.new_scan()
        try:
            self.probe(self.cur)
        except _Budget:
            self.on_budget()
        self.level = self.value(self.cur)

    def record(self, t0: float, elapsed_before: float) -> dict:
        best = self.returned()
        finite = [v for v in (self.value(t) for t in self.elite) if not math.isinf(v)]
        rec = {"generation": self.iteration, "episodes": self.episodes, "best_fitness": self.value(best),
               "mean_fitness": math.fsum(finite) / len(finite) if finite else -math.inf,
               "seconds": round(elapsed_before + time.perf_counter() - t0, 6), "best_tree": " ".join(best),
               "best_episodes": len(self.values[best]), "current_fitness": self.value(self.cur) if self.cur else None,
               "best_std": self.stats(best)[1], "phase": self.phase, "scan": [self.scan_group, self.scan_pos]}
        return rec

    def state(self, seconds: float) -> dict:
        order = list(self.values)
        return {"method": "refine", "params": self.p.to_dict(), "iteration": self.iteration,
                "rng": self.rng.getstate(), "eval_base": self.eval_base, "episodes": self.episodes,
                "budget": self.budget, "trees": [" ".join(t) for t in order],
                "values": [self.values[t] for t in order], "born": [self.born.get(t, 0) for t in order],
                "population": [list(t) for t in self.elite], "cur": " ".join(self.cur),
                "level": self.level, "visited": [" ".join(t) for t in self.visited],
                "neutral_steps": self.neutral_steps, "scan_seed": self.scan_seed, "scan_pos": self.scan_pos,
                "scan_group": self.scan_group, "scan_from": self.scan_from,
                "best_key": self.best_key, "best_since": self.best_since, "phase": self.phase,
                "noise_seen": self.noise_seen, "kicks": self.kicks,
                "contenders": [" ".join(t) for t in self.contenders], "seeds": [" ".join(t) for t in self.seeds],
                "optima": [" ".join(t) for t in self.optima],
                "final_round": self.final_round,
                "stopped": self.stopped, "seconds": seconds, "initial_fitness": self.initial_fitness}

    def restore(self, state: Mapping[str, Any]) -> float:
        """Continue from a checkpoint state (checked by :func:`_check_state`); returns the seconds already spent."""
        tree = _tree_of
        self.iteration, self.eval_base, self.episodes = state["iteration"], state["eval_base"], state["episodes"]
        self.rng.setstate(state["rng"])
        self.values = {tree(s): [float(v) for v in vals] for s, vals in zip(state["trees"], state["values"])}
        self._stats = {}
        self.born = {tree(s): b for s, b in zip(state["trees"], state["born"]) if b}
        self.elite = {tuple(t): None for t in state["population"]}
        self.cur, self.level = tree(state["cur"]), float(state["level"])
        self.visited = {tree(s): None for s in state["visited"]}
        self.neutral_steps = state["neutral_steps"]
        self.scan_seed, self.scan_pos = state["scan_seed"], state["scan_pos"]
        self._scan, self.scan_group, self.scan_from = None, state["scan_group"], state["scan_from"]
        self.best_key, self.best_since = float(state["best_key"]), state["best_since"]
        self.noise_seen = state["noise_seen"]
        self.kicks = state["kicks"]
        self.phase, self.final_round, self.stopped = state["phase"], state["final_round"], state["stopped"]
        self.contenders = [tree(s) for s in state["contenders"]]
        self.seeds = [tree(s) for s in state["seeds"]]
        self.optima = [tree(s) for s in state.get("optima", [])]
        self.initial_fitness = [float(v) for v in state["initial_fitness"]]
        missing = [" ".join(t) for t in [*self.elite, *self.visited, *self.contenders, *self.seeds,
                                                     *self.optima]
                   if t not in self.values]
        if (self.cur and self.cur not in self.values) or missing:
            raise ConfigError("cannot resume: the checkpoint names trees it holds no fitness for")
        return float(state["seconds"])

    def result(self, records: list[dict], seconds: float) -> GPResult:
        b = self.returned()
        pop = sorted(self.elite, key=self.key, reverse=True)
        vals = self.values[b]
        return GPResult(b, self.value(b), self.episodes, self.iteration, seconds, pop, [self.value(t) for t in pop],
                        records, self.stopped or "budget", len(self.values), list(self.initial_fitness),
                        method="refine", episodes_to_best=self.born.get(b, 0), best_episodes=len(vals),
                        best_std=std(vals))


def _tree_of(text: str) -> TokenTree:
    return tuple(text.split(" ")) if text else ()


# the checkpoint fields of the refinement search and their kinds (see _state.FIELD_CHECKS)
_STATE_FIELDS = {"method": "text", "iteration": "count", "rng": "rng", "eval_base": "count", "episodes": "count",
                 "budget": "count", "population": "tree list", "cur": "text", "level": "number",
                 "neutral_steps": "count", "scan_seed": "count", "scan_pos": "count", "scan_group": "count",
                 "scan_from": "count",
                 "best_key": "number", "best_since": "count", "kicks": "count", "phase": "text", "final_round": "count",
                 "stopped": "text", "seconds": "seconds", "initial_fitness": "fitness list",
                 "checkpoint_every": "count"}
_TEXT_LISTS = ("trees", "visited", "contenders", "seeds", "optima")


def _check_state(state: Any, where: str, nodes: NodeSet) -> None:
    """A refine checkpoint has every field, of the right type, before anything is restored from it."""
    check_fields(state, _STATE_FIELDS, where)
    if state["method"] != "refine":
        raise ConfigError(f"{where}: not a checkpoint of the refinement search (method {state['method']!r})")
    for name in _TEXT_LISTS:
        value = state.get(name, [] if name == "optima" else None)  # optima: absent from older checkpoints
        if not isinstance(value, list) or not all(isinstance(x, str) for x in value):
            raise ConfigError(f"{where}: field {name!r} must be a list of trees in compact text")
    values, born = state.get("values"), state.get("born")
    if not isinstance(values, list) or not all(isinstance(v, list) and v and FIELD_CHECKS["fitness list"][1](v)
                                               for v in values):
        raise ConfigError(f"{where}: field 'values' must be a list of non-empty lists of numbers")
    if not isinstance(born, list) or not all(FIELD_CHECKS["count"][1](b) for b in born):
        raise ConfigError(f"{where}: field 'born' must be a list of whole numbers >= 0")
    if not len(state["trees"]) == len(values) == len(born):
        raise ConfigError(f"{where}: fields 'trees', 'values' and 'born' differ in length")
    if not isinstance(state.get("noise_seen"), bool) or state["phase"] not in ("search", "final", "done"):
        raise ConfigError(f"{where}: field 'noise_seen' or 'phase' is not one of a refine run")
    named = [_tree_of(x) for x in (state["cur"], *state["visited"], *state["contenders"], *state["seeds"],
                                            *state.get("optima", [])) if x]
    check_trees([list(t) for t in named] + state["population"], nodes.is_valid, lambda x: x in nodes.known, where,
                "a named")


def _check_arguments(initial: Sequence[Sequence[str]] | None, evaluate: Any, params: Any, nodes: Any,
                     run: Any) -> list[TokenTree]:
    if not isinstance(params, RefineParams):
        raise ConfigError(f"params must be a RefineParams, not {type(params).__name__}")
    if not isinstance(run, RunOptions):
        raise ConfigError(f"run must be a RunOptions, not {type(run).__name__}")
    if not callable(evaluate):
        raise ConfigError("evaluate must be callable")
    if not isinstance(nodes, NodeSet):
        raise ConfigError("refine needs the node set (nodes) its edits may use")
    run.check()
    trees = []
    for i, t in enumerate(initial or ()):
        if isinstance(t, str) or not t or not all(isinstance(x, str) for x in t):
            raise ConfigError(f"initial tree {i + 1} is not a non-empty sequence of token strings")
        trees.append(tuple(t))
    bad = [str(i + 1) for i, t in enumerate(trees) if not nodes.is_valid(t)]
    if bad:
        raise ConfigError(f"initial tree(s) {', '.join(bad[:10])} are not valid trees over the node set")
    return list(dict.fromkeys(trees))


def refine(initial: Sequence[Sequence[str]] | None, evaluate: Callable[..., float], *,
           params: RefineParams | None = None, rng: "random.Random | int | None" = None, nodes: NodeSet | None = None,
           map: MapFn | None = None, run: RunOptions | None = None) -> GPResult:
    """Refine ``initial`` trees (token tuples; LLM trees, or none: random trees) into a near-optimal tree.

    ``evaluate(tokens, seed) -> float`` is one episode (higher is better, a
    pure function of its arguments), called through ``map(call, jobs)``;
    episode k of a tree has seed ``tree_seed(base, tree, k)``, so serial and
    parallel maps give the same run.  ``rng`` (a ``random.Random`` or an int
    seed) is the only source of randomness.  ``run`` says how the run is
    kept (folder, checkpoints, resume, episode budget, progress callback,
    fitness already simulated by the caller).  The search stops at the
    episode budget (``params.budget`` or ``run.budget``, the smaller), at
    ``params.target``, or when no better tree was found for
    ``params.patience`` episodes and as many as the best took to find
    (``stopped``: "budget", "target", "converged").
    Returns a :class:`GPResult` with ``method="refine"``; ``best_fitness`` is
    the mean over the ``best_episodes`` episodes of the returned tree.
    """
    params = params if params is not None else RefineParams()
    run = run if run is not None else RunOptions()
    trees = _check_arguments(initial, evaluate, params, nodes, run)
    rng_obj, seed = as_rng(rng, "refine")
    budget = min(params.budget, run.budget) if run.budget is not None else params.budget
    run_settings = {"method": "refine", "params": params.to_dict(), "seed": seed, "budget": budget,
                    "initial": [" ".join(t) for t in trees],
                    **({"settings": dict(run.settings)} if run.settings else {})}
    search = _Search(params, nodes, EvaluationCall(evaluate, run.seeded), map if map is not None else _builtin_map,
                     budget)
    search.rng = rng_obj
    search.patience_if = run.patience_if
    files = RunFiles(run.out, journal=False, force=run.force) if run.out is not None else None
    try:
        return _drive(search, files, run, run_settings, trees, seed)
    finally:
        if files is not None:
            files.close()


def _drive(search: _Search, files: RunFiles | None, run: RunOptions, run_settings: dict, trees: list[TokenTree],
           seed: int | None) -> GPResult:
    t0, before = time.perf_counter(), 0.0
    records: list[dict] = []
    every = run.checkpoint_every
    where = f"checkpoint {files.dir / RunFiles.CHECKPOINT}" if files is not None else "checkpoint"

    def emit() -> None:
        rec = search.record(t0, before)
        records.append(rec)
        if files is not None:
            files.record(rec)
        if run.progress is not None:
            run.progress(rec)

    opened = files.open_run(run_settings, run.resume, lambda st: _check_state(st, where, search.nodes)) \
        if files is not None else None
    resumed = ""
    if opened is None:
        search.start(list(trees), run.evaluated)
        emit()
        if every:
            files.checkpoint(dict(search.state(before + time.perf_counter() - t0), checkpoint_every=every))
    else:
        state, records, _ = opened
        before = search.restore(state)
        every = every or state["checkpoint_every"]  # resumed without a cadence: keep the run's own
        resumed = (f"the run in {files.dir} had finished ({search.stopped}): nothing to resume"
                   if search.phase == "done" else
                   f"resuming {files.dir} at iteration {search.iteration}, {search.episodes} episodes")
        if run.log is not None:
            run.log(resumed)
    while search.phase != "done":
        search.step()
        emit()
        if every and (search.iteration % every == 0 or search.phase == "done"):
            files.checkpoint(dict(search.state(before + time.perf_counter() - t0), checkpoint_every=every))
    result = search.result(records, before + time.perf_counter() - t0)
    result.resumed = resumed
    if files is not None:
        summary = result.summary()
        if seed is not None:
            summary["seed"] = seed
        files.finish(result.population, result.fitness, summary, result.records, run.title or "refine")
        if every:
            files.checkpoint(dict(search.state(result.seconds), checkpoint_every=every), final=True)
    return result


_builtin_map = map
