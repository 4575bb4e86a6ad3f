"""Episodes of 8000-generation scenario-1 runs with the intended and the published mutation-parent rule.

    python bench/gp_slip.py [--seeds 1 2]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from llmgpbt.gp import GPParams, evolve  # noqa: E402
from llmgpbt.pipeline import WorldFitness  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--generations", type=int, default=8000)
    args = ap.parse_args()
    f = WorldFitness("office", {"scenario": 1})
    for seed in args.seeds:
        for rule in ("published", "intended"):
            r = evolve(None, f, params=GPParams(generations=args.generations, mutation_parents=rule), rng=seed,
                       nodes=f.nodes)
            print(f"seed {seed}  {rule:<9}  episodes {r.episodes}  best {r.best_fitness:.3f}  {r.seconds:.1f} s",
                  flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
