"""The GP loop of gp.md: world-agnostic, seeded, cached, recorded, resumable."""

from __future__ import annotations

import hashlib
import json
import math
import random
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping, Sequence

from .._errors import ConfigError
from ._operators import NodeSet, Tree, crossover, mutate, random_population, select_elite, select_tournament
from ._params import GPParams
from ._records import RunFiles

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

    def __call__(self, job: tuple[Tree, int]) -> float:
        tokens, seed = job
        return float(self.evaluate(tokens, seed) if self.seeded else self.evaluate(tokens))

    def __getstate__(self):
        return (self.evaluate, self.seeded)

    def __setstate__(self, state):
        self.evaluate, self.seeded = state


@dataclass
class GPResult:
    """The outcome of :func:`evolve`."""

    best_tree: Tree
    best_fitness: float
    episodes: int
    generations: int
    seconds: float
    population: list[Tree]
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

    def summary(self) -> dict[str, Any]:
        return {"best_tree": " ".join(self.best_tree), "best_fitness": self.best_fitness,
                "episodes": self.episodes, "generations": self.generations, "seconds": self.seconds,
                "stopped": self.stopped, "distinct_trees": self.distinct_trees, "method": self.method,
                "episodes_to_best": self.episodes_to_best, "best_episodes": self.best_episodes,
                "best_std": self.best_std}


class _Run:
    """State of one run; a generation at a time."""

    def __init__(self, params: GPParams, nodes: NodeSet | None, call: EvaluationCall, map_fn: MapFn,
                 files: RunFiles | None, checkpoint_every: int, progress: Callable[[dict], None] | None) -> None:
        self.p = params
        self.nodes = nodes
        self.call = call
        self.map = map_fn
        self.files = files
        self.checkpoint_every = checkpoint_every
        self.progress = progress
        self.cache: dict[Tree, float] = {}
        self.episodes = 0
        self.records: list[dict] = []
        self.population: list[Tree] = []
        self.fitness: list[float] = []
        self.initial_fitness: list[float] = []
        self.generation = -1
        self.best = -math.inf
        self.stale = 0
        self.stopped = ""
        self.elapsed_before = 0.0
        self.t0 = time.perf_counter()
        self.rng = random.Random()
        self.eval_base = 0
        self.probabilities = (params.p_change, params.p_add, params.p_delete)
        self.patience_if: Callable[[Tree], bool] | None = None
        self._patience_memo: dict[Tree, bool] = {}

    # ---------------------------------------------------------- evaluation
    def evaluate(self, trees: Iterable[Tree]) -> None:
        """Simulate every tree not yet in the cache (once per distinct tree, K episodes each)."""
        cache = self.cache
        new: list[Tree] = []
        seen: set = set()
        for t in trees:
            if t not in cache and t not in seen:
                seen.add(t)
                new.append(t)
        if not new:
            return
        k = self.p.episodes_per_tree
        base = self.eval_base
        jobs = [(t, tree_seed(base, t, e)) for t in new for e in range(k)]
        results = list(self.map(self.call, jobs))
        if len(results) != len(jobs):
            raise ConfigError(f"the map returned {len(results)} results for {len(jobs)} evaluations")
        if k == 1:
            fresh = list(zip(new, map(float, results)))
        else:
            fresh = [(t, math.fsum(results[i * k:(i + 1) * k]) / k) for i, t in enumerate(new)]
        for t, f in fresh:
            if math.isnan(f):
                f = -math.inf
            cache[t] = f
        self.episodes += len(jobs)
        if self.files is not None:
            self.files.journal(fresh)

    # ---------------------------------------------------------- one generation
    def step(self) -> None:
        p, rng, nodes = self.p, self.rng, self.nodes
        pop, fit = self.population, self.fitness
        n = len(pop)
        popset = set(pop)
        attempts = p.attempts
        # 1. crossover
        x_idx = select_tournament(fit, min(p.n_crossover, n), rng)
        x_off: list[Tree] = []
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
        m_off: list[Tree] = []
        probs = self.probabilities
        for i in m_idx:
            parent = pop[i]
            for _ in range(p.mutation_offspring):
                child = mutate(parent, nodes, rng, probs, reject, attempts)
                if child is not None:
                    m_off.append(child)
        offspring = x_off + m_off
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
        winners = select_tournament([cfit[i] for i in rest], n - n_elite, rng)
        order = elites + [rest[w] for w in winners]
        self.population = [cand[i] for i in order]
        self.fitness = [cfit[i] for i in order]
        self.generation += 1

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
        else:
            self.stale += 1
        if self.files is not None:
            self.files.record(rec)
        if self.progress is not None:
            self.progress(rec)
        return rec

    def _patience_ok(self) -> bool:
        if self.patience_if is None:
            return True
        fit = self.fitness
        best = self.population[max(range(len(fit)), key=fit.__getitem__)]
        if best not in self._patience_memo:
            self._patience_memo[best] = bool(self.patience_if(best))
        return self._patience_memo[best]

    def should_stop(self) -> str:
        p = self.p
        if p.target is not None and self.best >= p.target:
            return "target"
        if p.patience is not None and self.stale >= p.patience and self._patience_ok():
            return "patience"
        if self.generation >= p.generations:
            return "generations"
        return ""

    def state(self) -> dict:
        return {"params": self.p.to_dict(), "generation": self.generation, "population": self.population,
                "fitness": self.fitness, "rng": self.rng.getstate(), "eval_base": self.eval_base,
                "episodes": self.episodes, "best": self.best, "stale": self.stale, "stopped": self.stopped,
                "seconds": self.seconds(), "cache_size": len(self.cache), "initial_fitness": self.initial_fitness,
                "cache": None if (self.files is not None and self.files.journal_enabled) else self.cache}

    def restore(self, state: Mapping[str, Any], records: list[dict], cache: dict) -> None:
        self.generation = state["generation"]
        self.population = list(state["population"])
        self.fitness = list(state["fitness"])
        self.initial_fitness = list(state.get("initial_fitness", []))
        self.rng.setstate(state["rng"])
        self.eval_base = state["eval_base"]
        self.episodes = state["episodes"]
        self.best = state["best"]
        self.stale = state["stale"]
        self.stopped = state["stopped"]
        self.elapsed_before = state["seconds"]
        self.t0 = time.perf_counter()
        self.records = records
        self.cache = cache if state["cache"] is None else dict(state["cache"])
        if len(self.cache) != state["cache_size"]:
            raise ConfigError(f"cannot resume: the fitness journal holds {len(self.cache)} trees, "
                              f"the checkpoint expects {state['cache_size']}")

    def checkpoint(self) -> None:
        if self.files is not None and self.checkpoint_every:
            self.files.checkpoint(self.state())

    def result(self) -> GPResult:
        fit = self.fitness
        b = max(range(len(fit)), key=fit.__getitem__)
        return GPResult(self.population[b], fit[b], self.episodes, self.generation, self.seconds(),
                        list(self.population), list(fit), self.records, self.stopped or "generations",
                        len(self.cache), list(self.initial_fitness))


def _as_rng(rng: "random.Random | int | None") -> tuple[random.Random, int | None]:
    if isinstance(rng, random.Random):
        return rng, None
    if isinstance(rng, int) and not isinstance(rng, bool):
        return random.Random(rng), rng
    raise ConfigError(f"evolve needs rng: a random.Random or an int seed, not {rng!r}")


def evolve(initial: Sequence[Sequence[str]] | None, evaluate: Callable[..., float], *,
           params: GPParams | None = None, rng: "random.Random | int | None" = None, nodes: NodeSet | None = None,
           map: MapFn | None = None, out: "str | None" = None, checkpoint_every: int = 0, resume: bool = False,
           seeded: bool = True, progress: Callable[[dict], None] | None = None,
           settings: Mapping[str, Any] | None = None, title: str = "",
           evaluated: Mapping[Sequence[str], float] | None = None,
           patience_if: Callable[[Tree], bool] | None = None) -> GPResult:
    """Run the GP of gp.md.

    ``initial``: the initial trees (token tuples); ``None`` or fewer than the
    population are completed with distinct random trees of
    ``params.initial_nodes`` nodes over ``nodes``.  ``evaluate(tokens, seed)``
    returns a fitness (higher is better) from one episode seeded with
    ``seed`` (``seeded=False``: ``evaluate(tokens)``); it is called through
    ``map(call, jobs)`` (default: the built-in ``map``) and must be a pure
    function of its arguments for the run to be reproducible.  ``rng`` (a
    ``random.Random`` or an int seed) is the only source of randomness.

    With ``out`` the records are written there as the run goes; with
    ``checkpoint_every=N`` a checkpoint every N generations, and
    ``resume=True`` continues from the last one to exactly the result of an
    uninterrupted run.  ``settings`` (JSON-able) are stored with the run and
    must match on resume.  ``evaluated`` holds fitness values the caller
    already simulated (e.g. the LLM filter's): they fill the cache and are
    not simulated, nor counted as episodes, again.  ``patience_if(best_tree)``
    (deterministic) must also hold for the patience stop, e.g. "the best
    tree completes the task", so a run is not cut short while still stuck.
    """
    params = params if params is not None else GPParams()
    if not isinstance(params, GPParams):
        raise ConfigError(f"params must be a GPParams, not {type(params).__name__}")
    if not callable(evaluate):
        raise ConfigError("evaluate must be callable")
    if isinstance(checkpoint_every, bool) or not isinstance(checkpoint_every, int) or checkpoint_every < 0:
        raise ConfigError(f"checkpoint_every must be a whole number >= 0, not {checkpoint_every!r}")
    if checkpoint_every and out is None:
        raise ConfigError("checkpointing needs an output directory (out)")
    if resume and out is None:
        raise ConfigError("resume needs the output directory of the run (out)")
    rng_obj, seed = _as_rng(rng)
    trees = [tuple(t) for t in (initial or ())]
    if len(trees) > params.population:
        raise ConfigError(f"{len(trees)} initial trees for a population of {params.population}")
    if len(trees) < params.population and nodes is None:
        raise ConfigError("random initial trees need a node set (nodes)")
    for i, t in enumerate(trees):
        if not t or not all(isinstance(x, str) for x in t):
            raise ConfigError(f"initial tree {i + 1} is not a non-empty sequence of strings")
    if nodes is not None:
        bad = [i + 1 for i, t in enumerate(trees) if not nodes.is_valid(t)]
        if bad:
            raise ConfigError(f"initial tree(s) {', '.join(str(b) for b in bad[:10])} are not valid trees over the node set")
    elif trees:
        raise ConfigError("the GP operators need a node set (nodes)")
    run_settings = {"params": params.to_dict(), "seed": seed, "initial": [" ".join(t) for t in trees],
                    **({"settings": dict(settings)} if settings else {})}
    files = RunFiles(out, journal=bool(checkpoint_every)) if out is not None else None
    run = _Run(params, nodes, EvaluationCall(evaluate, seeded), map if map is not None else _builtin_map,
               files, checkpoint_every, progress)
    run.rng = rng_obj
    run.patience_if = patience_if
    try:
        resumed = False
        if resume and files.has_checkpoint():
            saved = files.read_settings()
            run_settings = json.loads(json.dumps(run_settings))
            if saved is not None and saved != run_settings:
                diff = sorted(k for k in set(saved) | set(run_settings) if saved.get(k) != run_settings.get(k))
                raise ConfigError(f"cannot resume {out}: the run was started with other settings ({', '.join(diff)})")
            state = files.load_checkpoint()
            records, cache = files.reopen(state["offsets"])
            run.restore(state, records, cache)
            resumed = True
        if not resumed:
            if files is not None:
                files.start(run_settings)
            run.eval_base = run.rng.getrandbits(64)
            if len(trees) < params.population:
                trees += random_population(params.population - len(trees), params.initial_nodes, nodes, run.rng,
                                           exclude=trees)
            run.population = trees
            if evaluated:
                known = [(tuple(t), float(f)) for t, f in evaluated.items()]
                run.cache.update(known)
                if files is not None:
                    files.journal(known)
            run.evaluate(trees)
            run.fitness = [run.cache[t] for t in trees]
            run.initial_fitness = list(run.fitness)
            run.generation = 0
            run.record()
            run.stopped = run.should_stop()
            if checkpoint_every:
                run.checkpoint()
        while not run.stopped:
            run.step()
            run.record()
            run.stopped = run.should_stop()
            if checkpoint_every and (run.generation % checkpoint_every == 0 or run.stopped):
                run.checkpoint()
        result = run.result()
        if files is not None:
            summary = result.summary()
            if seed is not None:
                summary["seed"] = seed
            files.finish(result.population, result.fitness, summary, result.records, title)
        return result
    finally:
        if files is not None:
            files.close()


_builtin_map = map
