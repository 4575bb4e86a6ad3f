"""LLM-GP-BT end to end: candidates -> validation -> filter -> search seeded with them -> best tree, re-evaluated."""

from __future__ import annotations

import random
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from .._errors import ConfigError
from ..gp import GPResult, NodeSet, RunFiles, RunOptions, make_map, mutate, random_population, tree_seed
from ..llm import FilterResult, Image, RecordingProvider, Sampling, Threshold
from ._candidates import filter_seed_base, propose_trees
from ._evolve_world import WorldFitness
from ._reevaluate import Reevaluation, reevaluate
from ._run_folder import RunFolder
from ._search import METHODS, check_method, method_params, search

__all__ = [
    "FILL_POLICIES",
    "CandidateCounts",
    "PlanConfig",
    "PlanResult",
    "SeedComparison",
    "compare_with_random",
    "fill_population",
    "plan",
]

FILL_POLICIES = ("mutate", "random")


@dataclass(frozen=True)
class PlanConfig:
    """Settings of one LLM-GP-BT run.

    ``method``: the search (``refine``, the default, or ``paper``, the
    published GP; ``generations`` and ``patience`` are the paper method's,
    with an early stop for interactive use); ``budget``: LLM answers at most;
    ``episode_budget``: simulations at most, the filter's included;
    ``reevaluate``: fresh episodes for the returned tree (None: 20, or 100
    where its outcomes vary; 0: none); ``llm_seconds``: a bound on the LLM
    phase (None: the provider's default).
    """

    population: int = 30
    generations: int = 8000
    patience: int | None = 1000
    target: float | None = None
    threshold: str = "none"
    fill: str = "mutate"
    prompt: str = "minimal"
    seed: int = 0
    max_attempts: int = 3
    budget: int | None = None
    sampling: Sampling = field(default_factory=Sampling)
    workers: int = 1
    checkpoint_every: int = 100
    episodes_per_tree: int = 1
    method: str = METHODS[0]
    episode_budget: int | None = None
    reevaluate: int | None = None
    llm_seconds: float | None = None

    def __post_init__(self) -> None:
        if self.fill not in FILL_POLICIES:
            raise ConfigError(f"fill policy must be one of {', '.join(FILL_POLICIES)}, not {self.fill!r}")
        if self.population < 2:
            raise ConfigError(f"population must be at least 2, not {self.population}")
        if self.workers < 1:
            raise ConfigError(f"workers must be at least 1, not {self.workers}")
        check_method(self.method)
        if self.episode_budget is not None and self.episode_budget < self.population:
            raise ConfigError(f"the episode budget ({self.episode_budget}) must cover at least the initial "
                              f"population ({self.population} episodes)")
        if self.reevaluate is not None and self.reevaluate < 0:
            raise ConfigError(f"re-evaluation episodes must be 0 (none) or more, not {self.reevaluate}")
        Threshold.parse(self.threshold)  # fails early on a bad threshold

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["sampling"] = {"temperature": self.sampling.temperature, "top_p": self.sampling.top_p,
                         "max_tokens": self.sampling.max_tokens, "grammar": self.sampling.grammar is not None}
        return d

    def search_params(self) -> Any:
        """The params object of ``method`` from these settings."""
        if self.method == "paper":
            return method_params("paper", population=self.population, generations=self.generations,
                                 patience=self.patience, target=self.target)
        # the episode budget bounds the refinement search itself too (RunOptions.budget only lowers its own)
        return method_params(self.method, population=self.population, target=self.target,
                             budget=self.episode_budget)


@dataclass(frozen=True)
class CandidateCounts:
    """What became of the LLM's answers, the same numbers on stderr, in the summary and in the run folder.

    ``answers`` (follow-ups included) -> ``valid`` trees -> ``accepted`` by
    the filter, of which ``distinct`` different trees (``duplicates`` =
    accepted - distinct); ``filled``: trees added to reach the population.
    """

    answers: int
    valid: int
    accepted: int
    distinct: int
    duplicates: int
    filled: int

    def to_dict(self) -> dict[str, int]:
        return asdict(self)

    def line(self, fill: str) -> str:
        text = (f"{self.answers} answer{'s' * (self.answers != 1)}, {self.valid} valid, {self.accepted} accepted "
                f"({self.distinct} distinct, {self.duplicates} duplicate{'s' * (self.duplicates != 1)})")
        return text + (f"; {self.filled} filled ({fill})" if self.filled else "")


@dataclass(frozen=True)
class SeedComparison:
    """The LLM seeds against the random initial trees the search would otherwise start from (GP-BT's)."""

    llm_best: float
    random_best: float
    episodes: int

    @property
    def better(self) -> bool:
        return self.llm_best > self.random_best

    def to_dict(self) -> dict[str, Any]:
        return {"llm_best": self.llm_best, "random_best": self.random_best, "episodes": self.episodes,
                "better_than_random": self.better}


@dataclass(frozen=True)
class PlanResult:
    """The outcome of :func:`plan`; ``summary()`` is the JSON summary of ``llmgpbt plan``."""

    best_tree: tuple[str, ...]
    best_fitness: float
    completed: bool
    episodes: int
    filter_episodes: int
    seconds: float
    generations: int
    stopped: str
    counts: CandidateCounts
    fill: str
    curve: tuple[tuple[int, float], ...]
    candidates: FilterResult = field(repr=False)
    gp: GPResult = field(repr=False)
    reevaluated: Reevaluation | None = None
    seeds: SeedComparison | None = None
    llm_seconds: float = 0.0
    world_options: Mapping[str, Any] = field(default_factory=dict)
    reference: float | None = None

    @property
    def accepted(self) -> int:
        """Distinct accepted LLM trees in the initial population (``counts.distinct``)."""
        return self.counts.distinct

    @property
    def filled(self) -> int:
        return self.counts.filled

    @property
    def episodes_to_best(self) -> int:
        """Episodes spent (filter included) when the returned tree was first evaluated."""
        return self.filter_episodes + self.gp.episodes_to_best

    @property
    def completed_rate(self) -> float:
        if self.reevaluated is None:
            return 1.0 if self.completed else 0.0
        return self.reevaluated.completed_rate

    def summary(self) -> dict[str, Any]:
        return {
            "best_tree": " ".join(self.best_tree), "best_fitness": self.best_fitness, "completed": self.completed,
            "completed_rate": self.completed_rate, "method": self.gp.method,
            "reevaluated": None if self.reevaluated is None else self.reevaluated.to_dict(),
            "best_known": self.reference, "episodes": self.episodes, "filter_episodes": self.filter_episodes,
            "gp_episodes": self.episodes - self.filter_episodes, "episodes_to_best": self.episodes_to_best,
            "seconds": round(self.seconds, 3), "llm_seconds": round(self.llm_seconds, 3),
            "generations": self.generations, "stopped": self.stopped, "llm": self.counts.to_dict(),
            "llm_trees_accepted": self.counts.distinct, "filled": self.counts.filled, "fill_policy": self.fill,
            "seeds_vs_random": None if self.seeds is None else self.seeds.to_dict(),
        }


def fill_population(accepted: Sequence[tuple[str, ...]], size: int, nodes: NodeSet, rng: random.Random,
                    policy: str = "mutate", initial_nodes: int = 4) -> tuple[list[tuple[str, ...]], list[str]]:
    """Complete ``accepted`` to ``size`` distinct trees; returns (trees, source of each).

    ``mutate``: mutants of the accepted trees, taken in turn (random trees
    if none was accepted or no new mutant can be found); ``random``: random
    trees of ``initial_nodes`` nodes, as GP-BT's initial population.
    """
    trees = list(dict.fromkeys(tuple(t) for t in accepted))[:size]
    sources = ["llm"] * len(trees)
    if policy == "mutate" and trees:
        taken = set(trees)
        parents = list(trees)
        misses = 0
        i = 0
        while len(trees) < size and misses < 20 * size:
            child = mutate(parents[i % len(parents)], nodes, rng, reject=taken)
            i += 1
            if child is None:
                misses += 1
                continue
            taken.add(child)
            trees.append(child)
            sources.append("mutation")
    if len(trees) < size:
        extra = random_population(size - len(trees), initial_nodes, nodes, rng, exclude=trees)
        trees += extra
        sources += ["random"] * len(extra)
    return trees, sources


def compare_with_random(llm_fitness: Sequence[float], fitness: WorldFitness, seed: int, count: int,
                        initial_nodes: int = 4) -> SeedComparison | None:
    """The best accepted LLM tree against the best of ``count`` random trees of ``initial_nodes`` nodes.

    The random trees are the initial population GP-BT would start from,
    drawn and simulated (one episode each, counted) on streams of their own,
    so the run itself is unchanged.  None when no LLM tree was accepted or
    the world cannot give that many random trees.
    """
    if not llm_fitness:
        return None
    rng = random.Random(f"seeds-vs-random:{seed}")
    try:
        trees = random_population(count, initial_nodes, fitness.nodes, rng)
    except ConfigError:
        return None
    base = filter_seed_base(seed) ^ 0x5EED
    best = max(fitness(t, tree_seed(base, t)) for t in trees)
    return SeedComparison(max(llm_fitness), best, len(trees))


def _settings(world_name: str, world_options: Mapping[str, Any], task: str, config: PlanConfig,
              provider: Any, provider_info: Mapping[str, Any] | None, image: Image | None) -> dict[str, Any]:
    return {"task": task, "world": world_name, "world_options": dict(world_options), "config": config.to_dict(),
            "provider": dict(provider_info or {"provider": getattr(provider, "name", "?")}),
            "image": None if image is None else {"mime": image.mime, "bytes": len(image.data), "sha256": image.sha256}}


def _candidates(world: Any, task: str, provider: Any, config: PlanConfig, image: Image | None, robot: str | None,
                log: Callable[[str], None], on_answer: Any) -> FilterResult:
    limit = f", at most {config.llm_seconds:g} s" if config.llm_seconds else ""
    log(f"asking for {config.population} candidate trees ({config.prompt} prompt{limit})")
    cands = propose_trees(world, task, provider, config.population, prompt=config.prompt, image=image, robot=robot,
                          threshold=config.threshold, seed=config.seed, sampling=config.sampling,
                          max_attempts=config.max_attempts, budget=config.budget,
                          episodes=config.episodes_per_tree, seconds=config.llm_seconds, on_answer=on_answer)
    if cands.timed_out:
        log(f"the LLM time limit ({config.llm_seconds:g} s) ended the LLM phase; the population is filled")
    return cands


def _initial(cands: FilterResult, config: PlanConfig, nodes: NodeSet, rng: random.Random,
             log: Callable[[str], None]) -> tuple[list, list[str], CandidateCounts]:
    stats = cands.to_stats()
    accepted = [t.tokens for t in cands.accepted]
    initial, sources = fill_population(accepted, config.population, nodes, rng, config.fill)
    distinct = sources.count("llm")
    counts = CandidateCounts(int(stats["answers"]), int(stats["valid"]), len(accepted), distinct,
                             len(accepted) - distinct, len(initial) - distinct)
    log(counts.line(config.fill) + f"; {stats['episodes']} filter episodes"
        + ("; random fill: no tree was accepted" if config.fill == "mutate" and not accepted else ""))
    return initial, sources, counts


def _run_options(config: PlanConfig, folder: RunFolder | None, fitness: WorldFitness, known: Mapping,
                 filter_episodes: int, force: bool, progress: Any, log: Callable[[str], None],
                 settings: Mapping[str, Any]) -> RunOptions:
    budget = None if config.episode_budget is None else max(1, config.episode_budget - filter_episodes)
    gp_dir = None if folder is None else str(folder.gp_dir)
    # a resumed plan continues its search from the last checkpoint, or starts the search afresh when it was
    # killed before the first one (the LLM phase is replayed from the answer cache either way)
    resume = folder is not None and folder.resume and (folder.gp_dir / RunFiles.CHECKPOINT).is_file()
    return RunOptions(out=gp_dir, checkpoint_every=config.checkpoint_every if gp_dir else 0, resume=resume,
                      force=(force or (folder is not None and folder.resume)) and not resume, progress=progress,
                      evaluated=known, budget=budget, settings=settings, log=log,
                      # an interactive run stops early only once its best tree does the task
                      patience_if=fitness.completes)


def plan(world_name: str, world_options: Mapping[str, Any], task: str, provider: Any, config: PlanConfig = PlanConfig(),
         *, image: Image | None = None, robot: str | None = None, out: "str | Path | None" = None,
         resume: bool = False, force: bool = False, provider_info: Mapping[str, Any] | None = None,
         log: Callable[[str], None] = lambda m: None, progress: Callable[[dict], None] | None = None,
         on_answer: Callable[[Any], None] | None = None) -> PlanResult:
    """Run LLM-GP-BT for ``task`` in a world; with ``out``, write (and lock) the run folder as it goes.

    ``resume`` continues the killed run in ``out`` (its settings must
    match); ``force`` overwrites a run there (without it, a folder holding
    a run is refused).  ``log(message)`` gets the phases' news,
    ``on_answer(event)`` each LLM answer, ``progress(record)`` each step of
    the search.
    """
    t0 = time.perf_counter()
    fitness = WorldFitness(world_name, world_options, episodes=config.episodes_per_tree)
    params = config.search_params()  # errors now, before any LLM call
    folder = RunFolder(out, resume=resume, force=force) if out is not None else None
    if folder is not None:
        folder.open(_settings(world_name, world_options, task, config, provider, provider_info, image))
        provider = RecordingProvider(provider, folder.transcript,
                                     {"world": world_name, "scenario": dict(fitness.world.options).get("scenario"),
                                      "prompt_variant": config.prompt, "task": task})
    try:
        cands = _candidates(fitness.world, task, provider, config, image, robot, log, on_answer)
        llm_seconds = time.perf_counter() - t0
        rng = random.Random(config.seed)
        initial, sources, counts = _initial(cands, config, fitness.nodes, rng, log)
        filter_episodes = int(cands.to_stats()["episodes"])
        # the filter already simulated these trees: the search must not simulate (nor count) them again
        in_population = set(initial)
        known = {t.tokens: t.fitness for t in (*cands.accepted, *cands.rejected) if t.tokens in in_population}
        if folder is not None:
            folder.write_candidates(cands.to_stats(), counts.to_dict(), cands.accepted, cands.rejected)
        run = _run_options(config, folder, fitness, known, filter_episodes, force, progress, log,
                           {"world": world_name, "world_options": dict(world_options)})
        result = _search(config, initial, fitness, params, rng.getrandbits(64), run)
        res = _result(result, fitness, config, cands, counts, filter_episodes, llm_seconds, t0, world_options)
        if folder is not None:
            _write_outputs(folder, res, initial, sources, fitness)
        return res
    finally:
        if folder is not None:
            folder.close()


def _search(config: PlanConfig, initial: Sequence[tuple[str, ...]], fitness: WorldFitness, params: Any, seed: int,
            run: RunOptions) -> GPResult:
    pool = make_map(config.workers)
    try:
        return search(config.method, initial, fitness, nodes=fitness.nodes, rng=seed, params=params, map=pool,
                      run=run)
    finally:
        close = getattr(pool, "close", None)
        if close is not None:
            close()


def _result(result: GPResult, fitness: WorldFitness, config: PlanConfig, cands: FilterResult,
            counts: CandidateCounts, filter_episodes: int, llm_seconds: float, t0: float,
            world_options: Mapping[str, Any]) -> PlanResult:
    best = tuple(result.best_tree)
    reev = None
    if config.reevaluate != 0:
        reev = reevaluate(fitness.world, best, seed=config.seed, episodes=config.reevaluate, weights=fitness.weights)
    done = fitness.score(best, 0)[1] if reev is None else reev.completed_rate == 1.0
    llm_fit = list({t.tokens: t.fitness for t in cands.accepted}.values())  # one per distinct tree
    seeds = compare_with_random(llm_fit, fitness, config.seed, len(llm_fit))
    curve = tuple((filter_episodes + r["episodes"], r["best_fitness"]) for r in result.records)
    return PlanResult(best, result.best_fitness, done, filter_episodes + result.episodes, filter_episodes,
                      time.perf_counter() - t0, result.generations, result.stopped, counts, config.fill, curve,
                      cands, result, reev, seeds, llm_seconds, dict(world_options),
                      fitness.world.reference().best_fitness)


def _write_outputs(folder: RunFolder, res: PlanResult, initial, sources, fitness: WorldFitness) -> None:
    folder.write_initial(initial, sources, res.gp.initial_fitness)
    folder.write_curve(res.curve, marker=res.filter_episodes or None,
                       title=f"LLM-GP-BT ({res.gp.method}): best {res.best_fitness:.3f} after {res.episodes} episodes")
    folder.write_best(res.best_tree, fitness.world.catalogue)
    folder.write_summary(res.summary())
