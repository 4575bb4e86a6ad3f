"""``llmgpbt evaluate``: fitness of trees in a world, with the cost terms."""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from .._errors import ConfigError, ParseError
from ..bt import depth, parse_tokens, size, to_compact, tokenize
from ..fitness import Evaluator
from ._common import add_world_options, print_json, read_tree_lines, world_from_args


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("evaluate", help="simulate trees and print their fitness and cost terms",
                       description="Simulate behaviour trees in a world and print fitness, completion and cost terms.")
    p.add_argument("tree", nargs="?", help="a tree: compact `f( a? s( b c ) )`, list `['f(', ...]` or functional form")
    p.add_argument("--trees", metavar="FILE", help="a file with one tree per line (compact or list form)")
    add_world_options(p)
    p.add_argument("--episodes", type=int, default=1, help="episodes per tree, averaged (default 1)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0); tree i uses the stream (seed, i)")
    p.add_argument("--json", action="store_true", help="one JSON object per tree")
    return p


def _one(world, evaluator, text: str, index: int, seed: int) -> dict:
    tokens = tokenize(text)
    node = parse_tokens(tokens, getattr(world, "known_nodes", None) or world.catalogue.names)
    rng = np.random.default_rng([seed, index])
    res = evaluator(tokens, rng)
    return {
        "tree": to_compact(node),
        "fitness_mean": res.fitness,
        "fitness_std": res.fitness_std,
        "completed_rate": res.completed_rate,
        "completed": res.completed,
        "episodes": res.episodes,
        "nodes": size(node),
        "depth": depth(node),
        "costs": dict(res.costs),
        "terms": dict(res.terms),
    }


def _table(row: dict) -> str:
    lines = [row["tree"],
             f"  fitness {row['fitness_mean']:.4f}" + (f" +- {row['fitness_std']:.4f}" if row["episodes"] > 1 else "")
             + f"   completed {row['completed_rate']:.0%}   episodes {row['episodes']}   nodes {row['nodes']}   depth {row['depth']}",
             "  cost term          value        cost"]
    for k, c in row["costs"].items():
        v = row["nodes"] if k == "nodes" else (1.0 if k == "incomplete" else row["terms"].get(k, float("nan")))
        lines.append(f"  {k:<16} {v:>10.4f} {c:>11.4f}")
    lines.append(f"  {'total cost':<16} {'':>10} {sum(row['costs'].values()):>11.4f}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    if args.episodes < 1:
        raise ConfigError(f"--episodes must be at least 1, not {args.episodes}")
    if (args.tree is None) == (args.trees is None):
        raise ConfigError("give either a TREE or --trees FILE")
    world = world_from_args(args)
    evaluator = Evaluator(world, episodes=args.episodes)
    items = [(0, args.tree)] if args.tree is not None else read_tree_lines(args.trees)
    status = 0
    for index, (line, text) in enumerate(items):
        where = f"line {line}: " if args.trees else ""
        try:
            row = _one(world, evaluator, text, index, args.seed)
        except ParseError as exc:
            status = 2
            if args.json:
                print_json({"tree": text, "line": line or None, "error": str(exc),
                            "problems": [{"kind": p.kind, "index": p.index, "token": p.token, "message": p.message}
                                         for p in exc.problems]})
            print(f"llmgpbt evaluate: {where}{exc}", file=sys.stderr)
            continue
        if args.json:
            if not all(math.isfinite(v) for v in (row["fitness_mean"], row["fitness_std"])):
                raise ConfigError(f"{where}non-finite fitness")
            print_json(row)
        else:
            print(_table(row))
    return status
