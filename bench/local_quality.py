"""How useful is the embedded local model?  Its speed, and its trees against random trees of the same sizes.

    python bench/local_quality.py [--n 30] [--seconds 20] [--scenario 1] [--prompt minimal] [--seed 0]
                                  [--model GGUF] [--example model|illustration] [--distinct] [--no-cache]

Asks the local provider (grammar on, the paper's sampling) for N trees for
the office task within the LLM time limit (as ``plan`` does), evaluates
them (deterministic profile), and compares with 10 random trees of exactly
each LLM tree's node count: mean and median fitness, completion, and the
share that a fitness filter would accept at a few thresholds.  Prints the
answers per second (the model load and the first prompt included), how
many answers copied the prompt's format example, and one progress line per
answer.  ``--example model`` uses the old format example made of the
catalogue's own skills (``have_block?``, ``localise``), for comparison.
"""

from __future__ import annotations

import argparse
import random
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from llmgpbt.gp import NodeSet, mutate_add, random_tree  # noqa: E402
from llmgpbt.llm import CachedProvider, Sampling, build_gbnf, build_prompt, collect_trees, make_provider  # noqa: E402
from llmgpbt.pipeline import filter_evaluator  # noqa: E402
from llmgpbt.world import make_world  # noqa: E402

THRESHOLDS = (-800.0, -790.0, -700.0, -300.0)


def random_of_size(n: int, nodes: NodeSet, rng: random.Random) -> tuple[str, ...]:
    """A random valid tree of exactly ``n`` nodes: the GP's random tree, grown by random insertions if large."""
    try:
        return random_tree(n, nodes, rng, attempts=2000)
    except Exception:  # the benchmark's generator rarely closes large trees validly
        tree = random_tree(4, nodes, rng)
        while True:
            k = len(tree) - tree.count(")")
            if k == n:
                return tree
            grown = mutate_add(tree, nodes, rng)
            if nodes.is_valid(grown) and len(grown) - grown.count(")") == k + 1:
                tree = grown


def describe(label: str, scored: list[tuple[float, bool]]) -> str:
    if not scored:
        return f"{label:<14} n=0"
    fits = [f for f, _ in scored]
    acc = "  ".join(f">={t:.0f}: {sum(f >= t for f in fits) / len(fits):5.0%}" for t in THRESHOLDS)
    return (f"{label:<14} n={len(fits):<4} mean {statistics.fmean(fits):9.1f}  median {statistics.median(fits):8.1f}  "
            f"best {max(fits):8.1f}  completed {sum(c for _, c in scored) / len(scored):4.0%}  {acc}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=30)
    ap.add_argument("--seconds", type=float, default=20.0, help="LLM time limit (0: none)")
    ap.add_argument("--scenario", type=int, default=1)
    ap.add_argument("--prompt", default="minimal", choices=("minimal", "detailed"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--model", default=None, help="another GGUF file")
    ap.add_argument("--example", default="illustration", choices=("illustration", "model"))
    ap.add_argument("--no-cache", action="store_true", help="a fresh cache (measure the model, not the cache)")
    ap.add_argument("--distinct", action="store_true", help="grammar without a leaf directly repeated")
    args = ap.parse_args()
    world = make_world("office", scenario=args.scenario)
    cat = world.catalogue
    cache_dir = tempfile.mkdtemp(prefix="llmgpbt-bench-") if args.no_cache else None
    provider = CachedProvider(make_provider("local", model=args.model), cache_dir)
    example = ("have_block?", "localise") if args.example == "model" else "illustration"
    prompt = build_prompt(cat, world.default_task, variant=args.prompt, robot=world.robot_description,
                          example=example)
    evaluate = filter_evaluator(world, args.seed)
    t0 = time.perf_counter()
    res = collect_trees(provider, prompt, cat, evaluate, args.n, seed=args.seed,
                        sampling=Sampling(grammar=build_gbnf(list(cat.actions), list(cat.conditions),
                                                             distinct_neighbours=args.distinct)),
                        seconds=args.seconds or None,
                        on_answer=lambda e: print("  " + e.describe(), file=sys.stderr, flush=True))
    secs = time.perf_counter() - t0
    stats = res.to_stats()
    llm = [(t.fitness, t.completed) for t in res.accepted]
    sizes = [len(t.tokens) - t.tokens.count(")") for t in res.accepted]
    nodes = NodeSet.of(cat)
    rng = random.Random(args.seed)
    rand = [evaluate(random_of_size(n, nodes, rng)) for n in sizes for _ in range(10)]
    speed = "cached" if provider.misses == 0 else f"{stats['answers'] / secs:.2f} answers/s"
    copies = stats["problems"].get("copied_example", 0)
    print(f"local model, scenario {args.scenario}, {args.prompt} prompt, example {args.example}, "
          f"grammar {'distinct' if args.distinct else 'plain'}, seed {args.seed}: "
          f"{stats['answers']} answers ({copies} copies of the example), {stats['valid']} valid, "
          f"{len(set(t.tokens for t in res.accepted))} distinct, {secs:.1f} s ({speed})"
          + (", time limit reached" if res.timed_out else ""))
    if sizes:
        print(f"tree sizes: mean {statistics.fmean(sizes):.1f}, min {min(sizes)}, max {max(sizes)}")
    print(describe("local LLM", llm))
    print(describe("random, same n", rand))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
