"""The refinement search on issue 10's cases: episodes to near-optimal thresholds, stochastic re-evaluation.

    python bench/refine.py                                  # the issue's table, seeds 0-9
    python bench/refine.py --seeds 0-2 --cases s1-detailed,s2-detailed
    python bench/refine.py --cases s3-random,door-random,s1-stochastic-3   # cases the issue does not list

Each run is what ``llmgpbt plan`` does with the recorded answers (30 answers
drawn by the replay provider for the seed, validated, fitness filter with
threshold ``none``, the population filled with mutants, the filter's
evaluations counted as episodes and not repeated) followed by ``refine``
with its default settings; random cases start from ``refine``'s own random
trees.  Episodes to a threshold include the filter's.  Runs are serial (one
core).
"""

from __future__ import annotations

import argparse
import random
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from llmgpbt.gp import RefineParams, RunOptions, refine, tree_seed
from llmgpbt.llm import ReplayProvider
from llmgpbt.pipeline import WorldFitness, fill_population, propose_trees

RESPONSES = Path(__file__).resolve().parents[2] / "shared" / "data" / "llm-responses"


@dataclass(frozen=True)
class Case:
    world: str
    options: dict
    prompt: str | None  # recorded answers of this prompt variant; None: random initial trees
    threshold: float | None  # None: the world's best known fitness less 1 % (at least 0.15)
    reevaluate: int = 0  # fresh episodes for the returned tree (stochastic cases)
    paper: float | None = None  # the threshold docs/results.md reports for the paper's GP (-15.5 / -25)


CASES = {
    "s1-detailed": Case("office", {"scenario": 1}, "detailed", -15.11, paper=-15.5),
    "s1-minimal": Case("office", {"scenario": 1}, "minimal", -15.11, paper=-15.5),
    "s1-random": Case("office", {"scenario": 1}, None, -15.11, paper=-15.5),
    "s2-detailed": Case("office", {"scenario": 2}, "detailed", -21.5, paper=-25.0),
    "s1-stochastic-2": Case("office", {"scenario": 1, "profile": "stochastic-2"}, "detailed", None, 1000),
    # not in the table
    "s2-minimal": Case("office", {"scenario": 2}, "minimal", -21.5, paper=-25.0),
    "s2-random": Case("office", {"scenario": 2}, None, -21.5, paper=-25.0),
    "s3-random": Case("office", {"scenario": 3}, None, None),
    "s1-stochastic-1": Case("office", {"scenario": 1, "profile": "stochastic-1"}, "detailed", None, 1000),
    "s1-stochastic-3": Case("office", {"scenario": 1, "profile": "stochastic-3"}, "detailed", None, 1000),
    "door-random": Case("door", {}, None, None),
}
DEFAULT_CASES = ("s1-detailed", "s1-minimal", "s1-random", "s2-detailed", "s1-stochastic-2")


def initial_trees(case: Case, fitness: WorldFitness, seed: int):
    """(initial trees, fitness already simulated, filter episodes, rng) as ``plan`` builds them."""
    rng = random.Random(seed)
    if case.prompt is None:
        return [], {}, 0, rng
    world = fitness.world
    path = RESPONSES / f"office-s{case.options['scenario']}-{case.prompt}.json"
    cands = propose_trees(world, world.default_task, ReplayProvider(path), 30, prompt=case.prompt,
                          threshold="none", seed=seed)
    accepted = [t.tokens for t in cands.accepted]
    initial, _ = fill_population(accepted, 30, fitness.nodes, rng, "mutate")
    pop = set(initial)
    known = {t.tokens: t.fitness for t in (*cands.accepted, *cands.rejected) if t.tokens in pop}
    return initial, known, int(cands.to_stats()["episodes"]), rng


def one_run(name: str, case: Case, seed: int) -> dict:
    fitness = WorldFitness(case.world, case.options)
    threshold = case.threshold
    if threshold is None:
        ref = fitness.world.reference().best_fitness
        threshold = ref - max(0.15, 0.01 * abs(ref))
    t0 = time.perf_counter()
    initial, known, filter_episodes, rng = initial_trees(case, fitness, seed)
    run = RunOptions(evaluated=known, patience_if=fitness.completes)
    res = refine(initial, fitness, params=RefineParams(), rng=rng.getrandbits(64), nodes=fitness.nodes, run=run)
    seconds = time.perf_counter() - t0
    reached = next((filter_episodes + r["episodes"] for r in res.records if r["best_fitness"] >= threshold), None)
    paper = case.paper if case.paper is not None else threshold
    to_paper = next((filter_episodes + r["episodes"] for r in res.records if r["best_fitness"] >= paper), None)
    out = {"case": name, "seed": seed, "threshold": threshold, "to_threshold": reached, "paper": paper,
           "to_paper": to_paper,
           "episodes": filter_episodes + res.episodes, "best": res.best_fitness, "best_episodes": res.best_episodes,
           "stopped": res.stopped, "seconds": seconds, "tree": " ".join(res.best_tree)}
    if case.reevaluate:
        base = int.from_bytes(f"bench-reevaluate-{seed}".encode()[:8], "little")
        scores = [fitness.score(res.best_tree, tree_seed(base, res.best_tree, k)) for k in range(case.reevaluate)]
        out["reevaluated"] = statistics.fmean(s[0] for s in scores)
        out["completed"] = sum(s[1] for s in scores) / len(scores)
    return out


def _seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out.extend(range(int(lo), int(hi or lo) + 1))
    return out


def _median(xs):
    return statistics.median(xs) if xs else None


def _median_reached(values: list) -> str:
    # a run that never reached the threshold counts as infinitely many episodes for the median
    ordered = sorted(v for v in values if v is not None) + [float("inf")] * sum(v is None for v in values)
    med = statistics.median(ordered) if ordered else float("inf")
    return "-" if med == float("inf") else f"{med:,.0f}"


def summarise(name: str, runs: list[dict]) -> str:
    reached = [r["to_threshold"] for r in runs if r["to_threshold"] is not None]
    cells = [name, f"{runs[0]['threshold']:.2f}", _median_reached([r["to_threshold"] for r in runs]),
             f"{len(reached)}/{len(runs)}", f"{max(reached):,}" if reached else "-",
             f"{runs[0]['paper']:.2f}: {_median_reached([r['to_paper'] for r in runs])}",
             f"{_median([r['best'] for r in runs]):.2f}", f"{_median([r['episodes'] for r in runs]):,.0f}",
             f"{_median([r['seconds'] for r in runs]):.1f}"]
    if "reevaluated" in runs[0]:
        cells += [f"{_median([r['reevaluated'] for r in runs]):.2f}",
                  f"{100 * _median([r['completed'] for r in runs]):.1f} %"]
    else:
        cells += ["", ""]
    return "| " + " | ".join(cells) + " |"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", default="0-9", help="seeds, e.g. 0-9 or 0,3,5 (default 0-9)")
    ap.add_argument("--cases", default=",".join(DEFAULT_CASES), help=f"comma-separated, of: {', '.join(CASES)}")
    ap.add_argument("--verbose", action="store_true", help="one line per run")
    args = ap.parse_args(argv)
    names = [c for c in args.cases.split(",") if c]
    unknown = [c for c in names if c not in CASES]
    if unknown:
        ap.error(f"unknown case(s) {', '.join(unknown)}; known: {', '.join(CASES)}")
    seeds = _seeds(args.seeds)
    print("| case | threshold | episodes to threshold (median) | reached | max | paper's threshold: episodes "
          "(median) | final best (median) | episodes (median) | seconds (median) | re-evaluated mean (median) "
          "| completes (median) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name in names:
        runs = []
        for seed in seeds:
            r = one_run(name, CASES[name], seed)
            runs.append(r)
            if args.verbose:
                print(f"  {name} seed {seed}: to threshold {r['to_threshold']}, best {r['best']:.3f} "
                      f"({r['best_episodes']} ep), episodes {r['episodes']}, {r['stopped']}, {r['seconds']:.1f} s"
                      + (f", re-evaluated {r['reevaluated']:.2f} / {100 * r['completed']:.1f} %"
                         if "reevaluated" in r else "") + f"\n    {r['tree']}", file=sys.stderr, flush=True)
        print(summarise(name, runs), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
