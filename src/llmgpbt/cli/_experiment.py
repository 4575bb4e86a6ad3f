"""``llmgpbt experiment NAME``: the paper's experiments and exp4 (beyond the paper), resumable and parallel."""

from __future__ import annotations

import argparse
import os
import textwrap
from pathlib import Path

from .._errors import ConfigError
from ..experiments import EXPERIMENT_HELP, EXPERIMENTS, RunSpec, parse_cases, run_experiments
from ._common import add_out_option, generations_int, positive_int, seed_int, workers_int


class _ExperimentHelp(argparse.Action):
    """``-h/--help``: what the named experiments are (``experiment exp1 --help``), then the options."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        names = [n for n in (getattr(namespace, "name", None) or []) if n in EXPERIMENT_HELP or n == "all"]
        if "all" in names:
            names = [n for n in EXPERIMENTS if n != "exp4"] + [n for n in names if n not in ("all", "exp1", "exp2", "exp3")]
        for name in dict.fromkeys(names):
            print(textwrap.fill(f"{name}: {EXPERIMENT_HELP[name]}", width=100) + "\n")
        parser.print_help()
        parser.exit()


def _epilog() -> str:
    lines = [textwrap.fill(f"{name}: {EXPERIMENT_HELP[name]}", width=96, subsequent_indent="    ")
             for name in EXPERIMENTS]
    return "experiments (all = exp1 exp2 exp3):\n  " + "\n  ".join(lines)


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "experiment", help="the paper's experiments (exp1, exp2, exp3, all) and exp4, beyond the paper",
        description="Run experiments: every arm --runs times with different seeds (the same seeds in every arm), "
                    "in parallel, resumable (finished runs are not redone); writes learning curves, CSV and a "
                    "Markdown report.  `llmgpbt experiment NAME --help` says what NAME is.",
        epilog=_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter, add_help=False)
    p.add_argument("-h", "--help", action=_ExperimentHelp, help="show what the named experiment(s) are, and the options")
    p.add_argument("name", nargs="+", choices=EXPERIMENTS + ("all",), help="experiment(s) to run")
    p.add_argument("--runs", type=positive_int, default=10, help="runs per arm (default 10)")
    p.add_argument("--generations", type=generations_int, default=8000,
                   help="generations of the paper's GP per run (default 8000)")
    p.add_argument("--budget", type=positive_int, default=None, metavar="EPISODES",
                   help="episode budget of exp4's refine runs (default: the method's own)")
    p.add_argument("--cases", default="all", metavar="LIST",
                   help="exp4's cases, comma-separated (default all): s1-deterministic-detailed, "
                        "s1-deterministic-minimal, s1-deterministic-random, the same for s2, "
                        "s1-stochastic-1-detailed, s1-stochastic-2-detailed, s1-stochastic-3-detailed")
    p.add_argument("--scenario", type=positive_int, default=1,
                   help="scenario of exp2 and exp3 (default 1; exp1 runs 1 and 2, exp4 its cases)")
    p.add_argument("--seed", type=seed_int, default=0, help="seed of the first run; run i uses seed+i (default 0)")
    g = p.add_argument_group("LLM side (LLM-GP-BT and refine arms from LLM trees)")
    g.add_argument("--provider", default="replay", help="replay (default), local or openai")
    g.add_argument("--responses", metavar="FILE",
                   help="recorded answers for the replay provider; may contain {scenario} and {prompt}, e.g. "
                        "../shared/data/llm-responses/office-s{scenario}-{prompt}.json")
    g.add_argument("--prompt", default="detailed", choices=("minimal", "detailed"),
                   help="prompt of exp1-3 (default detailed; exp4 uses both)")
    g.add_argument("--model", default=None)
    g.add_argument("--base-url", default=None)
    g.add_argument("--threshold", default="none",
                   help="fitness filter: an absolute fitness (e.g. -30), a quantile of the batch (q0.5) or none (every valid tree; default)")
    g.add_argument("--fill", default="mutate", choices=("mutate", "random"),
                   help="how to fill the population when fewer trees pass the filter (default mutate)")
    p.add_argument("--workers", type=workers_int, default=os.cpu_count() or 1, help="parallel runs (default: all cores)")
    p.add_argument("--ray", metavar="ADDRESS", default=None, help="run on a Ray cluster instead ('auto' or host:port)")
    add_out_option(p, "folder", default="experiments-out", help="output folder (default experiments-out)")
    add_out_option(p, "folder", flags=("--runs-dir",),
                   help="where the runs are kept (default OUT/runs); share one between reports to reuse runs")
    return p


def run(args: argparse.Namespace) -> int:
    if args.provider == "replay" and not args.responses:
        raise ConfigError("the replay provider needs --responses FILE (recorded answers; may contain {scenario} and {prompt})")
    if args.responses:
        args.responses = str(Path(args.responses).resolve()) if "{" not in args.responses else os.path.abspath(args.responses)
    base = RunSpec(method="gp-bt", scenario=args.scenario, generations=args.generations, seed=args.seed,
                   prompt=args.prompt, provider=args.provider, responses=args.responses, model=args.model,
                   base_url=args.base_url, threshold=str(args.threshold), fill=args.fill, budget=args.budget)
    reports = run_experiments(args.name, base, runs=args.runs, out=Path(args.out), workers=args.workers,
                              ray_address=args.ray, runs_dir=Path(args.runs_dir) if args.runs_dir else None,
                              cases=parse_cases(args.cases))
    for r in reports:
        print(r)
    return 0
