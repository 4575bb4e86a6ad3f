"""Time one full GP run (default: 8000 generations, office scenario 1, deterministic) on one core.

    python bench/gp.py [--scenario 1] [--generations 8000] [--seed 0] [--profile] [--engine c]

Prints seconds, episodes, episodes/s and the final best fitness.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from llmgpbt.gp import GPParams, evolve  # noqa: E402
from llmgpbt.pipeline._evolve_world import WorldFitness  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", type=int, default=1)
    ap.add_argument("--generations", type=int, default=8000)
    ap.add_argument("--population", type=int, default=30)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--engine", default="auto", choices=("auto", "c", "python"))
    ap.add_argument("--profile", action="store_true", help="run under cProfile and print the top functions")
    args = ap.parse_args()
    fitness = WorldFitness("office", {"scenario": args.scenario, "profile": "deterministic", "engine": args.engine})
    params = GPParams(population=args.population, generations=args.generations)
    t0 = time.perf_counter()
    c0 = time.process_time()
    prof = cProfile.Profile() if args.profile else None
    if prof:
        prof.enable()
    res = evolve(None, fitness, params=params, rng=args.seed, nodes=fitness.nodes)
    if prof:
        prof.disable()
    secs = time.perf_counter() - t0
    cpu = time.process_time() - c0
    print(f"engine       {fitness.world.engine}")
    print(f"scenario     {args.scenario}  seed {args.seed}  generations {res.generations}")
    print(f"seconds      {secs:.2f} wall, {cpu:.2f} cpu")
    print(f"episodes     {res.episodes}")
    print(f"episodes/s   {res.episodes / secs:.0f}")
    print(f"best fitness {res.best_fitness:.4f}")
    print(f"best tree    {' '.join(res.best_tree)}")
    if prof:
        pstats.Stats(prof).sort_stats("tottime").print_stats(18)
    return 0


if __name__ == "__main__":
    sys.exit(main())
