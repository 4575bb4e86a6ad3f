"""``llmgpbt evolve``: run the GP (gp.md) on a world, from random trees or a file of trees."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any, Sequence

from .._errors import ConfigError, ParseError
from ._common import Progress

__all__ = ["add_parser", "run", "read_trees"]


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "evolve",
        help="refine behaviour trees by genetic programming",
        description="Run the benchmark's genetic programming (the paper's Table 1 by default) on a world, "
                    "seeded with random trees or the trees of a file.",
    )
    g = p.add_argument_group("world")
    g.add_argument("--world", default="office", help="world name (default: office)")
    g.add_argument("--scenario", type=int, default=1, help="office scenario 1, 2 or 3 (default: 1)")
    g.add_argument("--profile", default="deterministic", help="failure profile (default: deterministic)")
    g.add_argument("--skills", default="minimal", help="office skill set (default: minimal)")
    g.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                   help="further world option (repeatable)")
    g = p.add_argument_group("GP (defaults: the paper's Table 1)")
    g.add_argument("--population", type=int, default=30)
    g.add_argument("--generations", type=int, default=8000)
    g.add_argument("--crossover", type=float, default=0.4, help="fraction of crossover parents")
    g.add_argument("--mutation", type=float, default=0.6, help="fraction of mutation parents")
    g.add_argument("--elitism", type=float, default=0.1, help="fraction of elites")
    g.add_argument("--mutation-kinds", default="0.3,0.4,0.3", metavar="C,A,D",
                   help="probabilities of change, add, delete (default 0.3,0.4,0.3; the benchmark script: 0.3,0.5,0.2)")
    g.add_argument("--mutation-parents", choices=("intended", "published"), default="intended",
                   help="intended rule, or the published code's slip (first part of the population list)")
    g.add_argument("--initial-nodes", type=int, default=4, help="nodes of a random initial tree")
    g.add_argument("--episodes-per-tree", type=int, default=1, help="episodes averaged per tree")
    g.add_argument("--seed", type=int, default=0)
    g.add_argument("--init", default="random", metavar="random|FILE",
                   help="initial trees: random, or a file with one tree per line (compact or list form)")
    g.add_argument("--target", type=float, default=None, help="stop once the best fitness reaches this")
    g.add_argument("--patience", type=int, default=None, help="stop after this many generations without improvement")
    g = p.add_argument_group("run")
    g.add_argument("--out", default=None, metavar="DIR", help="write records, checkpoints and the curve here")
    g.add_argument("--resume", action="store_true", help="continue the run in --out from its last checkpoint")
    g.add_argument("--checkpoint-every", type=int, default=None, metavar="N",
                   help="checkpoint every N generations (default 100 with --out, 0 = never)")
    g.add_argument("--workers", type=int, default=1, help="evaluation processes (default 1)")
    g.add_argument("--backend", choices=("process", "ray"), default="process", help="parallel backend")
    g.add_argument("--json", action="store_true", help="print the final summary as one JSON object")
    g.add_argument("--quiet", action="store_true", help="no progress output")
    return p


def _parse_kinds(text: str) -> tuple[float, float, float]:
    try:
        parts = tuple(float(x) for x in text.split(","))
    except ValueError:
        parts = ()
    if len(parts) != 3:
        raise ConfigError(f"--mutation-kinds: expected three probabilities C,A,D, got {text!r}")
    return parts  # type: ignore[return-value]


def _parse_options(items: Sequence[str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ConfigError(f"--option: expected KEY=VALUE, got {item!r}")
        try:
            out[key] = json.loads(value)
        except ValueError:
            out[key] = value
    return out


def read_trees(path: str, catalogue: Any, nodes: Any) -> list[tuple[str, ...]]:
    """Trees of a file, one per line (blank lines and ``#`` comments skipped); errors name the line."""
    from ..bt import tokenize, validate_tokens

    try:
        text = Path(path).read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"--init: cannot read {path!r}: {exc}") from None
    trees = []
    for lineno, line in enumerate(text.splitlines(), 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        try:
            tokens = tokenize(line)
        except ParseError as exc:
            raise ConfigError(f"{path}:{lineno}: {exc}") from None
        problems = validate_tokens(tokens, catalogue)
        if problems:
            listed = "\n".join(f"  - {p}" for p in problems)
            raise ConfigError(f"{path}:{lineno}: invalid tree:\n{listed}")
        if not nodes.is_valid(tokens):
            raise ConfigError(f"{path}:{lineno}: the GP uses only s( and f( control nodes")
        trees.append(tuple(tokens))
    if not trees:
        raise ConfigError(f"--init: {path!r} holds no tree")
    return trees


def run(args: argparse.Namespace) -> int:
    from ..gp import GPParams, evolve, make_map
    from ..pipeline._evolve_world import WorldFitness

    # -- everything checked before any work
    c, a, d = _parse_kinds(args.mutation_kinds)
    params = GPParams(population=args.population, generations=args.generations, crossover=args.crossover,
                      mutation=args.mutation, elitism=args.elitism, p_change=c, p_add=a, p_delete=d,
                      initial_nodes=args.initial_nodes, episodes_per_tree=args.episodes_per_tree,
                      target=args.target, patience=args.patience, mutation_parents=args.mutation_parents)
    if args.workers < 1:
        raise ConfigError(f"--workers must be at least 1, not {args.workers}")
    every = args.checkpoint_every
    if every is None:
        every = 100 if args.out else 0
    if every < 0:
        raise ConfigError(f"--checkpoint-every must be 0 or more, not {every}")
    if every and not args.out:
        raise ConfigError("--checkpoint-every needs --out DIR")
    if args.resume and not args.out:
        raise ConfigError("--resume needs --out DIR (the directory of the run to continue)")
    options = _parse_options(args.option)
    if args.world == "office":
        options = {"scenario": args.scenario, "profile": args.profile, "skills": args.skills, **options}
    fitness = WorldFitness(args.world, options)
    nodes = fitness.nodes
    initial = None
    if args.init != "random":
        initial = read_trees(args.init, fitness.world.catalogue, nodes)
        if len(initial) > params.population:
            raise ConfigError(f"--init: {args.init!r} holds {len(initial)} trees, more than the population "
                              f"({params.population})")
    if args.out:
        out = Path(args.out)
        if out.exists() and not out.is_dir():
            raise ConfigError(f"--out {args.out!r} is not a directory")
        if not args.resume and out.is_dir() and (out / "records.jsonl").exists():
            print(f"llmgpbt evolve: note: overwriting the run in {args.out}", file=sys.stderr)
    settings = {"world": args.world, "world_options": options}
    progress = Progress(params.generations, sys.stderr, args.quiet)
    pool = make_map(args.workers, args.backend)
    try:
        title = f"{args.world} " + (f"scenario {args.scenario} {args.profile} " if args.world == "office" else "") + \
                f"seed {args.seed}"
        result = evolve(initial, fitness, params=params, rng=args.seed, nodes=nodes, map=pool, out=args.out,
                        checkpoint_every=every, resume=args.resume, progress=progress, settings=settings,
                        title=title)
    finally:
        progress.close()
        close = getattr(pool, "close", None)
        if close is not None:
            close()
    summary = result.summary()
    summary["seed"] = args.seed
    if args.out:
        summary["out"] = os.fspath(args.out)
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"best fitness  {result.best_fitness:.4f}")
        print(f"best tree     {summary['best_tree']}")
        print(f"episodes      {result.episodes}")
        print(f"generations   {result.generations} ({result.stopped})")
        print(f"seconds       {result.seconds:.1f}")
        if args.out:
            print(f"records       {args.out}")
    return 0
