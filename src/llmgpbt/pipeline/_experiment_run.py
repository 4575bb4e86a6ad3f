"""One run of an experiment arm: GP-BT (random initial trees) or LLM-GP-BT."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from .._errors import ConfigError
from ..gp import GPParams, evolve
from ..llm import Sampling, build_gbnf, load_recording, make_provider
from ..world import make_world
from ._evolve_world import WorldFitness
from ._plan import PlanConfig, plan

__all__ = ["execute_run", "task_for"]


def task_for(world: Any, responses: str | None = None) -> str:
    """The task text: the recording's user message when replaying, else the world's default task."""
    if responses:
        user = load_recording(responses).user
        if user:
            return user
    task = getattr(world, "default_task", None)
    if not task:
        raise ConfigError(f"world {world.name!r} has no default task: give one")
    return task


def execute_run(spec: Any, run_dir: Path) -> dict:
    """Run ``spec`` (an :class:`llmgpbt.experiments.RunSpec`) in ``run_dir``; resumes a killed run there."""
    options = {"scenario": spec.scenario, "profile": spec.profile}
    t0 = time.perf_counter()
    if spec.method == "gp-bt":
        fitness = WorldFitness(spec.world, options)
        params = GPParams(population=spec.population, generations=spec.generations)
        gp_dir = run_dir / "gp"
        res = evolve(None, fitness, params=params, rng=spec.seed, nodes=fitness.nodes, out=str(gp_dir),
                     checkpoint_every=500, resume=(gp_dir / "settings.json").exists(),
                     settings={"world": spec.world, "world_options": options}, title=spec.key())
        curve = [(r["episodes"], r["best_fitness"]) for r in res.records]
        best, final, episodes, filter_episodes = tuple(res.best_tree), res.best_fitness, res.episodes, 0
        completed = fitness.score(best, 0)[1]
        generations, accepted = res.generations, 0
    elif spec.method == "llm-gp-bt":
        responses = spec.responses.format(scenario=spec.scenario, prompt=spec.prompt) if spec.responses else None
        if spec.provider == "replay":
            provider = make_provider("replay", responses=responses)
        else:
            provider = make_provider(spec.provider, model=spec.model,
                                     **({"base_url": spec.base_url} if spec.base_url else {}))
        world = make_world(spec.world, **options)
        sampling = Sampling()
        if spec.provider == "local":  # the small embedded model needs its grammar (docs/local-model.md)
            sampling = Sampling(grammar=build_gbnf(list(world.catalogue.actions), list(world.catalogue.conditions)))
        config = PlanConfig(population=spec.population, generations=spec.generations, patience=None,
                            threshold=spec.threshold, fill=spec.fill, prompt=spec.prompt, seed=spec.seed,
                            checkpoint_every=500, sampling=sampling)
        res = plan(spec.world, options, task_for(world, responses), provider, config, out=run_dir,
                   resume=(run_dir / "gp" / "settings.json").exists(),
                   provider_info={"provider": spec.provider, "model": spec.model, "responses": responses})
        curve, best, final = res.curve, res.best_tree, res.best_fitness
        episodes, filter_episodes, completed = res.episodes, res.filter_episodes, res.completed
        generations, accepted = res.generations, res.accepted
    else:
        raise ConfigError(f"unknown method {spec.method!r}: gp-bt or llm-gp-bt")
    return {
        "curve": [[int(e), float(b)] for e, b in curve],
        "final_best": float(final),
        "best_tree": " ".join(best),
        "completed": bool(completed),
        "episodes": int(episodes),
        "filter_episodes": int(filter_episodes),
        "generations": int(generations),
        "llm_trees_accepted": int(accepted),
        "seconds": time.perf_counter() - t0,
    }
