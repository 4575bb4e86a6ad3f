"""``llmgpbt evaluate``: fitness of trees in a world, with the cost terms.

Seeding: with ``--seed S --episodes N`` every tree draws its N episodes, one
after the other, from ``llmgpbt.pipeline.evaluation_rng(S)``
(``numpy.random.default_rng([S, 0])``), whatever its place in a ``--trees``
file: the printed figure is a pure function of (tree, world options, S, N),
the trees of one file are compared on common random numbers, and the
``llmgpbt evaluate ... --seed S --episodes N`` command a ``plan`` / ``evolve``
summary prints reproduces its figure digit for digit
(``llmgpbt.pipeline.evaluate_seeded`` is the same rule).
"""

from __future__ import annotations

import argparse
import math
import sys

from .._errors import ConfigError, ParseError
from ..bt import depth, parse_tokens, size, to_compact, tokenize
from ..fitness import Evaluator
from ..pipeline import evaluation_rng as episode_rng  # the one seeding rule, shared with plan / evolve summaries
from ._common import add_tree_inputs, add_world_options, episodes_int, print_json, seed_int, tree_inputs, \
    world_from_args


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("evaluate", help="simulate trees and print their fitness and cost terms",
                       description="Simulate behaviour trees in a world and print fitness, completion and cost "
                                   "terms.  A bad line of a --trees file is reported (exit status 2) and the "
                                   "other trees are still evaluated.")
    add_tree_inputs(p)
    add_world_options(p)
    p.add_argument("--episodes", type=episodes_int, default=1, help="episodes per tree, averaged (default 1)")
    p.add_argument("--seed", type=seed_int, default=0,
                   help="random seed, 0 <= S < 2**63 (default 0); every tree draws its episodes from the stream "
                        "of S, so the same tree, seed and episodes give the same figure")
    p.add_argument("--json", action="store_true", help="one JSON object per tree")
    return p



def _one(world, evaluator, text: str, seed: int) -> dict:
    tokens = tokenize(text)
    node = parse_tokens(tokens, world.known_nodes)
    res = evaluator(tokens, episode_rng(seed))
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


def _report_bad(args: argparse.Namespace, text: str, line: int, exc: ParseError) -> None:
    where = f"line {line}: " if args.trees else ""
    if args.json:
        print_json({"tree": text, "line": line or None, "error": str(exc),
                    "problems": [{"kind": p.kind, "index": p.index, "token": p.token, "message": p.message}
                                 for p in exc.problems]})
    print(f"llmgpbt evaluate: error: {where}{exc}", file=sys.stderr)


def run(args: argparse.Namespace) -> int:
    items = tree_inputs(args)  # every input problem is found before any simulation
    world = world_from_args(args)
    evaluator = Evaluator(world, episodes=args.episodes)
    status = 0
    for item in items:
        try:
            row = _one(world, evaluator, item.text, args.seed)
        except ParseError as exc:
            status = 2
            _report_bad(args, item.text, item.line_no, exc)
            continue
        if args.json:
            if not all(math.isfinite(v) for v in (row["fitness_mean"], row["fitness_std"])):
                raise ConfigError(f"{f'line {item.line_no}: ' if args.trees else ''}non-finite fitness")
            print_json(row)
        else:
            print(_table(row))
    return status
