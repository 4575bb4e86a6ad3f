"""``llmgpbt evolve``: a search (the refinement search, or the paper's GP) on a world, from random trees or a file."""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any

from .._errors import ConfigError, ParseError
from ._common import (
    MAX_INITIAL_NODES,
    Progress,
    add_world_options,
    bounded_int,
    check_out_path,
    episodes_int,
    finite_float,
    fraction,
    generations_int,
    nonneg_int,
    population_int,
    print_json,
    seed_int,
    workers_int,
    world_options,
)
from ._summary import add_search_options, outcome_lines, print_lines, search_option_errors

__all__ = ["add_parser", "read_trees", "run"]

#: options of the paper's GP only (flag -> GPParams field)
_PAPER_ONLY = {"--generations": "generations", "--crossover": "crossover", "--mutation": "mutation",
               "--elitism": "elitism", "--mutation-kinds": "mutation_kinds", "--mutation-parents": "mutation_parents",
               "--episodes-per-tree": "episodes_per_tree", "--patience": "patience"}


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "evolve",
        help="refine behaviour trees by a search (refinement search or the paper's GP)",
        description="Search for a behaviour tree on a world, from random trees (GP-BT; with the default "
                    "--method refine: our improved GP-BT) or from the trees of a file.  --method paper runs the "
                    "benchmark's genetic programming exactly (the paper's Table 1 by default).",
    )
    add_world_options(p)
    g = p.add_argument_group("search")
    add_search_options(g, budget_help="; default: the method's own")
    g.add_argument("--population", type=population_int, default=None,
                   help="population (paper: 30; refine: its initial trees, default 16)")
    g.add_argument("--initial-nodes", type=bounded_int(1, MAX_INITIAL_NODES), default=None,
                   help="nodes of a random initial tree (default 4)")
    g.add_argument("--seed", type=seed_int, default=0)
    g.add_argument("--init", default="random", metavar="random|FILE",
                   help="initial trees: random, or a file with one tree per line (compact or list form)")
    g.add_argument("--target", type=finite_float, default=None, help="stop once the best fitness reaches this")
    g = p.add_argument_group("--method paper (defaults: the paper's Table 1)")
    g.add_argument("--generations", type=generations_int, default=None, help="generations (default 8000)")
    g.add_argument("--crossover", type=fraction, default=None, help="fraction of crossover parents (0.4)")
    g.add_argument("--mutation", type=fraction, default=None, help="fraction of mutation parents (0.6)")
    g.add_argument("--elitism", type=fraction, default=None, help="fraction of elites (0.1)")
    g.add_argument("--mutation-kinds", default=None, metavar="C,A,D",
                   help="probabilities of change, add, delete (default 0.3,0.4,0.3; the benchmark script: 0.3,0.5,0.2)")
    g.add_argument("--mutation-parents", choices=("intended", "published"), default=None,
                   help="intended rule (default), or the published code's slip (first part of the population list)")
    g.add_argument("--episodes-per-tree", type=episodes_int, default=None, help="episodes averaged per tree (1)")
    g.add_argument("--patience", type=nonneg_int, default=None,
                   help="stop after this many generations without improvement")
    g = p.add_argument_group("run")
    g.add_argument("--out", default=None, metavar="DIR", help="write records, checkpoints and the curve here")
    g.add_argument("--resume", action="store_true", help="continue the run in --out from its last checkpoint")
    g.add_argument("--force", action="store_true", help="overwrite the run already in --out")
    g.add_argument("--checkpoint-every", type=nonneg_int, default=None, metavar="N",
                   help="checkpoint every N generations / steps (default 100 with --out, 0 = never)")
    g.add_argument("--workers", type=workers_int, default=1, help="evaluation processes (default 1)")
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


def read_trees(path: str, catalogue: Any, nodes: Any) -> list[tuple[str, ...]]:
    """Trees of a file, one per line (blank lines and ``#`` comments skipped); errors name the line."""
    from ..bt import read_tree_lines, tokenize, validate_tokens

    trees = []
    for item in read_tree_lines(path, what="--init file"):
        where = f"{path}:{item.line_no}"
        try:
            tokens = tokenize(item.text)
        except ParseError as exc:
            raise ConfigError(f"{where}: {exc}") from None
        problems = validate_tokens(tokens, catalogue)
        if problems:
            listed = "\n".join(f"  - {p}" for p in problems)
            raise ConfigError(f"{where}: invalid tree:\n{listed}")
        if not nodes.is_valid(tokens):
            raise ConfigError(f"{where}: the search uses only s( and f( control nodes")
        trees.append(tuple(tokens))
    return trees


def _params(args: argparse.Namespace) -> Any:
    from ..pipeline import method_params

    given = {flag: getattr(args, field) for flag, field in _PAPER_ONLY.items()}
    search_option_errors(args.method, given)
    common = {"population": args.population, "initial_nodes": args.initial_nodes, "target": args.target}
    if args.method != "paper":  # --budget sets the refinement search's own budget (RunOptions only lowers it)
        return method_params(args.method, **common, budget=args.episode_budget)
    paper = {field: getattr(args, field) for field in _PAPER_ONLY.values() if field != "mutation_kinds"}
    if args.mutation_kinds is not None:
        paper["p_change"], paper["p_add"], paper["p_delete"] = _parse_kinds(args.mutation_kinds)
    return method_params("paper", **common, **paper)


def _checkpoint_every(args: argparse.Namespace) -> int:
    every = args.checkpoint_every
    if every is None:
        every = 100 if args.out else 0
    if every and not args.out:
        raise ConfigError("--checkpoint-every needs --out DIR")
    if args.resume and not args.out:
        raise ConfigError("--resume needs --out DIR (the directory of the run to continue)")
    if args.resume and args.force:
        raise ConfigError("--resume continues the run in --out, --force overwrites it: give one of them")
    if args.out:
        check_out_path(args.out, "folder")
    return every


def _initial(args: argparse.Namespace, fitness: Any, params: Any) -> list | None:
    if args.init == "random":
        return None
    initial = read_trees(args.init, fitness.world.catalogue, fitness.nodes)
    if len(initial) > params.population:
        raise ConfigError(f"--init: {args.init!r} holds {len(initial)} trees, more than the population "
                          f"({params.population})")
    return initial


def run(args: argparse.Namespace) -> int:
    from ..gp import RunOptions, make_map
    from ..pipeline import WorldFitness, reevaluate, search

    # -- everything checked before any work
    params = _params(args)
    every = _checkpoint_every(args)
    options = world_options(args)
    fitness = WorldFitness(args.world, options)
    initial = _initial(args, fitness, params)
    progress = _progress(args, params)
    pool = make_map(args.workers, args.backend)
    title = " ".join([args.world, *(f"{k} {v}" for k, v in options.items() if isinstance(v, (str, int))),
                      f"seed {args.seed}", f"({args.method})"])
    run_opts = RunOptions(out=args.out, checkpoint_every=every, resume=args.resume, force=args.force,
                          progress=progress, settings={"world": args.world, "world_options": options},
                          budget=args.episode_budget, title=title, log=_log(args),
                          # refine counts as converged only once its best tree does the task (as in plan); the
                          # paper's --patience keeps its published meaning
                          patience_if=None if args.method == "paper" else fitness.completes)
    try:
        result = search(args.method, initial, fitness, nodes=fitness.nodes, rng=args.seed, params=params,
                        map=pool, run=run_opts)
    finally:
        progress.close()
        close = getattr(pool, "close", None)
        if close is not None:
            close()
    best = tuple(result.best_tree)
    reev = None if args.reevaluate == 0 else reevaluate(fitness.world, best, seed=args.seed,
                                                         episodes=args.reevaluate, weights=fitness.weights)
    _report(args, result, reev, fitness, options)
    return 0


def _log(args: argparse.Namespace) -> Any:
    def log(message: str) -> None:
        if not args.quiet:
            print(f"llmgpbt evolve: {message}", file=sys.stderr)

    return log


def _progress(args: argparse.Namespace, params: Any) -> Progress:
    if args.method == "paper":
        return Progress(params.generations, sys.stderr, args.quiet)
    return Progress(args.episode_budget or params.budget, sys.stderr, args.quiet, unit="episodes")


def _report(args: argparse.Namespace, result: Any, reev: Any, fitness: Any, options: dict) -> None:
    best = tuple(result.best_tree)
    done = fitness.score(best, 0)[1] if reev is None else reev.completed_rate == 1.0
    known = fitness.world.reference().best_fitness
    summary = dict(result.summary(), seed=args.seed, completed=done,
                   completed_rate=(1.0 if done else 0.0) if reev is None else reev.completed_rate,
                   reevaluated=None if reev is None else reev.to_dict(), best_known=known)
    if args.out:
        summary["out"] = os.fspath(args.out)
    if args.json:
        print_json(summary)
        return
    lines = [f"best tree     {summary['best_tree']}"]
    lines += outcome_lines(best, result.best_fitness, reev, known, args.world, options, width=14)
    if reev is None:
        lines.append(f"completed     {'yes' if done else 'no'} (one episode, seed 0)")
    lines += [f"episodes      {result.episodes}; the returned tree was first evaluated after {result.episodes_to_best}",
              f"search        {result.method}: {result.generations} "
              f"{'generations' if result.method == 'paper' else 'steps'}, stopped: {result.stopped}",
              f"seconds       {result.seconds:.1f}"]
    if args.out:
        lines.append(f"records       {args.out}")
    print_lines(lines, sys.stdout)
