"""How useful is the embedded local model?  Its trees against random trees of the same sizes.

    python bench/local_quality.py [--n 30] [--scenario 1] [--prompt minimal] [--seed 0] [--model GGUF]

Asks the local provider (grammar on, the paper's sampling) for N trees for
the office task, evaluates them (deterministic profile), and compares with
random trees of exactly the same node counts (10 per LLM tree): mean and
median fitness, completion, and the share that a fitness filter would
accept at a few thresholds.  Answers are cached (a rerun makes no new calls).
"""

from __future__ import annotations

import argparse
import random
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from llmgpbt.gp import NodeSet, mutate_add, random_tree  # noqa: E402
from llmgpbt.llm import CachedProvider, Sampling, build_gbnf, make_provider  # noqa: E402
from llmgpbt.pipeline import filter_evaluator, propose_trees  # noqa: E402
from llmgpbt.world import make_world  # noqa: E402

THRESHOLDS = (-800.0, -790.0, -700.0, -300.0)


def random_of_size(n: int, nodes: NodeSet, rng: random.Random) -> tuple[str, ...]:
    """A random valid tree of exactly ``n`` nodes: the GP's random tree, grown by random insertions if large."""
    try:
        return random_tree(n, nodes, rng, attempts=2000)
    except RuntimeError:  # the benchmark's generator rarely closes large trees validly
        tree = random_tree(4, nodes, rng)
        while True:
            k = len(tree) - tree.count(")")
            if k == n:
                return tree
            grown = mutate_add(tree, nodes, rng)
            if nodes.is_valid(grown) and len(grown) - grown.count(")") == k + 1:
                tree = grown


def describe(label: str, scored: list[tuple[float, bool]]) -> str:
    fits = [f for f, _ in scored]
    acc = "  ".join(f">={t:.0f}: {sum(f >= t for f in fits) / len(fits):5.0%}" for t in THRESHOLDS)
    return (f"{label:<14} n={len(fits):<4} mean {statistics.fmean(fits):9.1f}  median {statistics.median(fits):8.1f}  "
            f"best {max(fits):8.1f}  completed {sum(c for _, c in scored) / len(scored):4.0%}  {acc}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=30)
    ap.add_argument("--scenario", type=int, default=1)
    ap.add_argument("--prompt", default="minimal", choices=("minimal", "detailed"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--model", default=None, help="another GGUF file")
    args = ap.parse_args()
    world = make_world("office", scenario=args.scenario)
    cat = world.catalogue
    provider = CachedProvider(make_provider("local", model=args.model))
    t0 = time.perf_counter()
    res = propose_trees(world, world.default_task, provider, args.n, prompt=args.prompt, seed=args.seed,
                        sampling=Sampling(grammar=build_gbnf(list(cat.actions), list(cat.conditions))))
    secs = time.perf_counter() - t0
    stats = res.to_stats()
    llm = [(t.fitness, t.completed) for t in res.accepted]
    sizes = [len(t.tokens) - t.tokens.count(")") for t in res.accepted]
    nodes = NodeSet.of(cat)
    rng = random.Random(args.seed)
    evaluate = filter_evaluator(world, args.seed)
    rand = [evaluate(random_of_size(n, nodes, rng)) for n in sizes for _ in range(10)]
    speed = "cached" if provider.misses == 0 else f"{stats['answers'] / secs:.2f} trees/s"
    print(f"local model, scenario {args.scenario}, {args.prompt} prompt, seed {args.seed}: {stats['answers']} answers, "
          f"{stats['valid']} valid, {len(set(t.tokens for t in res.accepted))} distinct, {secs:.1f} s ({speed})")
    print(f"tree sizes: mean {statistics.fmean(sizes):.1f}, min {min(sizes)}, max {max(sizes)}")
    print(describe("local LLM", llm))
    print(describe("random, same n", rand))
    return 0


if __name__ == "__main__":
    sys.exit(main())
