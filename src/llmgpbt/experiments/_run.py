"""One run of an experiment arm: random or LLM initial trees, searched by the paper's GP or by refine."""

from __future__ import annotations

import shutil
import time
from pathlib import Path
from typing import Any

from .._errors import ConfigError
from ..gp import RunFiles, RunOptions
from ..llm import Sampling, build_gbnf, load_recording, make_provider
from ..pipeline import PlanConfig, WorldFitness, method_params, plan, search
from ..world import make_world
from ._suite import RunSpec

__all__ = ["check_spec", "execute_run", "task_for"]

#: checkpoint interval of experiment runs (generations): a killed suite loses at most this much of a run
CHECKPOINT_EVERY = 500


def task_for(world: Any, responses: str | None = None) -> str:
    """The task text: the recording's user message when replaying, else the world's default task."""
    if responses:
        user = load_recording(responses).user
        if user:
            return user
    task = world.default_task
    if not task:
        raise ConfigError(f"world {world.name!r} has no default task: give one")
    return task


def execute_run(spec: RunSpec, run_dir: Path) -> dict:
    """Run ``spec`` in ``run_dir`` (resumes a killed run there); returns the run's result (JSON-able)."""
    t0 = time.perf_counter()
    if spec.method == "gp-bt":
        out = _random_start(spec, run_dir)
    elif spec.method == "llm-gp-bt":
        out = _llm_start(spec, run_dir)
    else:  # pragma: no cover - RunSpec refuses other methods
        raise ConfigError(f"unknown method {spec.method!r}: gp-bt or llm-gp-bt")
    out["seconds"] = time.perf_counter() - t0
    return out


def _options(spec: RunSpec) -> dict:
    return {"scenario": spec.scenario, "profile": spec.profile}


def _result(curve, best, final, completed, episodes, filter_episodes, generations, accepted, gp) -> dict:
    return {
        "curve": [[int(e), float(b)] for e, b in curve],
        "final_best": float(final),
        "best_tree": " ".join(best),
        "completed": bool(completed),
        "episodes": int(episodes),
        "filter_episodes": int(filter_episodes),
        "generations": int(generations),
        "llm_trees_accepted": int(accepted),
        "search": gp.method,
        "stopped": gp.stopped,
        "episodes_to_best": int(filter_episodes + gp.episodes_to_best),
        "best_episodes": int(gp.best_episodes),
        "best_std": float(gp.best_std),
    }


def _resume_or_force(gp_dir: Path) -> tuple[bool, bool]:
    """(resume, force) for a run folder: a killed run with a checkpoint resumes; anything less starts afresh.

    The runner never calls a finished run again, so what is in the folder
    is the unfinished state of this very spec.
    """
    resume = (gp_dir / RunFiles.CHECKPOINT).is_file()
    if not resume and gp_dir.is_dir():
        shutil.rmtree(gp_dir)  # an unfinished run without a checkpoint: nothing in it to keep
    return resume, not resume


def _random_start(spec: RunSpec, run_dir: Path) -> dict:
    options = _options(spec)
    fitness = WorldFitness(spec.world, options)
    gp_dir = run_dir / "gp"
    resume, force = _resume_or_force(gp_dir)
    params = _search_params(spec)
    # as ``llmgpbt evolve`` runs them: the refinement search converges only on a tree that does the task,
    # the paper's GP keeps its published stopping rule
    run = RunOptions(out=str(gp_dir), checkpoint_every=CHECKPOINT_EVERY, resume=resume, force=force,
                     budget=spec.budget, settings={"world": spec.world, "world_options": options},
                     patience_if=None if spec.search == "paper" else fitness.completes)
    res = search(spec.search, None, fitness, nodes=fitness.nodes, rng=spec.seed, params=params, run=run)
    curve = [(r["episodes"], r["best_fitness"]) for r in res.records]
    best = tuple(res.best_tree)
    return _result(curve, best, res.best_fitness, fitness.score(best, 0)[1], res.episodes, 0, res.generations, 0, res)


def _provider(spec: RunSpec, responses: str | None):
    if spec.provider == "replay":
        return make_provider("replay", responses=responses)
    return make_provider(spec.provider, model=spec.model, **({"base_url": spec.base_url} if spec.base_url else {}))


def _plan_config(spec: RunSpec, sampling: Sampling = Sampling()) -> PlanConfig:
    # the experiments re-evaluate the returned trees themselves (reports): none here
    return PlanConfig(population=spec.population, generations=spec.generations, patience=None,
                      threshold=spec.threshold, fill=spec.fill, prompt=spec.prompt, seed=spec.seed,
                      checkpoint_every=CHECKPOINT_EVERY, sampling=sampling, method=spec.search,
                      episode_budget=spec.budget, reevaluate=0)


def _search_params(spec: RunSpec) -> Any:
    # the same settings as plan's: the population for either search, the generations for the paper's
    paper = {"generations": spec.generations} if spec.search == "paper" else {}
    return method_params(spec.search, population=spec.population, **paper)


def check_spec(spec: RunSpec) -> None:
    """Build ``spec``'s settings as its run will (no simulation): a bad setting fails before any run starts."""
    if spec.method == "llm-gp-bt":
        _plan_config(spec).search_params()
    else:
        _search_params(spec)
        RunOptions(budget=spec.budget)


def _llm_start(spec: RunSpec, run_dir: Path) -> dict:
    options = _options(spec)
    responses = spec.responses.format(scenario=spec.scenario, prompt=spec.prompt) if spec.responses else None
    world = make_world(spec.world, **options)
    sampling = Sampling()
    if spec.provider == "local":  # the small embedded model needs its grammar (docs/local-model.md)
        sampling = Sampling(grammar=build_gbnf(list(world.catalogue.actions), list(world.catalogue.conditions)))
    resume, force = _resume_or_force(run_dir / "gp")
    res = plan(spec.world, options, task_for(world, responses), _provider(spec, responses), _plan_config(spec, sampling),
               out=run_dir, resume=resume, force=force,
               provider_info={"provider": spec.provider, "model": spec.model, "responses": responses})
    return _result(res.curve, res.best_tree, res.best_fitness, res.completed, res.episodes, res.filter_episodes,
                   res.generations, res.accepted, res.gp)
