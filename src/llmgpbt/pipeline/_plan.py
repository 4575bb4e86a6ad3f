"""LLM-GP-BT end to end: candidates -> validation -> filter -> GP seeded with them -> best tree."""

from __future__ import annotations

import csv
import json
import random
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from .._errors import ConfigError
from ..bt import from_tokens, to_compact, to_functional
from ..gp import GPParams, GPResult, NodeSet, evolve, make_map, mutate, random_population
from ..llm import FilterResult, Image, RecordingProvider, Sampling, Threshold
from ._candidates import propose_trees
from ._evolve_world import WorldFitness

__all__ = ["PlanConfig", "PlanResult", "plan", "fill_population", "FILL_POLICIES"]

FILL_POLICIES = ("mutate", "random")


@dataclass(frozen=True)
class PlanConfig:
    """Settings of one LLM-GP-BT run (defaults: the paper's, with an early stop for interactive use)."""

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

    def __post_init__(self) -> None:
        if self.fill not in FILL_POLICIES:
            raise ConfigError(f"fill policy must be one of {', '.join(FILL_POLICIES)}, not {self.fill!r}")
        if self.population < 2:
            raise ConfigError(f"population must be at least 2, not {self.population}")
        if self.workers < 1:
            raise ConfigError(f"workers must be at least 1, not {self.workers}")
        Threshold.parse(self.threshold)  # fails early on a bad threshold

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["sampling"] = {"temperature": self.sampling.temperature, "top_p": self.sampling.top_p,
                         "max_tokens": self.sampling.max_tokens, "grammar": self.sampling.grammar is not None}
        return d


@dataclass
class PlanResult:
    best_tree: tuple[str, ...]
    best_fitness: float
    completed: bool
    episodes: int
    filter_episodes: int
    seconds: float
    generations: int
    stopped: str
    accepted: int
    filled: int
    fill: str
    curve: list[tuple[int, float]]
    candidates: FilterResult = field(repr=False)
    gp: GPResult = field(repr=False)

    def summary(self) -> dict[str, Any]:
        return {
            "best_tree": " ".join(self.best_tree), "best_fitness": self.best_fitness, "completed": self.completed,
            "episodes": self.episodes, "filter_episodes": self.filter_episodes,
            "gp_episodes": self.episodes - self.filter_episodes, "seconds": round(self.seconds, 3),
            "generations": self.generations, "stopped": self.stopped, "llm_trees_accepted": self.accepted,
            "filled": self.filled, "fill_policy": self.fill,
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


def _write_json(path: Path, data: Any) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=1, default=str))
    tmp.replace(path)


def plan(world_name: str, world_options: Mapping[str, Any], task: str, provider: Any, config: PlanConfig = PlanConfig(),
         *, image: Image | None = None, robot: str | None = None, out: "str | Path | None" = None,
         resume: bool = False, provider_info: Mapping[str, Any] | None = None,
         log: Callable[[str], None] = lambda m: None, progress: Callable[[dict], None] | None = None) -> PlanResult:
    """Run LLM-GP-BT for ``task`` in a world; with ``out``, write the run folder as it goes."""
    t0 = time.perf_counter()
    fitness = WorldFitness(world_name, world_options, episodes=config.episodes_per_tree)
    world = fitness.world
    nodes = fitness.nodes
    params = GPParams(population=config.population, generations=config.generations, patience=config.patience,
                      target=config.target)
    folder = Path(out) if out is not None else None
    if folder is not None:
        folder.mkdir(parents=True, exist_ok=True)
        _write_json(folder / "settings.json", {
            "task": task, "world": world_name, "world_options": dict(world_options), "config": config.to_dict(),
            "provider": dict(provider_info or {"provider": getattr(provider, "name", "?")}),
            "image": None if image is None else {"mime": image.mime, "bytes": len(image.data), "sha256": image.sha256},
        })
        provider = RecordingProvider(provider, folder / "transcript.json",
                                     {"world": world_name, "scenario": dict(world.options).get("scenario"),
                                      "prompt_variant": config.prompt, "task": task})

    # 1-3: LLM candidates, validation with regeneration, fitness filter
    log(f"asking for {config.population} candidate trees ({config.prompt} prompt)")
    cands = propose_trees(world, task, provider, config.population, prompt=config.prompt, image=image, robot=robot,
                          threshold=config.threshold, seed=config.seed, sampling=config.sampling,
                          max_attempts=config.max_attempts, budget=config.budget,
                          episodes=config.episodes_per_tree)
    stats = cands.to_stats()
    accepted = [t.tokens for t in cands.accepted]
    filter_episodes = stats["episodes"]
    log(f"{len(accepted)} of {config.population} trees accepted ({stats['answers']} answers, "
        f"{filter_episodes} filter episodes)")

    # 4: the initial population, filled by the stated policy
    rng = random.Random(config.seed)
    initial, sources = fill_population(accepted, config.population, nodes, rng, config.fill, params.initial_nodes)
    filled = len(initial) - sources.count("llm")  # accepted answers may repeat a tree
    if filled:
        log(f"filled the population with {filled} tree(s) ({config.fill} policy"
            + (", random: no tree was accepted" if config.fill == "mutate" and not accepted else "") + ")")
    # the filter already simulated these trees: the GP must not simulate (nor count) them again
    in_population = set(initial)
    known = {t.tokens: t.fitness for t in (*cands.accepted, *cands.rejected) if t.tokens in in_population}
    if folder is not None:
        _write_json(folder / "candidates.json", {"stats": stats, "accepted": [t.to_dict() for t in cands.accepted],
                                                 "rejected": [t.to_dict() for t in cands.rejected]})

    # 5: GP seeded with them
    gp_dir = None if folder is None else str(folder / "gp")
    result = evolve(initial, fitness, params=params, rng=rng.getrandbits(64), nodes=nodes,
                    map=make_map(config.workers), out=gp_dir, checkpoint_every=config.checkpoint_every if gp_dir else 0,
                    resume=resume, progress=progress, settings={"world": world_name, "world_options": dict(world_options)},
                    title=f"LLM-GP-BT {world_name} seed {config.seed}",
                    evaluated=known,
                    # an interactive run stops early only once its best tree does the task
                    patience_if=lambda tree: fitness.score(tree, 0)[1])
    best = tuple(result.best_tree)
    done = fitness.score(best, 0)[1]
    curve = [(filter_episodes + r["episodes"], r["best_fitness"]) for r in result.records]
    res = PlanResult(best, result.best_fitness, done, filter_episodes + result.episodes, filter_episodes,
                     time.perf_counter() - t0, result.generations, result.stopped, sources.count("llm"), filled,
                     config.fill, curve, cands, result)
    if folder is not None:
        _write_outputs(folder, res, initial, sources, fitness)
    return res


def _write_outputs(folder: Path, res: PlanResult, initial, sources, fitness: WorldFitness) -> None:
    with open(folder / "initial_population.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["tree", "source", "fitness"])
        for t, s, f in zip(initial, sources, res.gp.initial_fitness):
            w.writerow([" ".join(t), s, f])
    with open(folder / "curve.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["generation", "episodes", "best_fitness"])
        for g, (e, b) in enumerate(res.curve):
            w.writerow([g, e, b])
    _plot_curve(folder / "curve.png", res)
    node = from_tokens(res.best_tree)
    (folder / "best.txt").write_text(to_compact(node) + "\n")
    (folder / "best_functional.txt").write_text(to_functional(node) + "\n")
    try:
        from ..export import render_tree_png, render_tree_svg, to_btcpp_xml

        (folder / "best.png").write_bytes(render_tree_png(node))
        (folder / "best.svg").write_text(render_tree_svg(node))
        (folder / "best.xml").write_text(to_btcpp_xml(node, fitness.world.catalogue))
    except ImportError:  # pragma: no cover - export is part of the package
        pass
    _write_json(folder / "summary.json", res.summary())


def _plot_curve(path: Path, res: PlanResult) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 3.8), dpi=110)
    xs = [e for e, _ in res.curve]
    ys = [b for _, b in res.curve]
    ax.step(xs, ys, where="post", label="best fitness")
    if res.filter_episodes:
        ax.axvline(res.filter_episodes, color="grey", linestyle=":", linewidth=1, label="end of LLM filter")
    ax.set_xlabel("episodes (filter included)")
    ax.set_ylabel("best fitness")
    ax.set_title(f"LLM-GP-BT: best {res.best_fitness:.3f} after {res.episodes} episodes")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
