"""``llmgpbt plan TASK``: the main job, LLM candidates refined by a search into the best tree."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from .._errors import ConfigError
from ._common import (
    Progress,
    add_world_options,
    check_out_path,
    finite_float,
    generations_int,
    nonneg_int,
    population_int,
    print_json,
    workers_int,
    world_options,
)
from ._generate import _load_image, add_llm_arguments, answer_progress, llm_provider, llm_seconds, provider_name
from ._summary import add_search_options, outcome_lines, print_lines, search_option_errors

#: plan's episode budget for --method refine unless --budget is given: from good LLM seeds the search converges
#: after a few thousand episodes; seeds no better than random (the embedded model's, or none in time) need
#: this many to complete office scenario 1 in most runs (docs/performance.md, "The main job")
PLAN_REFINE_BUDGET = 150_000


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "plan", help="the main job: LLM candidate trees -> validation -> fitness filter -> search -> best tree",
        conflict_handler="resolve",  # --budget is the episode budget here, --answer-budget the LLM's
        description="Turn a task in plain language into a behaviour tree: an LLM proposes trees, invalid ones are "
                    "sent back with their problems, valid ones are evaluated and filtered, and the accepted trees "
                    "seed a search (the refinement search, or the paper's GP) that refines them.  Writes a run "
                    "folder (--out).")
    p.add_argument("task", metavar="TASK", nargs="?", default=None,
                   help="the task in plain language (omit it to use the world's own task)")
    add_world_options(p)
    f = add_llm_arguments(p)
    f.add_argument("--fill", default="mutate", choices=("mutate", "random"),
                   help="fill the population when fewer trees pass the filter: mutations of accepted trees "
                        "(default) or random trees")
    g = p.add_argument_group("search")
    add_search_options(g, budget_help=f", the LLM filter's included; default {PLAN_REFINE_BUDGET} with --method "
                                      "refine, none with paper")
    g.add_argument("--population", type=population_int, default=30,
                   help="population size = LLM trees asked for (default 30)")
    g.add_argument("--generations", type=generations_int, default=None,
                   help="--method paper: generations at most (default 8000)")
    g.add_argument("--patience", type=nonneg_int, default=None,
                   help="--method paper: early stop after this many generations without improvement once the "
                        "best tree completes the task (default 1000; 0 turns it off)")
    g.add_argument("--target", type=finite_float, default=None, help="stop as soon as the best fitness reaches this")
    g.add_argument("--workers", type=workers_int, default=1, help="processes evaluating trees (default 1)")
    r = p.add_argument_group("run")
    r.add_argument("--out", default=None, metavar="DIR", help="run folder (default runs/plan-<date>-<time>)")
    r.add_argument("--resume", action="store_true", help="continue the killed run in --out")
    r.add_argument("--force", action="store_true", help="overwrite the run already in --out")
    r.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    r.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return p


def _config(args: argparse.Namespace, grammar: Any, seconds: float | None) -> Any:
    from ..llm import Sampling
    from ..pipeline import PlanConfig

    paper = {"generations": args.generations or 8000,
             "patience": 1000 if args.patience is None else (args.patience or None)}
    return PlanConfig(population=args.population, target=args.target, **paper,
                      threshold=args.threshold if args.threshold is not None else "none", fill=args.fill,
                      prompt=args.prompt, seed=args.seed, max_attempts=args.max_attempts, budget=args.budget,
                      sampling=Sampling(args.temperature, args.top_p, args.max_tokens, grammar),
                      workers=args.workers, method=args.method, episode_budget=_budget(args),
                      reevaluate=args.reevaluate, llm_seconds=seconds)


def _budget(args: argparse.Namespace) -> int | None:
    if args.episode_budget is not None or args.method == "paper":
        return args.episode_budget
    return PLAN_REFINE_BUDGET


def run(args: argparse.Namespace) -> int:
    from ..pipeline import plan, task_text
    from ..world import make_world

    started = time.perf_counter()
    search_option_errors(args.method, {"--generations": args.generations, "--patience": args.patience})
    if args.resume and not args.out:
        raise ConfigError("--resume needs --out DIR (the folder of the run to continue)")
    if args.resume and args.force:
        raise ConfigError("--resume continues the run in --out, --force overwrites it: give one of them")
    out = check_out_path(args.out or time.strftime("runs/plan-%Y%m%d-%H%M%S"), "folder")
    options = world_options(args)
    world = make_world(args.world, **options)
    task = task_text(args.task, world)
    name = provider_name(args)
    image, image_note = _load_image(args, world)
    provider, _cache, grammar = llm_provider(args, name, world, image)
    config = _config(args, grammar, llm_seconds(args, provider))
    info = {"provider": name, "model": args.model or getattr(provider, "model", None), "base_url": args.base_url,
            "responses": args.responses, "image": image_note, "grammar": grammar is not None}

    def log(msg: str) -> None:
        if not args.quiet:
            print(f"llmgpbt plan: {msg}", file=sys.stderr)

    progress = _progress(args, config)
    try:
        res = plan(args.world, options, task, provider, config, image=image, robot=args.robot, out=out,
                   resume=args.resume, force=args.force, provider_info=info, log=log, progress=progress,
                   on_answer=answer_progress("llmgpbt plan", quiet=args.quiet))
    finally:
        progress.close()
    if res.stopped == "patience":
        log(f"stopped early: the best tree completes the task and has not improved for {config.patience} "
            f"generations (--patience 0 runs all {config.generations})")
    total = time.perf_counter() - started  # from the command's start: the model's loading included
    if args.json:
        print_json(dict(res.summary(), out=str(out), total_seconds=round(total, 3)))
    else:
        _print(res, args.world, options, out, total)
    return 0


def _progress(args: argparse.Namespace, config: Any) -> Progress:
    if config.method == "paper":
        return Progress(config.generations, sys.stderr, args.quiet)
    budget = config.episode_budget or config.search_params().budget
    return Progress(budget, sys.stderr, args.quiet, unit="episodes")


def _print(res: Any, world: str, options: dict, out: Path, total: float) -> None:
    lines = [f"best tree   {' '.join(res.best_tree)}"]
    lines += outcome_lines(res.best_tree, res.best_fitness, res.reevaluated, res.reference, world, options)
    lines.append(f"episodes    {res.episodes} (of which {res.filter_episodes} in the LLM filter); the returned tree "
                 f"was first evaluated after {res.episodes_to_best}")
    steps = "generations" if res.gp.method == "paper" else "steps"
    lines.append(f"search      {res.gp.method}: {res.generations} {steps}, stopped: {res.stopped}")
    lines.append(f"LLM trees   {res.counts.line(res.fill)}")
    if res.seeds is None:
        lines.append("LLM seeds   none accepted: the search started from random trees")
    else:
        verdict = "better than" if res.seeds.better else "NO better than"
        n = res.seeds.episodes
        lines.append(f"LLM seeds   {verdict} random trees: best {res.seeds.llm_best:.4f} against "
                     f"{res.seeds.random_best:.4f}, the best of {n} random initial tree{'s' * (n != 1)} "
                     f"(one episode each)")
    lines.append(f"time        {total:.1f} s in all (LLM phase {res.llm_seconds:.1f} s, search and checks "
                 f"{res.seconds - res.llm_seconds:.1f} s)")
    lines.append(f"run folder  {out}")
    print_lines(lines, sys.stdout)
