"""``llmgpbt plan TASK``: the main job, LLM candidates refined by GP into the best tree."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .._errors import ConfigError
from ._common import Progress, add_world_options, print_json, world_options
from ._generate import _load_image, add_llm_arguments, llm_provider, provider_name


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "plan", help="the main job: LLM candidate trees -> validation -> fitness filter -> GP -> best tree",
        description="Turn a task in plain language into a behaviour tree: an LLM proposes trees, invalid ones are "
                    "sent back with their problems, valid ones are evaluated and filtered, and the accepted trees "
                    "seed a genetic-programming run that refines them.  Writes a run folder (--out).")
    p.add_argument("task", metavar="TASK", nargs="?", default=None,
                   help="the task in plain language (default: the world's own task, if it has one)")
    add_world_options(p)
    f = add_llm_arguments(p)
    f.add_argument("--fill", default="mutate", choices=("mutate", "random"),
                   help="fill the population when fewer trees pass the filter: mutations of accepted trees "
                        "(default) or random trees")
    g = p.add_argument_group("genetic programming")
    g.add_argument("--population", type=int, default=30, help="population size = LLM trees asked for (default 30)")
    g.add_argument("--generations", type=int, default=8000, help="generations at most (default 8000)")
    g.add_argument("--patience", type=int, default=1000,
                   help="early stop: generations without improvement once the best tree completes the task "
                        "(default 1000; 0 turns it off)")
    g.add_argument("--target", type=float, default=None, help="stop as soon as the best fitness reaches this")
    g.add_argument("--workers", type=int, default=1, help="processes evaluating trees (default 1)")
    p.add_argument("--out", default=None, help="run folder (default runs/plan-<date>-<time>)")
    p.add_argument("--resume", action="store_true", help="continue the killed run in --out")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return p


def run(args: argparse.Namespace) -> int:
    from ..llm import Sampling
    from ..pipeline import PlanConfig, plan
    from ..world import make_world

    for flag, value, low in (("--population", args.population, 2), ("--generations", args.generations, 1),
                             ("--patience", args.patience, 0), ("--max-attempts", args.max_attempts, 1),
                             ("--max-tokens", args.max_tokens, 1), ("--workers", args.workers, 1)):
        if value < low:
            raise ConfigError(f"{flag} must be at least {low}, not {value}")
    if args.resume and not args.out:
        raise ConfigError("--resume needs --out DIR (the folder of the run to continue)")
    name = provider_name(args)
    options = world_options(args)
    world = make_world(args.world, **options)
    task = args.task or getattr(world, "default_task", None)
    if not task:
        raise ConfigError(f"give the TASK: world {args.world!r} has no default task")
    image, image_note = _load_image(args, world)
    provider, _cache, grammar = llm_provider(args, name, world, image)
    config = PlanConfig(population=args.population, generations=args.generations,
                        patience=args.patience or None, target=args.target,
                        threshold=args.threshold if args.threshold is not None else "none", fill=args.fill,
                        prompt=args.prompt, seed=args.seed, max_attempts=args.max_attempts, budget=args.budget,
                        sampling=Sampling(args.temperature, args.top_p, args.max_tokens, grammar),
                        workers=args.workers)
    out = Path(args.out or time.strftime("runs/plan-%Y%m%d-%H%M%S"))
    info = {"provider": name, "model": args.model or getattr(provider, "model", None), "base_url": args.base_url,
            "responses": args.responses, "image": image_note, "grammar": grammar is not None}

    def log(msg: str) -> None:
        if not args.quiet:
            print(f"llmgpbt plan: {msg}", file=sys.stderr)

    progress = Progress(args.generations, sys.stderr, args.quiet)
    try:
        res = plan(args.world, options, task, provider, config, image=image, robot=args.robot, out=out,
                   resume=args.resume, provider_info=info, log=log, progress=progress)
    finally:
        progress.close()
    if res.stopped == "patience":
        log(f"stopped early: the best tree completes the task and has not improved for {args.patience} generations "
            f"(--patience 0 runs all {args.generations})")
    summary = dict(res.summary(), out=str(out))
    if args.json:
        print_json(summary)
    else:
        print(f"best tree   {summary['best_tree']}")
        print(f"fitness     {res.best_fitness:.4f}   completed: {'yes' if res.completed else 'no'}")
        print(f"episodes    {res.episodes} (of which {res.filter_episodes} in the LLM filter)   "
              f"generations {res.generations} ({res.stopped})")
        print(f"LLM trees   {res.accepted} accepted of {args.population}; {res.filled} filled ({res.fill})")
        print(f"time        {res.seconds:.1f} s")
        print(f"run folder  {out}")
    return 0
