"""The paper's GP loop (docs/specs.md, "One generation"): world-agnostic, seeded, cached, recorded, resumable."""

from __future__ import annotations

import hashlib
import math
import random
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping, Sequence

from .._errors import ConfigError
from ._operators import NodeSet, TokenTree, crossover, mutate, random_population, select_elite, select_tournament
from ._options import RunOptions, as_rng
from ._params import GPParams
from ._racing import std
from ._records import RunFiles
from ._state import check_fields, check_rng_state, check_trees

__all__ = ["evolve", "GPResult", "tree_seed", "EvaluationCall"]

MapFn = Callable[[Callable[[Any], float], Sequence[Any]], Iterable[float]]


def tree_seed(base: int, tree: Sequence[str], k: int = 0) -> int:
    """The evaluation seed of episode ``k`` of ``tree`` in a run whose seed base is ``base``.

    A pure function of its arguments (no shared random state), so an
    evaluation gives the same result whichever worker runs it and in
    whatever order.
    """
    h = hashlib.blake2b(digest_size=8, key=(base & ((1 << 64) - 1)).to_bytes(8, "little"))
    h.update(k.to_bytes(4, "little"))
    h.update(" ".join(tree).encode())
    return int.from_bytes(h.digest(), "little") >> 1


class EvaluationCall:
    """``call((tokens, seed)) -> float``: the picklable job function handed to ``map``."""

    __slots__ = ("evaluate", "seeded")

    def __init__(self, evaluate: Callable[..., float], seeded: bool = True) -> None:
        self.evaluate = evaluate
        self.seeded = seeded

    def __call__(self, job: tuple[TokenTree, int]) -> float:
        tokens, seed = job
        return float(self.evaluate(tokens, seed) if self.seeded else self.evaluate(tokens))

    def __getstate__(self):
        return (self.evaluate, self.seeded)

    def __setstate__(self, state):
        self.evaluate, self.seeded = state


@dataclass
class GPResult:
    """The outcome of a search (:func:`evolve`, or any other method)."""

    best_tree: TokenTree
    best_fitness: float
    episodes: int
    generations: int
    seconds: float
    population: list[TokenTree]
    fitness: list[float]
    records: list[dict] = field(repr=False)
    stopped: str = "generations"
    distinct_trees: int = 0
    initial_fitness: list[float] = field(default_factory=list, repr=False)
    #: the search method ("paper": the published GP)
    method: str = "paper"
    #: episodes spent when the returned tree was first evaluated
    episodes_to_best: int = 0
    #: episodes behind ``best_fitness`` (a mean over them) and their standard deviation
    best_episodes: int = 1
    best_std: float = 0.0
    #: where a resumed run continued ("resuming ... at generation G, E episodes"); "" for a fresh run
    resumed: str = ""

    def summary(self) -> dict[str, Any]:
        return {"best_tree": " ".join(self.best_tree), "best_fitness": self.best_fitness,
                "episodes": self.episodes, "generations": self.generations, "seconds": self.seconds,
                "stopped": self.stopped, "distinct_trees": self.distinct_trees, "method": self.method,
                "episodes_to_best": self.episodes_to_best, "best_episodes": self.best_episodes,
                "best_std": self.best_std}


_MISSING = object()
_STOPS = ("", "generations", "target", "patience", "budget")
# the checkpoint fields of the paper's GP and their kinds (see _state.FIELD_CHECKS)
_STATE_FIELDS = {"method": "text", "generation": "count", "population": "tree list", "fitness": "fitness list",
                 "rng": "rng", "eval_base": "count", "episodes": "count", "best": "number", "stale": "count",
                 "stopped": "text", "seconds": "seconds", "cache_size": "count", "initial_fitness": "fitness list",
                 "episodes_to_best": "count", "checkpoint_every": "count", "spread": "fitness list"}


class _Evolution:
    """State of one run of the paper's GP; a generation at a time."""

    def __init__(self, params: GPParams, nodes: NodeSet | None, call: EvaluationCall, map_fn: MapFn,
                 run: RunOptions, rng: random.Random) -> None:
        self.p = params
        self.nodes = nodes
        self.call = call
        self.map = map_fn
        self.run = run
        self.rng = rng
        self.files: RunFiles | None = None
        self.checkpoint_every = run.checkpoint_every
        # tree -> fitness; None: simulated before a resume, value recomputed (not counted) when needed
        self.cache: dict[TokenTree, float | None] = {}
        self.episodes = 0
        self.records: list[dict] = []
        self.population: list[TokenTree] = []
        self.fitness: list[float] = []
        self.initial_fitness: list[float] = []
        self.generation = -1
        self.best = -math.inf
        self.stale = 0
        self.stopped = ""
        self.episodes_to_best = 0
        # the standard deviation of a tree's episodes (episodes_per_tree > 1 only)
        self.spread: dict[TokenTree, float] = {}
        self.distinct_saved: int | None = None
        self.resumed = ""
        self.elapsed_before = 0.0
        self.t0 = time.perf_counter()
        self.eval_base = 0
        self.probabilities = (params.p_change, params.p_add, params.p_delete)
        self._patience_memo: dict[TokenTree, bool] = {}

    # ---------------------------------------------------------- evaluation
    def _unevaluated(self, trees: Iterable[TokenTree]) -> tuple[list[TokenTree], list[TokenTree]]:
        """Distinct trees never evaluated, and trees whose value must be recomputed."""
        cache = self.cache
        new: list[TokenTree] = []
        redo: list[TokenTree] = []
        seen: set = set()
        for t in trees:
            value = cache.get(t, _MISSING)
            if (value is _MISSING or value is None) and t not in seen:
                seen.add(t)
                (new if value is _MISSING else redo).append(t)
        return new, redo

    def evaluate(self, trees: Iterable[TokenTree]) -> None:
        """Simulate every tree not yet in the cache (once per distinct tree, K episodes each)."""
        new, redo = self._unevaluated(trees)
        todo = new + redo
        if not todo:
            return
        k = self.p.episodes_per_tree
        base = self.eval_base
        jobs = [(t, tree_seed(base, t, e)) for t in todo for e in range(k)]
        results = list(self.map(self.call, jobs))
        if len(results) != len(jobs):
            raise ConfigError(f"the map returned {len(results)} results for {len(jobs)} evaluations")
        if k == 1:
            fresh = list(zip(todo, map(float, results)))
        else:
            fresh = [(t, math.fsum(results[i * k:(i + 1) * k]) / k) for i, t in enumerate(todo)]
            self.spread.update((t, std(results[i * k:(i + 1) * k])) for i, t in enumerate(todo))
        cache = self.cache
        for t, f in fresh:
            cache[t] = -math.inf if math.isnan(f) else f
        self.episodes += len(new) * k  # recomputed values were counted when first simulated
        if self.files is not None and new:
            # the value need not be stored: it is a pure function of the run's seed and the tree
            self.files.journal((t, None) for t in new)

    # ---------------------------------------------------------- one generation
    def _offspring(self) -> list[TokenTree]:
        p, rng, nodes = self.p, self.rng, self.nodes
        pop, fit = self.population, self.fitness
        n = len(pop)
        popset = set(pop)
        attempts = p.attempts
        # 1. crossover
        x_idx = select_tournament(fit, min(p.n_crossover, n), rng)
        x_off: list[TokenTree] = []
        for _ in range(p.crossover_rounds):
            parents = list(x_idx)
            rng.shuffle(parents)
            for a, b in zip(parents[0::2], parents[1::2]):
                pair = crossover(pop[a], pop[b], nodes, rng, popset, attempts)
                if pair is not None:
                    x_off.extend(pair)
        # 2. mutation
        if p.mutation_parents == "intended":
            chosen = set(x_idx)
            rest = [i for i in range(n) if i not in chosen]
            m_idx = [rest[w] for w in select_tournament([fit[i] for i in rest], min(p.n_mutation, len(rest)), rng)]
        else:  # the published code's slip: the first part of the population list
            m_idx = list(range(min(p.n_mutation, n)))
        reject = popset.union(x_off)
        m_off: list[TokenTree] = []
        probs = self.probabilities
        for i in m_idx:
            parent = pop[i]
            for _ in range(p.mutation_offspring):
                child = mutate(parent, nodes, rng, probs, reject, attempts)
                if child is not None:
                    m_off.append(child)
        return x_off + m_off

    def _over_budget(self, trees: Sequence[TokenTree]) -> bool:
        budget = self.run.budget
        if budget is None:
            return False
        return self.episodes + len(self._unevaluated(trees)[0]) * self.p.episodes_per_tree > budget

    def step(self) -> bool:
        """One generation; False (and ``stopped == "budget"``) when its evaluations would exceed the budget."""
        p, rng = self.p, self.rng
        pop, fit = self.population, self.fitness
        offspring = self._offspring()
        if self._over_budget(offspring):
            self.stopped = "budget"
            return False
        # 3. evaluate
        self.evaluate(offspring)
        cache = self.cache
        # 4. survivors
        cand = pop + offspring
        cfit = fit + [cache[t] for t in offspring]
        n_elite = p.n_elite
        elites = select_elite(cfit, n_elite)
        chosen = set(elites)
        rest = [i for i in range(len(cand)) if i not in chosen]
        winners = select_tournament([cfit[i] for i in rest], len(pop) - n_elite, rng)
        order = elites + [rest[w] for w in winners]
        self.population = [cand[i] for i in order]
        self.fitness = [cfit[i] for i in order]
        self.generation += 1
        return True

    # ---------------------------------------------------------- the run
    def begin(self, trees: list[TokenTree], evaluated: Mapping[Sequence[str], float] | None) -> None:
        """A fresh run: the initial population completed, evaluated and recorded (generation 0)."""
        p = self.p
        self.eval_base = self.rng.getrandbits(64)
        if len(trees) < p.population:
            trees = trees + random_population(p.population - len(trees), p.initial_nodes, self.nodes, self.rng,
                                              exclude=trees)
        self.population = trees
        if evaluated:
            known = [(tuple(t), float(f)) for t, f in evaluated.items()]
            self.cache.update(known)
            if self.files is not None:
                self.files.journal(known)
        if self._over_budget(trees):
            need = len(self._unevaluated(trees)[0]) * p.episodes_per_tree
            raise ConfigError(f"budget {self.run.budget} episodes is less than the {need} the initial "
                              f"population needs")
        self.evaluate(trees)
        self.fitness = [self.cache[t] for t in trees]  # type: ignore[misc]
        self.initial_fitness = list(self.fitness)
        self.generation = 0
        self.record()
        self.stopped = self.should_stop()
        if self.checkpoint_every:
            self.checkpoint()

    def loop(self) -> None:
        every = self.checkpoint_every
        while not self.stopped:
            if not self.step():
                break
            self.record()
            self.stopped = self.should_stop()
            if every and self.generation % every == 0 and not self.stopped:
                self.checkpoint()

    def conclude(self, seed: int | None) -> GPResult:
        """The result; with a folder, the final files and a final checkpoint (the journal then dropped)."""
        result = self.result()
        if self.files is not None:
            summary = result.summary()
            if seed is not None:
                summary["seed"] = seed
            self.files.finish(result.population, result.fitness, summary, result.records, self.run.title)
            if self.checkpoint_every:
                self.files.checkpoint(self.state(), final=True)
        return result

    # ---------------------------------------------------------- bookkeeping
    def seconds(self) -> float:
        return self.elapsed_before + (time.perf_counter() - self.t0)

    def record(self) -> dict:
        fit = self.fitness
        b = max(range(len(fit)), key=fit.__getitem__)
        rec = {"generation": self.generation, "episodes": self.episodes, "best_fitness": fit[b],
               "mean_fitness": math.fsum(fit) / len(fit), "seconds": round(self.seconds(), 6),
               "best_tree": " ".join(self.population[b])}
        self.records.append(rec)
        if fit[b] > self.best:
            self.best = fit[b]
            self.stale = 0
            self.episodes_to_best = self.episodes  # the new best tree was evaluated in this generation
        else:
            self.stale += 1
        if self.files is not None:
            self.files.record(rec)
        if self.run.progress is not None:
            self.run.progress(rec)
        return rec

    def _patience_ok(self) -> bool:
        if self.run.patience_if is None:
            return True
        fit = self.fitness
        best = self.population[max(range(len(fit)), key=fit.__getitem__)]
        if best not in self._patience_memo:
            self._patience_memo[best] = bool(self.run.patience_if(best))
        return self._patience_memo[best]

    def should_stop(self) -> str:
        p = self.p
        if p.target is not None and self.best >= p.target:
            return "target"
        if p.patience is not None and self.stale >= p.patience and self._patience_ok():
            return "patience"
        if self.generation >= p.generations:
            return "generations"
        if self.run.budget is not None and self.episodes >= self.run.budget:
            return "budget"
        return ""

    def distinct(self) -> int:
        return len(self.cache) if self.distinct_saved is None else self.distinct_saved

    def state(self) -> dict:
        return {"method": "paper", "generation": self.generation, "population": self.population,
                "fitness": self.fitness, "rng": self.rng.getstate(), "eval_base": self.eval_base,
                "episodes": self.episodes, "best": self.best, "stale": self.stale, "stopped": self.stopped,
                "seconds": self.seconds(), "cache_size": self.distinct(), "initial_fitness": self.initial_fitness,
                "episodes_to_best": self.episodes_to_best, "checkpoint_every": self.checkpoint_every,
                "spread": [self.spread.get(t, 0.0) for t in self.population]}

    def checkpoint(self) -> None:
        if self.files is not None:
            self.files.checkpoint(self.state())

    def result(self) -> GPResult:
        fit = self.fitness
        b = max(range(len(fit)), key=fit.__getitem__)
        best = self.population[b]
        return GPResult(best, fit[b], self.episodes, self.generation, self.seconds(),
                        list(self.population), list(fit), self.records, self.stopped or "generations",
                        self.distinct(), list(self.initial_fitness), method="paper",
                        episodes_to_best=self.episodes_to_best, best_episodes=self.p.episodes_per_tree,
                        best_std=self.spread.get(best, 0.0), resumed=self.resumed)

    # ---------------------------------------------------------- resuming
    def check_state(self, state: dict) -> None:
        """The checkpoint's own fields: types, lengths, trees valid over the node set (ConfigError otherwise)."""
        where = f"checkpoint {self.files.dir / RunFiles.CHECKPOINT}" if self.files is not None else "checkpoint"
        check_fields(state, _STATE_FIELDS, where)
        n = self.p.population
        for name in ("population", "fitness", "initial_fitness", "spread"):
            if len(state[name]) != n:
                raise ConfigError(f"{where}: field {name!r} holds {len(state[name])} entries, the population is {n}")
        if state["method"] != "paper" or state["stopped"] not in _STOPS:
            raise ConfigError(f"{where}: not a checkpoint of the paper's GP (method {state['method']!r}, "
                              f"stopped {state['stopped']!r})")
        if state["generation"] > self.p.generations or state["eval_base"] >= 1 << 64:
            raise ConfigError(f"{where}: field 'generation' or 'eval_base' is out of range")
        nodes = self.nodes
        state["population"] = check_trees(state["population"], nodes.is_valid,
                                          lambda x: x in nodes.known or x in ("s(", "f(", ")"), where, "population")
        state["rng"] = check_rng_state(state["rng"], where)

    def restore(self, state: Mapping[str, Any], records: list[dict], cache: dict) -> None:
        self.generation = state["generation"]
        self.population = list(state["population"])
        self.fitness = [float(f) for f in state["fitness"]]
        self.initial_fitness = [float(f) for f in state["initial_fitness"]]
        self.rng.setstate(state["rng"])
        self.eval_base = state["eval_base"]
        self.episodes = state["episodes"]
        self.best = float(state["best"])
        self.stale = state["stale"]
        self.stopped = state["stopped"]
        self.episodes_to_best = state["episodes_to_best"]
        if self.p.episodes_per_tree > 1:  # the population's spreads; the others are recomputed with their values
            self.spread = dict(zip(self.population, (float(x) for x in state["spread"])))
        self.elapsed_before = float(state["seconds"])
        self.t0 = time.perf_counter()
        self.records = records
        self.cache = cache
        if self.checkpoint_every == 0:  # resumed without a cadence: keep the run's own
            self.checkpoint_every = state["checkpoint_every"]
        where = self.files.dir if self.files is not None else "the run"
        if self.files is not None and self.files.journal_dropped:
            if not self.stopped:
                raise ConfigError(f"cannot resume {where}: the checkpoint has no fitness journal, yet the run "
                                  f"had not finished")
            self.distinct_saved = state["cache_size"]
        elif len(cache) != state["cache_size"]:
            raise ConfigError(f"cannot resume {where}: the fitness journal holds {len(cache)} trees, "
                              f"the checkpoint expects {state['cache_size']}")
        if len(records) != self.generation + 1:
            raise ConfigError(f"cannot resume {where}: {len(records)} records for generation {self.generation}")
        self.resumed = (f"the run in {where} had finished at generation {self.generation} ({self.stopped}), "
                        f"{self.episodes} episodes: nothing to resume" if self.stopped else
                        f"resuming {where} at generation {self.generation}, {self.episodes} episodes")
        if self.run.log is not None:
            self.run.log(self.resumed)


def _check_call(params: GPParams | None, evaluate: Any, run: Any) -> GPParams:
    params = params if params is not None else GPParams()
    if not isinstance(params, GPParams):
        raise ConfigError(f"params must be a GPParams, not {type(params).__name__}")
    if not callable(evaluate):
        raise ConfigError("evaluate must be callable")
    if not isinstance(run, RunOptions):
        raise ConfigError(f"run must be a RunOptions, not {type(run).__name__}")
    run.check()
    return params


def _initial_trees(initial: Sequence[Sequence[str]] | None, params: GPParams, nodes: NodeSet | None) -> list[TokenTree]:
    trees = [tuple(t) for t in (initial or ())]
    if len(trees) > params.population:
        raise ConfigError(f"{len(trees)} initial trees for a population of {params.population}")
    if len(trees) < params.population and nodes is None:
        raise ConfigError("random initial trees need a node set (nodes)")
    for i, t in enumerate(trees):
        if not t or not all(isinstance(x, str) for x in t):
            raise ConfigError(f"initial tree {i + 1} is not a non-empty sequence of strings")
    if nodes is None:
        raise ConfigError("the GP operators need a node set (nodes)")
    bad = [i + 1 for i, t in enumerate(trees) if not nodes.is_valid(t)]
    if bad:
        raise ConfigError(f"initial tree(s) {', '.join(str(b) for b in bad[:10])} are not valid trees over the node set")
    return trees


def evolve(initial: Sequence[Sequence[str]] | None, evaluate: Callable[..., float], *,
           params: GPParams | None = None, rng: "random.Random | int | None" = None, nodes: NodeSet | None = None,
           map: MapFn | None = None, run: RunOptions = RunOptions()) -> GPResult:
    """Run the paper's GP (docs/specs.md); how it is run (folder, checkpoints, resume, budget...) is ``run``.

    ``initial``: the initial trees (token tuples); ``None`` or fewer than the
    population are completed with distinct random trees of
    ``params.initial_nodes`` nodes over ``nodes``.  ``evaluate(tokens, seed)``
    returns a fitness (higher is better) from one episode seeded with
    ``seed`` (``run.seeded=False``: ``evaluate(tokens)``); it is called
    through ``map(call, jobs)`` (default: the built-in ``map``) and must be a
    pure function of its arguments for the run to be reproducible (a resumed
    run recomputes, uncounted, the values it did not store).  ``rng`` (a
    ``random.Random`` or an int seed) is the only source of randomness.

    ``run.budget``: the run never spends more episodes: a generation whose
    new trees would exceed it is not evaluated and the run stops with
    ``stopped == "budget"``.  See :class:`RunOptions` for the rest.
    """
    params = _check_call(params, evaluate, run)
    rng_obj, seed = as_rng(rng, "evolve")
    trees = _initial_trees(initial, params, nodes)
    evo = _Evolution(params, nodes, EvaluationCall(evaluate, run.seeded), map if map is not None else _builtin_map,
                     run, rng_obj)
    settings = {"params": params.to_dict(), "seed": seed, "initial": [" ".join(t) for t in trees],
                **({"settings": dict(run.settings)} if run.settings else {}),
                **({"budget": run.budget} if run.budget is not None else {})}
    files = None
    if run.out is not None:
        files = evo.files = RunFiles(run.out, journal=bool(run.checkpoint_every) or run.resume, force=run.force)
    try:
        opened = files.open_run(settings, run.resume, evo.check_state) if files is not None else None
        if opened is None:
            evo.begin(trees, run.evaluated)
        else:
            evo.restore(*opened)
        evo.loop()
        return evo.conclude(seed)
    finally:
        if files is not None:
            files.close()


_builtin_map = map
