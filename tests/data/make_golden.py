"""Writes the stored tables the bit-identity tests compare against.

Run once from the code whose results are to be kept (``python
tests/data/make_golden.py``); the tests then fail on any change of a
fitness value or of a paper-GP run.  Trees come from a fixed
``random.Random`` so the table is reproducible.
"""

from __future__ import annotations

import json
import random
from pathlib import Path

import numpy as np

from llmgpbt.fitness import Evaluator
from llmgpbt.gp import GPParams, NodeSet, evolve, mutate, random_tree
from llmgpbt.pipeline import WorldFitness
from llmgpbt.world import make_world

HERE = Path(__file__).parent
REFERENCE = [
    "f( task_done? s( localise up f( have_block? s( tuck move_pick0 ) ) down pick move_place place ) )",
    "s( localise up f( have_block? s( tuck move_pick0 ) ) down pick move_place place )",
    "f( task_done? p2( localise up tuck ) s( f( have_block? s( move_pick0 down pick ) ) up move_place down place ) )",
]
CASES = [(s, p, k) for s in (1, 2, 3) for p in ("deterministic", "stochastic-1", "stochastic-3")
         for k in ("minimal", "all")]


def trees() -> list[str]:
    rng = random.Random(20261216)
    nodes = NodeSet.of(make_world("office", skills="all").catalogue)
    out = list(REFERENCE)
    seeds = [tuple(t.split()) for t in REFERENCE]
    while len(out) < 300:
        if rng.random() < 0.5:
            t = random_tree(rng.randint(1, 25), nodes, rng)
        else:
            t = seeds[rng.randrange(len(seeds))]
            for _ in range(rng.randint(1, 4)):
                t = mutate(t, nodes, rng) or t
        out.append(" ".join(t))
    return out


def fitness_table() -> dict:
    rows = []
    ts = trees()
    for scenario, profile, skills in CASES:
        world = make_world("office", scenario=scenario, profile=profile, skills=skills)
        names = set(world.catalogue.names) | {"s(", "f(", ")", "p2("}
        ev = Evaluator(world)
        for i, text in enumerate(ts):
            tokens = tuple(text.split())
            if not set(tokens) <= names:
                continue
            seed = 1000 * i + scenario
            fast = ev.score(tokens, seed)
            ref = ev(tokens, np.random.default_rng(seed))
            rows.append([scenario, profile, skills, i, seed, fast[0].hex(), fast[1], ref.fitness.hex(), ref.completed])
    return {"trees": ts, "columns": ["scenario", "profile", "skills", "tree", "seed", "score", "score_completed",
                                     "reference", "reference_completed"], "rows": rows}


GP_CASES = [(1, "deterministic", 0, "intended"), (1, "deterministic", 1, "published"), (2, "deterministic", 2, "intended"),
            (1, "stochastic-2", 3, "intended")]


def gp_table() -> dict:
    rows = []
    for scenario, profile, seed, parents in GP_CASES:
        fit = WorldFitness("office", {"scenario": scenario, "profile": profile})
        params = GPParams(generations=150, mutation_parents=parents)
        r = evolve(None, fit, params=params, rng=seed, nodes=fit.nodes)
        rows.append({"scenario": scenario, "profile": profile, "seed": seed, "mutation_parents": parents,
                     "generations": 150, "best_tree": " ".join(r.best_tree), "best_fitness": r.best_fitness.hex(),
                     "episodes": r.episodes, "curve": [[rec["episodes"], rec["best_fitness"].hex()]
                                                       for rec in r.records[::10]]})
    return {"rows": rows}


if __name__ == "__main__":
    (HERE / "office_fitness_golden.json").write_text(json.dumps(fitness_table(), separators=(",", ":")).replace("],[", "],\n[") + "\n")
    (HERE / "paper_gp_golden.json").write_text(json.dumps(gp_table(), indent=0) + "\n")
