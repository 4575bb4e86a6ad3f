"""``llmgpbt experiment NAME``: the paper's experiments, resumable and parallel."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from .._errors import ConfigError
from ..experiments import EXPERIMENTS, RunSpec, run_experiments


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "experiment", help="reproduce the paper's experiments (exp1, exp2, exp3, all)",
        description="Run the paper's experiments: every arm --runs times with different seeds, in parallel, "
                    "resumable (finished runs are not redone); writes learning curves, CSV and a Markdown report.")
    p.add_argument("name", nargs="+", choices=EXPERIMENTS + ("all",), help="experiment(s) to run")
    p.add_argument("--runs", type=int, default=10, help="runs per arm (default 10)")
    p.add_argument("--generations", type=int, default=8000, help="GP generations per run (default 8000)")
    p.add_argument("--scenario", type=int, default=1, help="scenario of exp2 and exp3 (default 1; exp1 runs 1 and 2)")
    p.add_argument("--seed", type=int, default=0, help="seed of the first run; run i uses seed+i (default 0)")
    g = p.add_argument_group("LLM side (LLM-GP-BT arms)")
    g.add_argument("--provider", default="replay", help="replay (default), local or openai")
    g.add_argument("--responses", metavar="FILE",
                   help="recorded answers for the replay provider; may contain {scenario} and {prompt}, e.g. "
                        "../shared/data/llm-responses/office-s{scenario}-{prompt}.json")
    g.add_argument("--prompt", default="detailed", choices=("minimal", "detailed"))
    g.add_argument("--model", default=None)
    g.add_argument("--base-url", default=None)
    g.add_argument("--threshold", default="none",
                   help="fitness filter: an absolute fitness (e.g. -30), a quantile of the batch (q0.5) or none (every valid tree; default)")
    g.add_argument("--fill", default="mutate", choices=("mutate", "random"),
                   help="how to fill the population when fewer trees pass the filter (default mutate)")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="parallel runs (default: all cores)")
    p.add_argument("--ray", metavar="ADDRESS", default=None, help="run on a Ray cluster instead ('auto' or host:port)")
    p.add_argument("--out", default="experiments-out", help="output folder (default experiments-out)")
    p.add_argument("--runs-dir", default=None,
                   help="where the runs are kept (default OUT/runs); share one between reports to reuse runs")
    return p


def run(args: argparse.Namespace) -> int:
    if args.runs < 1:
        raise ConfigError(f"--runs must be at least 1, not {args.runs}")
    if args.generations < 1:
        raise ConfigError(f"--generations must be at least 1, not {args.generations}")
    if args.provider == "replay" and not args.responses:
        raise ConfigError("the replay provider needs --responses FILE (recorded answers; may contain {scenario} and {prompt})")
    if args.responses:
        probe = args.responses.format(scenario=args.scenario, prompt=args.prompt)
        if not Path(probe).is_file():
            raise ConfigError(f"--responses: no such file {probe!r}")
        args.responses = str(Path(args.responses).resolve()) if "{" not in args.responses else os.path.abspath(args.responses)
    base = RunSpec(method="gp-bt", scenario=args.scenario, generations=args.generations, seed=args.seed,
                   prompt=args.prompt, provider=args.provider, responses=args.responses, model=args.model,
                   base_url=args.base_url, threshold=str(args.threshold), fill=args.fill)
    reports = run_experiments(args.name, base, runs=args.runs, out=Path(args.out), workers=args.workers,
                              ray_address=args.ray, runs_dir=Path(args.runs_dir) if args.runs_dir else None)
    for r in reports:
        print(r)
    return 0
