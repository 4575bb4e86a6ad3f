"""Statistics of the recorded LLM answers in ../shared/data/llm-responses/ (docs/llm.md).

For every file: how many answers a tree can be read from (strict: the tree
alone or in a code fence; lenient: prose allowed), validation problems by
kind against the scenario's skill catalogue, the fitness distribution and
completion rate of the valid trees in the office world, and the acceptance
of the fitness filter at a few absolute thresholds and batch quantiles.

    PYTHONPATH=src python bench/llm_recorded.py            # Markdown tables
    PYTHONPATH=src python bench/llm_recorded.py --json     # one JSON object

Deterministic: the office world's deterministic profile is the default
(``--profile stochastic-1 --episodes 20`` for the noisy ones, seeded).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import statistics
import sys
from collections import Counter
from pathlib import Path

import numpy as np

from llmgpbt.bt import validate_tokens
from llmgpbt.fitness import Evaluator
from llmgpbt.llm import ExtractionError, Threshold, extract_tree, filter_trees, quantile
from llmgpbt.world import make_world

REPO = Path(__file__).resolve().parents[1]
DEFAULT_DIR = Path(os.environ.get("LLMGPBT_SHARED", REPO.parent / "shared")) / "data" / "llm-responses"
THRESHOLDS = (-50.0, -30.0, -20.0)
QUANTILES = (0.5, 0.75)


def analyse(path: Path, profile: str, episodes: int, seed: int) -> dict:
    data = json.loads(path.read_text(encoding="utf-8"))
    world = make_world(data.get("world", "office"), scenario=data.get("scenario", 1), profile=profile)
    cat = world.catalogue
    answers = data["responses"]
    strict_ok = lenient_ok = 0
    fenced = 0
    problems: Counter = Counter()
    answers_with: Counter = Counter()
    valid: list[tuple[str, ...]] = []
    for text in answers:
        try:
            ex = extract_tree(text, allow_prose=False)
            strict_ok += 1
            fenced += ex.fenced
        except ExtractionError as exc:
            kinds = {p.kind for p in exc.problems}
            problems.update(p.kind for p in exc.problems)
            answers_with.update(kinds)
            try:
                ex = extract_tree(text, allow_prose=True)
            except ExtractionError:
                continue
        lenient_ok += 1
        probs = validate_tokens(ex.tokens, cat)
        if probs:
            problems.update(p.kind for p in probs)
            answers_with.update({p.kind for p in probs})
        elif ex.extra_text == "":
            valid.append(ex.tokens)

    evaluator = Evaluator(world, episodes=episodes)

    def evaluate_stable(tokens):
        # one seeded stream per distinct tree, independent of the order of evaluation
        h = int.from_bytes(hashlib.blake2b(" ".join(tokens).encode(), digest_size=8).digest(), "little")
        res = evaluator(tokens, np.random.default_rng([seed, h]))
        return res.fitness, res.completed

    everything = filter_trees(valid, evaluate_stable, Threshold(), episodes_per_evaluation=episodes)
    scored = everything.accepted
    fits = [s.fitness for s in scored]
    completed = sum(s.completed for s in scored)
    sizes = [sum(1 for t in s.tokens if t != ")") for s in scored]
    out = {
        "file": path.name,
        "scenario": data.get("scenario"),
        "prompt_variant": data.get("prompt_variant"),
        "answers": len(answers),
        "read_strict": strict_ok,
        "read_lenient": lenient_ok,
        "fenced": fenced,
        "valid": len(valid),
        "distinct_valid": len(set(valid)),
        "problems": dict(sorted(problems.items())),
        "answers_with_problem": dict(sorted(answers_with.items())),
        "episodes": everything.stats.episodes,
        "completed": completed,
        "completion_rate": completed / len(scored) if scored else 0.0,
        "nodes_median": statistics.median(sizes) if sizes else None,
        "fitness": {
            "min": min(fits), "q25": quantile(fits, 0.25), "median": quantile(fits, 0.5),
            "q75": quantile(fits, 0.75), "max": max(fits), "mean": statistics.fmean(fits),
        } if fits else None,
        "acceptance": {},
    }
    for t in THRESHOLDS:
        acc = sum(f >= t for f in fits)
        out["acceptance"][f"{t:g}"] = {"accepted": acc, "of_valid": acc / len(fits) if fits else 0.0,
                                       "of_answers": acc / len(answers)}
    for q in QUANTILES:
        res = filter_trees(valid, evaluate_stable, Threshold(quantile=q))
        out["acceptance"][f"q{q:g}"] = {"accepted": len(res.accepted), "cutoff": res.stats.cutoffs[0] if fits else None,
                                        "of_valid": res.stats.rate}
    return out


def markdown(rows: list[dict]) -> str:
    lines = ["| file | answers | read (strict / lenient) | in a fence | valid (distinct) | problems by kind |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        probs = ", ".join(f"{k} {v}" for k, v in r["problems"].items()) or "none"
        lines.append(f"| {r['file']} | {r['answers']} | {r['read_strict']} / {r['read_lenient']} | {r['fenced']} | "
                     f"{r['valid']} ({r['distinct_valid']}) | {probs} |")
    lines += ["", "| file | completed | fitness min / q25 / median / q75 / max | mean | nodes (median) | episodes |",
              "|---|---|---|---|---|---|"]
    for r in rows:
        f = r["fitness"]
        fd = " / ".join(f"{f[k]:.1f}" for k in ("min", "q25", "median", "q75", "max")) if f else "-"
        lines.append(f"| {r['file']} | {r['completed']}/{r['valid']} ({r['completion_rate']:.0%}) | {fd} | "
                     f"{f['mean']:.1f} | {r['nodes_median']} | {r['episodes']} |" if f else f"| {r['file']} | - | - | - | - | - |")
    heads = [f"fitness >= {t:g}" for t in THRESHOLDS] + [f"q{q:g} (cutoff)" for q in QUANTILES]
    lines += ["", "| file | " + " | ".join(heads) + " |", "|---|" + "---|" * len(heads)]
    for r in rows:
        a = r["acceptance"]
        cells = [f"{a[f'{t:g}']['accepted']}/{r['valid']} ({a[f'{t:g}']['of_valid']:.0%})" for t in THRESHOLDS]
        cells += [f"{a[f'q{q:g}']['accepted']} ({a[f'q{q:g}']['cutoff']:.1f})" if a[f'q{q:g}']['cutoff'] is not None
                  else "-" for q in QUANTILES]
        lines.append(f"| {r['file']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dir", type=Path, default=DEFAULT_DIR, help=f"recorded answers (default {DEFAULT_DIR})")
    ap.add_argument("--profile", default="deterministic")
    ap.add_argument("--episodes", type=int, default=1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    files = sorted(args.dir.glob("*.json"))
    if not files:
        print(f"no recorded answers in {args.dir}", file=sys.stderr)
        return 2
    rows = [analyse(f, args.profile, args.episodes, args.seed) for f in files]
    if args.json:
        print(json.dumps(rows, indent=1))
    else:
        print(f"profile {args.profile}, {args.episodes} episode(s) per tree, seed {args.seed}\n")
        print(markdown(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
