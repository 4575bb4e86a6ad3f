"""``llmgpbt worlds``: the registered and installed worlds."""

from __future__ import annotations

import argparse
from typing import Any


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("worlds", help="list the worlds trees can be evaluated in",
                              description="List registered worlds, installed plugins (entry point group "
                                          "llmgpbt.worlds) and, with --check, run the conformance checker.",
                              epilog="`llmgpbt skills --world NAME` lists a world's skills; the world options "
                                     "of every command are in `llmgpbt evaluate --help`.")
    p.add_argument("--check", action="store_true", help="run check_world on every world (default options)")
    return p


def run(args: argparse.Namespace) -> int:
    from ..world import check_world, make_world, world_names, world_summary

    bad = 0
    for name in world_names():
        line = f"{name:12s} {world_summary(name)}"
        if args.check:
            problems = check_world(make_world(name), raise_on_error=False)
            line += "  [ok]" if not problems else f"  [{len(problems)} problem(s)]"
            bad += bool(problems)
            print(line)
            for pr in problems:
                print(f"    - {pr}")
        else:
            print(line)
    if not args.check:
        print("\nskills of a world: llmgpbt skills --world NAME; its options: --scenario, --profile, --skills, "
              "-o KEY=VALUE (llmgpbt evaluate --help)")
    return 1 if bad else 0
